//! Playing a walk script (its format and checks: `sightline_tools::walk_script`) into the game.

use super::game::Game;
use sightline::render::Method;
pub use sightline_tools::walk_script::{Action, Control, WalkScript};

/// Plays a script into a game, tick by tick.
pub struct Player {
    script: WalkScript,
    next: usize,
}

impl Player {
    #[must_use]
    pub fn new(mut script: WalkScript) -> Player {
        script.events.sort_by(|a, b| a.at.total_cmp(&b.at));
        Player { script, next: 0 }
    }

    #[must_use]
    pub fn done(&self, game: &Game) -> bool {
        game.ticks >= self.script.ticks()
    }

    /// Apply every event due at the game's current tick.
    pub fn apply(&mut self, game: &mut Game) {
        let now = game.ticks as f64 / game.tick_rate;
        while let Some(e) = self.script.events.get(self.next) {
            if e.at > now + 1e-9 {
                break;
            }
            self.next += 1;
            let h = &mut game.held;
            match &e.action {
                Action::Press(c) | Action::Release(c) => {
                    let down = matches!(e.action, Action::Press(_));
                    let slot = match c {
                        Control::Forward => &mut h.forward,
                        Control::Back => &mut h.back,
                        Control::Left => &mut h.left,
                        Control::Right => &mut h.right,
                        Control::Jump => &mut h.jump,
                        Control::Crouch => &mut h.crouch,
                        Control::Run => &mut h.run,
                        Control::TurnLeft => &mut h.turn_left,
                        Control::TurnRight => &mut h.turn_right,
                        Control::LookUp => &mut h.look_up,
                        Control::LookDown => &mut h.look_down,
                    };
                    *slot = down;
                }
                Action::Turn { yaw, pitch } => game.turn(*yaw, *pitch),
                Action::Noclip => game.toggle_noclip(),
                Action::Method(m) => {
                    if let Some(m) = Method::parse(m.as_str()) {
                        game.set_method(m);
                    }
                }
            }
        }
    }
}

//! What `walk` simulates and draws, with or without a window: the player (engine movement and
//! collision), fixed-tick time, view settings and the HUD.

use sightline::collide::{LevelTracer, MoveInput, Player, PlayerConfig};
use sightline::glam::DVec3;
use sightline::render::overlay::{draw_text, shade_rect, text_width};
use sightline::render::{
    debug, Camera, FrameStats, Framebuffer, Method, PropShading, RenderOptions, Renderer, Scene, Shading,
};

/// Controls held down (keyboard or script).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Held {
    pub forward: bool,
    pub back: bool,
    pub left: bool,
    pub right: bool,
    pub jump: bool,
    pub crouch: bool,
    pub run: bool,
    /// The arrow keys and Page Up / Page Down: turn and look at a steady rate.
    pub turn_left: bool,
    pub turn_right: bool,
    pub look_up: bool,
    pub look_down: bool,
}

/// Degrees per second the keys turn (yaw) and look (pitch); running turns twice as fast.
pub const KEY_TURN_RATE: f64 = 120.0;
pub const KEY_LOOK_RATE: f64 = 90.0;

impl Held {
    fn input(&self) -> MoveInput {
        let axis = |a: bool, b: bool| f64::from(i8::from(a) - i8::from(b));
        MoveInput {
            forward: axis(self.forward, self.back),
            side: axis(self.right, self.left),
            up: self.jump,
            down: self.crouch,
            run: self.run,
            speed_scale: 1.0,
        }
    }
}

/// A debug view drawn over the frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    Normal,
    Overdraw,
    Cells,
    /// Faces tinted by the PVS of the cluster the view was switched on in.
    Pvs(u32),
}

pub struct Game {
    pub scene: Scene,
    pub cfg: PlayerConfig,
    pub player: Player,
    prev_position: DVec3,
    pub held: Held,
    pub options: RenderOptions,
    pub view: View,
    pub fov: f64,
    pub tick_rate: f64,
    pub ticks: u64,
    pub show_help: bool,
    pub paused: bool,
    renderer: Renderer,
    pub last_stats: FrameStats,
    /// Frames per second over the last half second of frames (see [`Game::frame_done`]).
    pub fps: f64,
    frame_times: std::collections::VecDeque<std::time::Instant>,
    /// The last feet position walked to (with collision) inside an open leaf: where turning
    /// noclip off in the void returns to.
    last_inside: DVec3,
    /// Render times of every frame drawn, for the headless summary.
    pub frame_ms: Vec<f64>,
    pub message: Option<(String, u64)>,
    /// A leak's path (a pointfile), drawn over the frame while `show_pointfile` is on.
    pub pointfile: Option<Vec<DVec3>>,
    pub show_pointfile: bool,
    /// Gamma correction level 0–4 (F11 cycles).
    pub gamma: u8,
}

impl Game {
    /// Place the player at the level's start (moved out of solid if needed, with a warning).
    pub fn new(scene: Scene, options: RenderOptions, fov: f64, tick_rate: f64, noclip: bool) -> Game {
        let cfg = PlayerConfig::for_family(scene.level.family);
        let ps = scene.level.player_start;
        let feet = ps.eye - DVec3::Z * cfg.eye_height;
        let (mut player, moved) = {
            let mut tracer = LevelTracer::new(&scene.level);
            Player::spawn(&mut tracer, &cfg, feet, ps.yaw)
        };
        if moved > 1.0 {
            eprintln!(
                "walk: warning: the player start ({:.0}, {:.0}, {:.0}) is inside solid; moved {moved:.0} units to ({:.0}, {:.0}, {:.0})",
                feet.x, feet.y, feet.z, player.position.x, player.position.y, player.position.z
            );
        }
        player.noclip = noclip;
        Game {
            prev_position: player.position,
            frame_times: std::collections::VecDeque::new(),
            last_inside: player.position,
            scene,
            cfg,
            player,
            held: Held::default(),
            options,
            view: View::Normal,
            fov,
            tick_rate,
            ticks: 0,
            show_help: false,
            paused: false,
            renderer: Renderer::new(),
            last_stats: FrameStats::default(),
            fps: 0.0,
            frame_ms: Vec::new(),
            message: None,
            pointfile: None,
            show_pointfile: false,
            gamma: 0,
        }
    }

    /// One fixed simulation tick.
    pub fn tick(&mut self) {
        self.prev_position = self.player.position;
        let input = self.held.input();
        let axis = |a: bool, b: bool| f64::from(i8::from(a) - i8::from(b));
        let (yaw, pitch) =
            (axis(self.held.turn_left, self.held.turn_right), axis(self.held.look_up, self.held.look_down));
        if yaw != 0.0 || pitch != 0.0 {
            let dt = (1.0 + f64::from(u8::from(self.held.run))) / self.tick_rate;
            self.turn(yaw * KEY_TURN_RATE * dt, pitch * KEY_LOOK_RATE * dt);
        }
        let mut tracer = LevelTracer::new(&self.scene.level);
        self.player.tick(&mut tracer, &self.cfg, &input, 1.0 / self.tick_rate);
        self.ticks += 1;
        if !self.player.noclip && self.inside_map(self.player.position) {
            self.last_inside = self.player.position;
        }
    }

    /// A frame was shown at `now`: the fps figure counts the frames of the last half second, so it
    /// follows a change within that time at any frame rate (a moving average of frame times lags
    /// by seconds when frames are slow), and is there from the second frame on.
    pub fn frame_done(&mut self, now: std::time::Instant) {
        self.frame_times.push_back(now);
        while self.frame_times.len() > 2 && now.duration_since(self.frame_times[0]).as_secs_f64() > 0.5 {
            self.frame_times.pop_front();
        }
        if let (Some(first), true) = (self.frame_times.front(), self.frame_times.len() >= 2) {
            let span = now.duration_since(*first).as_secs_f64();
            if span > 0.0 {
                self.fps = (self.frame_times.len() - 1) as f64 / span;
            }
        }
    }

    fn inside_map(&self, feet: DVec3) -> bool {
        let level = &self.scene.level;
        level.leaves[level.point_leaf(feet + DVec3::Z) as usize].contents.is_open()
    }

    pub fn turn(&mut self, yaw: f64, pitch: f64) {
        self.player.yaw = (self.player.yaw + yaw).rem_euclid(360.0);
        self.player.pitch = (self.player.pitch + pitch).clamp(-89.0, 89.0);
    }

    pub fn say(&mut self, text: impl Into<String>) {
        self.message = Some((text.into(), self.ticks + self.tick_rate as u64 * 2));
    }

    pub fn toggle_noclip(&mut self) {
        self.player.noclip = !self.player.noclip;
        if !self.player.noclip {
            // Leaving noclip inside a wall: step out to the nearest free space. Outside the map
            // (in the void, with nothing to stand on or fall to) or too deep in solid for that:
            // back to the last place inside it.
            let mut tracer = LevelTracer::new(&self.scene.level);
            let (p, moved) = Player::spawn(&mut tracer, &self.cfg, self.player.position, self.player.yaw);
            if !self.inside_map(p.position) {
                self.player.position = self.last_inside;
                self.prev_position = self.last_inside;
                self.player.velocity = DVec3::ZERO;
                self.say("noclip off: outside the map, back to where you last walked");
                return;
            }
            if moved > 1.0 {
                self.player.position = p.position;
            }
        }
        self.say(if self.player.noclip { "noclip on" } else { "noclip off" });
    }

    /// The camera, between the last two ticks (`alpha` 0..1) so motion is smooth at any frame rate.
    #[must_use]
    pub fn camera(&self, alpha: f64) -> Camera {
        let feet = self.prev_position.lerp(self.player.position, alpha.clamp(0.0, 1.0));
        let eye = feet + (self.player.eye(&self.cfg) - self.player.position);
        Camera { position: eye, yaw: self.player.yaw, pitch: self.player.pitch, hfov: self.fov }
    }

    /// Draw the frame with the HUD (and the help or pause overlay).
    pub fn render(&mut self, fb: &mut Framebuffer, alpha: f64) {
        let cam = self.camera(alpha);
        let mut options = self.options;
        options.count_writes = self.view == View::Overdraw;
        if let View::Pvs(_) = self.view {
            // Show what the PVS leaves out too.
            options.cull.pvs = false;
        }
        options.write_ids = true;
        // What moves with time (Quake's sky and liquids) follows the simulation's clock.
        options.time = (self.ticks as f64 + alpha) / self.tick_rate;
        self.last_stats = self.renderer.render(&self.scene, &cam, &options, fb);
        self.frame_ms.push(self.last_stats.time_ms);
        match self.view {
            View::Overdraw => debug::overdraw_heat(fb),
            View::Cells => debug::cell_view(&self.scene, fb),
            View::Pvs(cluster) => debug::pvs_view(&self.scene, fb, cluster),
            View::Normal => {}
        }
        if let (true, Some(points)) = (self.show_pointfile, &self.pointfile) {
            let view = sightline::render::View::new(&cam, fb.width, fb.height, options.near);
            debug::polyline(fb, &view, points, 0x00FF_2020);
        }
        apply_gamma(fb, self.gamma);
        self.draw_hud(fb, &cam);
    }

    /// T: the next look — textured and lit, lightmap only (levels with lightmaps), texture only
    /// (full bright), flat.
    pub fn toggle_shading(&mut self) {
        let lit = self.scene.level.lightmaps.is_some();
        self.options.shading = match self.options.shading {
            Shading::Textured if lit => Shading::Lightmap,
            Shading::Textured | Shading::Lightmap => Shading::Fullbright,
            Shading::Fullbright => Shading::Flat,
            Shading::Flat => Shading::Textured,
        };
        self.say(format!("light: {}", self.options.shading.name()));
    }

    /// G: the next prop shading (flat, Gouraud, Phong).
    pub fn cycle_prop_shading(&mut self) {
        self.options.prop_shading = match self.options.prop_shading {
            PropShading::Flat => PropShading::Gouraud,
            PropShading::Gouraud => PropShading::Phong,
            PropShading::Phong => PropShading::Flat,
        };
        self.say(format!("props shaded {}", self.options.prop_shading.name()));
    }

    /// F11: the next gamma level.
    pub fn cycle_gamma(&mut self) {
        self.gamma = (self.gamma + 1) % 5;
        self.say(format!("gamma correction level {}", self.gamma));
    }

    fn draw_hud(&mut self, fb: &mut Framebuffer, cam: &Camera) {
        let s = &self.last_stats;
        let p = cam.position;
        let mut flags = Vec::new();
        if self.player.noclip {
            flags.push("noclip");
        }
        if !self.options.cull.frustum {
            flags.push("no frustum");
        }
        if !self.options.cull.backface {
            flags.push("no backface");
        }
        if !self.options.cull.pvs {
            flags.push("no pvs");
        }
        if self.options.cull.portals {
            flags.push("portals");
        }
        match self.view {
            View::Overdraw => flags.push("overdraw"),
            View::Cells => flags.push("cells"),
            View::Pvs(_) => flags.push("pvs"),
            View::Normal => {}
        }
        if self.show_pointfile && self.pointfile.is_some() {
            flags.push("leak path");
        }
        let lod = (s.props_drawn > 0).then(|| {
            format!(
                "LOD tau {} px: {} props, {} triangles, mean level {:.1}",
                self.options.lod_tau,
                s.props_drawn,
                s.triangles_submitted,
                s.lod_level_sum as f64 / s.props_drawn as f64
            )
        });
        if let Some(l) = &lod {
            flags.push(l);
        }
        let mut parts = vec![
            format!("{:>4.0} fps {:>5.2} ms", self.fps, s.time_ms),
            s.method.to_string(),
            format!("leaf {}", s.camera_leaf),
            format!("faces {}", s.faces_drawn),
            format!("{:.0} {:.0} {:.0}", p.x, p.y, p.z),
        ];
        parts.extend(flags.iter().map(ToString::to_string));
        parts.push("F1 help".into());
        let lines = hud_lines(parts, fb.width);
        for (k, line) in lines.iter().enumerate() {
            shade_rect(fb, 0, k * 12, (text_width(line, 1) + 8).min(fb.width), k * 12 + 14);
            draw_text(fb, 4, 3 + k * 12, 1, 0x00FF_FFFF, line);
        }
        if let Some((m, until)) = &self.message {
            if self.ticks <= *until {
                let w = text_width(m, 1) + 8;
                let y = fb.height.saturating_sub(24);
                shade_rect(fb, 0, y, w, y + 14);
                draw_text(fb, 4, y + 3, 1, 0x00FF_FF80, m);
            }
        }
        if self.show_help || self.paused {
            let lines: Vec<&str> =
                if self.paused { vec!["Paused.", "", "Esc: quit    click or Enter: resume"] } else { HELP.to_vec() };
            let w = lines.iter().map(|l| text_width(l, 1)).max().unwrap_or(0) + 24;
            let h = lines.len() * 12 + 20;
            let (x0, y0) = (fb.width.saturating_sub(w) / 2, fb.height.saturating_sub(h) / 2);
            shade_rect(fb, x0, y0, x0 + w, y0 + h);
            shade_rect(fb, x0, y0, x0 + w, y0 + h);
            for (k, l) in lines.iter().enumerate() {
                draw_text(fb, x0 + 12, y0 + 10 + k * 12, 1, 0x00FF_FFFF, l);
            }
        }
    }

    /// The summary printed at the end of scripted and headless runs.
    #[must_use]
    pub fn summary(&self, frames: u64) -> serde_json::Value {
        let p = self.player.position;
        let mean =
            if self.frame_ms.is_empty() { 0.0 } else { self.frame_ms.iter().sum::<f64>() / self.frame_ms.len() as f64 };
        let eye = self.player.eye(&self.cfg);
        serde_json::json!({
            "position": [p.x, p.y, p.z],
            "eye": [eye.x, eye.y, eye.z],
            "yaw": self.player.yaw,
            "pitch": self.player.pitch,
            "leaf": self.scene.level.point_leaf(eye),
            "inside_map": self.inside_map(p),
            "fps": self.fps,
            "on_ground": self.player.on_ground,
            "noclip": self.player.noclip,
            "ticks": self.ticks,
            "frames": frames,
            "mean_frame_ms": mean,
        })
    }

    /// F6: the PVS view of the cluster the camera is in (again: off).
    pub fn toggle_pvs_view(&mut self) {
        if let View::Pvs(_) = self.view {
            self.view = View::Normal;
            return;
        }
        let level = &self.scene.level;
        let leaf = level.point_leaf(self.camera(1.0).position) as usize;
        match (level.pvs.is_some(), level.leaves.get(leaf).map(|l| l.cluster)) {
            (false, _) => self.say("this level has no PVS (compile it with mapc build --vis fast|full)"),
            (true, Some(c)) if c != u32::MAX => {
                self.view = View::Pvs(c);
                self.say(format!("PVS of cluster {c}: green in it, red not"));
            }
            _ => self.say("the camera is not in an open leaf"),
        }
    }

    /// Flip one render switch and say which and how.
    pub fn toggle(&mut self, what: &str, switch: impl FnOnce(&mut RenderOptions) -> &mut bool) {
        let on = switch(&mut self.options);
        *on = !*on;
        let now = if *on { "on" } else { "off" };
        self.say(format!("{what} {now}"));
    }

    /// F7: the leak path on / off.
    pub fn toggle_pointfile(&mut self) {
        if self.pointfile.is_none() {
            self.say("no pointfile (a leaking map compiled with --allow-leak writes NAME.pts)");
            return;
        }
        self.show_pointfile = !self.show_pointfile;
        self.say(if self.show_pointfile { "leak path on" } else { "leak path off" });
    }

    /// Switch method by number key (1-based), announcing it.
    pub fn set_method(&mut self, m: Method) {
        self.options.method = m;
        self.say(format!("method: {}", m.name()));
    }
}

/// The HUD's parts joined by " | ", as many per line as fit `width` pixels; the rest wrap onto
/// further lines (a part wider than the window gets a line of its own).
fn hud_lines(parts: Vec<String>, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = vec![String::new()];
    for part in parts {
        let last = lines.last_mut().expect("one line");
        let joined = if last.is_empty() { part.clone() } else { format!("{last} | {part}") };
        if last.is_empty() || text_width(&joined, 1) + 8 <= width {
            *last = joined;
        } else {
            lines.push(part);
        }
    }
    lines
}

/// Brighten the frame by gamma level `level` (0: unchanged): `c' = 255·(c/255)^(1/(1 + level/4))`.
pub fn apply_gamma(fb: &mut Framebuffer, level: u8) {
    if level == 0 {
        return;
    }
    let g = 1.0 / (1.0 + f64::from(level) / 4.0);
    let table: Vec<u32> = (0..256).map(|c| (255.0 * (f64::from(c) / 255.0).powf(g)).round() as u32).collect();
    for p in &mut fb.color {
        let (r, gr, b) = ((*p >> 16) & 255, (*p >> 8) & 255, *p & 255);
        *p = (table[r as usize] << 16) | (table[gr as usize] << 8) | table[b as usize];
    }
}

pub const HELP: [&str; 31] = [
    "sightline walk",
    "",
    "mouse              look (click to capture)",
    "W A S D, Up/Down   move, strafe",
    "Left / Right       turn",
    "Space              jump (fly up with noclip)",
    "C, Ctrl            crouch (fly down with noclip)",
    "Shift              run",
    "Page Up / Down     look up / down",
    "N                  noclip on / off",
    "O                  objects: things as boxes instead of sprites",
    "T                  look: textured+lit, lightmap, fullbright, flat",
    "B                  overbright light on / off (lightmaps)",
    "G                  props, patches, terrain shaded flat, Gouraud, Phong",
    "F11                gamma correction level (0-4)",
    "[ ]                LOD tau (props' allowed error, px) halve / double",
    "L                  tint props by LOD level",
    "1 2 3 4 5          zbuffer, front-to-back, raycast, painter, bsp-painter",
    "F2                 frustum culling on / off",
    "F3                 back-face culling on / off",
    "F4                 overdraw heat map",
    "F5                 cells (leaves) view",
    "F6                 PVS of the current cluster (green in, red out)",
    "F7                 leak path (pointfile) on / off",
    "F8                 PVS culling on / off",
    "F9                 portal culling on / off",
    "F12                screenshot (walk-NNN.png)",
    "F1                 this help",
    "Esc                pause menu (Esc again quits)",
    "",
    "Collision is on; noclip flies through walls.",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hud_wraps_to_the_window_instead_of_running_off_it() {
        let parts: Vec<String> = (0..12).map(|i| format!("part number {i} of the HUD")).collect();
        let lines = hud_lines(parts.clone(), 960);
        assert!(lines.len() > 1);
        assert!(lines.iter().all(|l| text_width(l, 1) + 8 <= 960), "{lines:?}");
        assert_eq!(lines.join(" | "), parts.join(" | "), "nothing lost");
        assert_eq!(hud_lines(parts[..2].to_vec(), 960).len(), 1);
    }
}

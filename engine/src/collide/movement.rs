//! Player movement: a box with gravity, jumping and crouching that slides along walls and into
//! corners (velocity clipped against up to four planes per move), steps up stairs and down
//! ledges, and moves in fixed ticks so the result does not depend on the frame rate.

use glam::DVec3;

use super::trace::{BoxShape, Trace, Tracer};
use crate::level::Family;

/// Sizes and speeds for a map family.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlayerConfig {
    /// Box around the feet position (the bottom centre).
    pub half_width: f64,
    pub height: f64,
    pub crouch_height: f64,
    pub eye_height: f64,
    pub crouch_eye_height: f64,
    /// Highest ledge walked up without jumping.
    pub step_height: f64,
    pub gravity: f64,
    pub jump_speed: f64,
    pub walk_speed: f64,
    pub run_speed: f64,
    pub fly_speed: f64,
    pub accelerate: f64,
    pub air_accelerate: f64,
    pub friction: f64,
    pub stop_speed: f64,
}

impl PlayerConfig {
    /// Doom: radius 16, height 56, step 24; Quake: 32×32×56, step 18.
    #[must_use]
    pub fn for_family(f: Family) -> PlayerConfig {
        let base = PlayerConfig {
            half_width: 16.0,
            height: 56.0,
            crouch_height: 36.0,
            eye_height: f.eye_height(),
            crouch_eye_height: 28.0,
            step_height: 24.0,
            gravity: 800.0,
            jump_speed: 270.0,
            walk_speed: 320.0,
            run_speed: 560.0,
            fly_speed: 640.0,
            accelerate: 10.0,
            air_accelerate: 1.0,
            friction: 6.0,
            stop_speed: 100.0,
        };
        match f {
            Family::Doom => base,
            Family::Quake => PlayerConfig { step_height: 18.0, ..base },
        }
    }

    #[must_use]
    pub fn shape(&self, crouched: bool) -> BoxShape {
        let h = if crouched { self.crouch_height } else { self.height };
        BoxShape::new(
            DVec3::new(-self.half_width, -self.half_width, 0.0),
            DVec3::new(self.half_width, self.half_width, h),
        )
    }
}

/// What the player wants this tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MoveInput {
    /// −1 (back) to 1 (forward).
    pub forward: f64,
    /// −1 (left) to 1 (right).
    pub side: f64,
    /// Jump (or fly up with noclip).
    pub up: bool,
    /// Crouch (or fly down with noclip).
    pub down: bool,
    pub run: bool,
    /// Multiplies the speeds (1 = normal; tests use 10).
    pub speed_scale: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Player {
    /// Bottom centre of the box.
    pub position: DVec3,
    pub velocity: DVec3,
    /// Degrees, as the camera.
    pub yaw: f64,
    pub pitch: f64,
    pub on_ground: bool,
    pub crouched: bool,
    pub noclip: bool,
    jump_held: bool,
}

/// Slide moves try at most this many planes per tick.
const MAX_BUMPS: usize = 4;
/// Ground is a surface whose normal points at least this much up.
const MIN_WALK_NORMAL: f64 = 0.7;

impl Player {
    #[must_use]
    pub fn new(position: DVec3, yaw: f64) -> Player {
        Player {
            position,
            velocity: DVec3::ZERO,
            yaw,
            pitch: 0.0,
            on_ground: false,
            crouched: false,
            noclip: false,
            jump_held: false,
        }
    }

    /// A player standing at `feet`, lifted off the surface it touches (traces keep
    /// [`super::trace::SURFACE_EPSILON`] away from surfaces), or moved to the nearest free spot
    /// within 256 units if it starts inside solid. Returns the player and how far it was moved.
    pub fn spawn(tracer: &mut dyn Tracer, cfg: &PlayerConfig, feet: DVec3, yaw: f64) -> (Player, f64) {
        let shape = cfg.shape(false);
        let lifted = feet + DVec3::Z * (super::trace::SURFACE_EPSILON * 2.0);
        let pos = if tracer.position_in_solid(lifted, &shape) {
            find_free_position(tracer, lifted, &shape, 256.0).unwrap_or(lifted)
        } else {
            lifted
        };
        (Player::new(pos, yaw), pos.distance(feet))
    }

    #[must_use]
    pub fn eye(&self, cfg: &PlayerConfig) -> DVec3 {
        self.position + DVec3::Z * if self.crouched { cfg.crouch_eye_height } else { cfg.eye_height }
    }

    /// Advance one tick of `dt` seconds.
    pub fn tick(&mut self, tracer: &mut dyn Tracer, cfg: &PlayerConfig, input: &MoveInput, dt: f64) {
        let scale = if input.speed_scale > 0.0 { input.speed_scale } else { 1.0 };
        let (sy, cy) = self.yaw.to_radians().sin_cos();
        let forward = DVec3::new(cy, sy, 0.0);
        let right = DVec3::new(sy, -cy, 0.0);
        if self.noclip {
            let (sp, cp) = self.pitch.to_radians().sin_cos();
            let look = DVec3::new(cp * cy, cp * sy, sp);
            let mut wish = look * input.forward + right * input.side;
            if input.up {
                wish += DVec3::Z;
            }
            if input.down {
                wish -= DVec3::Z;
            }
            self.velocity = wish.normalize_or_zero() * cfg.fly_speed * scale * if input.run { 2.0 } else { 1.0 };
            self.position += self.velocity * dt;
            self.on_ground = false;
            return;
        }

        self.update_crouch(tracer, cfg, input.down);
        let shape = cfg.shape(self.crouched);
        self.categorize(tracer, &shape);

        let speed =
            if input.run { cfg.run_speed } else { cfg.walk_speed } * scale * if self.crouched { 0.5 } else { 1.0 };
        let wish = forward * input.forward + right * input.side;
        let (wish_dir, wish_speed) = match wish.try_normalize() {
            Some(d) => (d, speed * wish.length().min(1.0)),
            None => (DVec3::ZERO, 0.0),
        };

        if self.on_ground {
            self.friction(cfg, dt);
            if input.up && !self.jump_held {
                self.velocity.z = cfg.jump_speed * scale.sqrt();
                self.on_ground = false;
            }
            accelerate(&mut self.velocity, wish_dir, wish_speed, cfg.accelerate * scale, dt);
            if self.on_ground {
                self.velocity.z = self.velocity.z.min(0.0);
            }
        } else {
            accelerate(&mut self.velocity, wish_dir, wish_speed, cfg.air_accelerate * scale, dt);
            self.velocity.z -= cfg.gravity * dt;
        }
        self.jump_held = input.up;

        let was_on_ground = self.on_ground;
        self.step_slide_move(tracer, cfg, &shape, dt);
        self.categorize(tracer, &shape);
        // Walking off a step down: follow the ground instead of floating off the edge.
        if was_on_ground && !self.on_ground && self.velocity.z <= 0.0 {
            let down = self.position - DVec3::Z * cfg.step_height;
            let tr = tracer.trace(self.position, down, &shape);
            if !tr.start_solid && tr.fraction < 1.0 && tr.normal.z >= MIN_WALK_NORMAL {
                self.position = tr.end;
                self.on_ground = true;
                self.velocity.z = 0.0;
            }
        }
    }

    fn update_crouch(&mut self, tracer: &mut dyn Tracer, cfg: &PlayerConfig, want: bool) {
        if want && !self.crouched {
            self.crouched = true;
        } else if !want && self.crouched {
            // Stand up only if there is room.
            if !tracer.position_in_solid(self.position, &cfg.shape(false)) {
                self.crouched = false;
            }
        }
    }

    /// Is there ground just below?
    fn categorize(&mut self, tracer: &mut dyn Tracer, shape: &BoxShape) {
        if self.velocity.z > 180.0 {
            self.on_ground = false;
            return;
        }
        let tr = tracer.trace(self.position, self.position - DVec3::Z * 0.25, shape);
        self.on_ground = !tr.all_solid && tr.fraction < 1.0 && tr.normal.z >= MIN_WALK_NORMAL;
        if self.on_ground && !tr.start_solid {
            self.position = tr.end;
        }
    }

    fn friction(&mut self, cfg: &PlayerConfig, dt: f64) {
        let v = DVec3::new(self.velocity.x, self.velocity.y, 0.0);
        let speed = v.length();
        if speed < 0.1 {
            self.velocity.x = 0.0;
            self.velocity.y = 0.0;
            return;
        }
        let drop = speed.max(cfg.stop_speed) * cfg.friction * dt;
        let scale = ((speed - drop) / speed).max(0.0);
        self.velocity.x *= scale;
        self.velocity.y *= scale;
    }

    /// Move by the velocity for `dt`, sliding along whatever is hit. Returns whether anything was hit.
    fn slide_move(&mut self, tracer: &mut dyn Tracer, shape: &BoxShape, dt: f64) -> bool {
        let original = self.velocity;
        let mut planes: Vec<DVec3> = Vec::with_capacity(MAX_BUMPS);
        let mut time_left = dt;
        let mut blocked = false;
        for _ in 0..MAX_BUMPS {
            if self.velocity.length_squared() == 0.0 {
                break;
            }
            let end = self.position + self.velocity * time_left;
            let tr: Trace = tracer.trace(self.position, end, shape);
            if tr.all_solid {
                // Stuck (should not happen): stop rather than sink further.
                self.velocity = DVec3::ZERO;
                return true;
            }
            if tr.fraction > 0.0 {
                self.position = tr.end;
            }
            if tr.fraction >= 1.0 {
                break;
            }
            blocked = true;
            time_left -= time_left * tr.fraction;
            if planes.len() >= MAX_BUMPS {
                self.velocity = DVec3::ZERO;
                break;
            }
            planes.push(tr.normal);
            // A velocity that leaves every touched plane: clip against each, keep the first that
            // does not push into another; in a crease, run along it; in a corner, stop.
            let mut found = false;
            for i in 0..planes.len() {
                let v = clip_velocity(original, planes[i]);
                if planes.iter().enumerate().all(|(j, p)| j == i || v.dot(*p) >= 0.0) {
                    self.velocity = v;
                    found = true;
                    break;
                }
            }
            if !found {
                if planes.len() == 2 {
                    let dir = planes[0].cross(planes[1]).normalize_or_zero();
                    self.velocity = dir * dir.dot(self.velocity);
                } else {
                    self.velocity = DVec3::ZERO;
                    break;
                }
            }
            // Never turn back against the original direction (no jitter in corners).
            if self.velocity.dot(original) <= 0.0 {
                self.velocity = DVec3::ZERO;
                break;
            }
        }
        blocked
    }

    /// A slide move that also tries stepping up by the step height, taking whichever went farther.
    fn step_slide_move(&mut self, tracer: &mut dyn Tracer, cfg: &PlayerConfig, shape: &BoxShape, dt: f64) {
        let (start_pos, start_vel) = (self.position, self.velocity);
        if !self.slide_move(tracer, shape, dt) || !self.on_ground {
            return;
        }
        let (down_pos, down_vel) = (self.position, self.velocity);
        // Try again from a step higher.
        self.position = start_pos;
        self.velocity = start_vel;
        let up = tracer.trace(start_pos, start_pos + DVec3::Z * cfg.step_height, shape);
        if up.all_solid || up.start_solid {
            self.position = down_pos;
            self.velocity = down_vel;
            return;
        }
        let lift = up.end.z - start_pos.z;
        self.position = up.end;
        self.slide_move(tracer, shape, dt);
        let down = tracer.trace(self.position, self.position - DVec3::Z * lift, shape);
        if !down.all_solid {
            self.position = down.end;
        }
        let landed = down.fraction < 1.0 && down.normal.z >= MIN_WALK_NORMAL;
        let horizontal = |p: DVec3| DVec3::new(p.x - start_pos.x, p.y - start_pos.y, 0.0).length_squared();
        if !landed || horizontal(self.position) <= horizontal(down_pos) {
            self.position = down_pos;
            self.velocity = down_vel;
        } else {
            self.velocity.z = down_vel.z.min(0.0);
        }
    }
}

fn accelerate(v: &mut DVec3, dir: DVec3, wish_speed: f64, accel: f64, dt: f64) {
    let current = v.dot(dir);
    let add = wish_speed - current;
    if add <= 0.0 {
        return;
    }
    let amount = (accel * dt * wish_speed).min(add);
    *v += dir * amount;
}

/// Remove the part of `v` going into a plane (and a hair more, so the move leaves it).
#[must_use]
pub fn clip_velocity(v: DVec3, normal: DVec3) -> DVec3 {
    let back = v.dot(normal);
    let back = if back < 0.0 { back * 1.001 } else { back / 1.001 };
    v - normal * back
}

/// Nearest free position to `p` for `shape` (searching outward in shells), if any within `radius`.
pub fn find_free_position(tracer: &mut dyn Tracer, p: DVec3, shape: &BoxShape, radius: f64) -> Option<DVec3> {
    if !tracer.position_in_solid(p, shape) {
        return Some(p);
    }
    let step = 4.0;
    let mut r = step;
    while r <= radius {
        let mut best: Option<(f64, DVec3)> = None;
        let n = (r / step) as i64;
        for i in -n..=n {
            for j in -n..=n {
                for k in -n..=n {
                    if i.abs().max(j.abs()).max(k.abs()) != n {
                        continue; // the shell only
                    }
                    let q = p + DVec3::new(i as f64, j as f64, k as f64) * step;
                    let d = q.distance_squared(p);
                    if best.is_some_and(|b| b.0 <= d) {
                        continue;
                    }
                    if !tracer.position_in_solid(q, shape) {
                        best = Some((d, q));
                    }
                }
            }
        }
        if let Some((_, q)) = best {
            return Some(q);
        }
        r += step;
    }
    None
}

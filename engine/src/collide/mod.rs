//! Collision: swept-box traces through the level's brushes (a BSP fast path and a brute-force
//! reference behind one interface) and player movement built on them.

pub mod hull;
pub mod movement;
pub mod trace;

use glam::DVec3;

pub use hull::{ClipHulls, HullTracer};
pub use movement::{MoveInput, Player, PlayerConfig};
pub use trace::{BoxShape, BruteForceTracer, BspTracer, Trace, Tracer};

/// The tracer a level collides with, chosen once: its brushes (a level we compiled), or the
/// clip hulls of a BSP read from another compiler, which has none.
pub enum LevelTracer<'a> {
    Brushes(BspTracer<'a>),
    Hulls(HullTracer<'a>),
}

impl<'a> LevelTracer<'a> {
    #[must_use]
    pub fn new(level: &'a crate::level::Level) -> Self {
        match &level.clip_hulls {
            Some(hulls) if level.brushes.is_empty() => LevelTracer::Hulls(HullTracer { hulls }),
            _ => LevelTracer::Brushes(BspTracer::new(level)),
        }
    }

    /// Does the level have anything to collide with?
    #[must_use]
    pub fn has_collision(level: &crate::level::Level) -> bool {
        !level.brushes.is_empty() || level.clip_hulls.is_some()
    }
}

impl Tracer for LevelTracer<'_> {
    fn trace(&mut self, start: DVec3, end: DVec3, shape: &BoxShape) -> Trace {
        match self {
            LevelTracer::Brushes(t) => t.trace(start, end, shape),
            LevelTracer::Hulls(t) => t.trace(start, end, shape),
        }
    }
}

//! Collision: swept-box traces through the level's brushes (a BSP fast path and a brute-force
//! reference behind one interface) and player movement built on them.

pub mod movement;
pub mod trace;

pub use movement::{MoveInput, Player, PlayerConfig};
pub use trace::{BoxShape, BruteForceTracer, BspTracer, Trace, Tracer};

//! The generators of the maps in `maps/`: `cargo run --example gen-maps` writes them, and the
//! test suite checks the committed files still equal this output. Dev-only: no tool links it,
//! and `maps/` stays data.

pub mod gen2d;
pub mod gen3d;

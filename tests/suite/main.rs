//! The end-to-end suite: one test binary (so it links once) with a module per concern.

mod collide;
mod doom;
mod helpers;
mod malformed;
mod maps;
mod visibility;
mod walk;

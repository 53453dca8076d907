//! The end-to-end suite: one test binary (so it links once) with a module per concern.

mod brushmaps;
mod bsp;
mod chocolate;
mod collide;
mod docs;
mod doom;
mod fuzz_corpus;
mod helpers;
mod hostile;
mod invariance;
mod light;
mod lod;
mod malformed;
mod maps;
mod models;
mod qbsp;
mod quake_engine;
mod regression;
mod stages;
mod texsources;
mod visibility;
mod walk;

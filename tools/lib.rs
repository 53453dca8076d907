//! What the tool binaries share (as ripgrep's binary sits over its library crates): argument
//! types and parsers that turn command lines into engine options in one place ([`cli`]), long
//! work's progress on a terminal or in logs ([`progress`]), and the benchmark and comparison
//! charts ([`chart`]). Binaries keep `main` small: parse, call the engine, map errors to exit
//! codes with [`cli::run`].

pub mod chart;
pub mod cli;
pub mod fuzz_entry;
pub mod progress;
pub mod walk_script;

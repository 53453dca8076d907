//! Paths, tool invocation and level loading shared by the suite.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use sightline::compile::{compile_file, CompileOptions, CompileReport};
use sightline::level::Level;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every map source directly under `maps/` (camera paths and stress scenes live in subfolders).
pub fn map_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("maps"))
        .expect("maps/ exists")
        .map(|e| e.expect("readable dir entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    v.sort();
    assert!(v.len() >= 4, "expected at least four maps in maps/, found {v:?}");
    v
}

pub fn compile(path: &Path) -> (Level, CompileReport) {
    compile_file(path, &CompileOptions::default())
        .unwrap_or_else(|e| panic!("{} does not compile: {e}", path.display()))
}

pub fn bin(name: &str) -> PathBuf {
    match name {
        "mapc" => PathBuf::from(env!("CARGO_BIN_EXE_mapc")),
        "vischeck" => PathBuf::from(env!("CARGO_BIN_EXE_vischeck")),
        "walk" => PathBuf::from(env!("CARGO_BIN_EXE_walk")),
        _ => panic!("unknown tool {name}"),
    }
}

pub fn run(name: &str, args: &[&str]) -> Output {
    Command::new(bin(name)).args(args).output().unwrap_or_else(|e| panic!("cannot run {name}: {e}"))
}

/// A fresh scratch directory under the target dir.
pub fn scratch(name: &str) -> PathBuf {
    let d = root().join("target").join("test-scratch").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("create scratch dir");
    d
}

/// Look up a program on PATH; a missing one fails the test loudly (CI installs them).
pub fn require_program(name: &str, package: &str) -> PathBuf {
    let path = std::env::var_os("PATH").unwrap_or_default();
    for dir in std::env::split_paths(&path) {
        let p = dir.join(name);
        if p.is_file() {
            return p;
        }
    }
    panic!("this test needs `{name}` (Debian package `{package}`; .ci/run installs it): apt-get install {package}");
}

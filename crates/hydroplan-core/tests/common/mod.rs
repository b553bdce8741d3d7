//! Shared helpers for the core's integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use hydroplan_core::{Machine, Preset};

/// The workspace's `presets/` folder.
pub fn presets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets")
}

/// Loads a preset by file name.
pub fn preset(name: &str) -> Preset {
    Preset::load(&presets().join(name)).unwrap()
}

/// The bundled machine.
pub fn machine() -> Machine {
    Machine::bundled().unwrap()
}

/// Table 4.2 of the thesis (deg).
pub const TABLE_4_2: [[f64; 3]; 8] = [
    [0.0, -25.0, -111.5],
    [5.7, -17.0, -106.0],
    [10.0, -10.0, -96.3],
    [20.0, -3.0, -81.0],
    [50.0, 11.5, -78.5],
    [70.0, 23.5, -60.2],
    [80.0, 34.5, -51.6],
    [90.0, 40.0, -42.0],
];

//! Shared helpers for the core's integration tests.
#![allow(dead_code, unused_imports)]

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
pub use hydroplan_core::reference::TABLE_4_2_DEG as TABLE_4_2;

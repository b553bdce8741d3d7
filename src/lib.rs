//! Hydroplan, the app: the Bevy front end ([`app`], behind the default `gui` feature) and the
//! headless command line ([`cli`], one file per command family) on top of the planner library
//! `hydroplan-core`; the trainee [`records`] (SQLite), the [`figure`]s and the display
//! [`units`] and [`palette`] serve both.

use std::path::{Path, PathBuf};

use anyhow::Context;
use hydroplan_core::Machine;

#[cfg(feature = "gui")]
pub mod app;
pub mod cli;
pub mod figure;
pub mod palette;
pub mod records;
pub mod units;

/// The machine: from `dir` when given, else the one built into the program.
pub fn load_machine(dir: Option<&Path>) -> anyhow::Result<Machine> {
    Ok(match dir {
        Some(d) => Machine::load(d).with_context(|| format!("the machine in {} does not load", d.display()))?,
        None => Machine::bundled().context("the bundled machine does not load")?,
    })
}

/// Per-user state folder, for the autosaved path and the trainee records: `$HYDROPLAN_STATE_DIR`, else
/// `$XDG_STATE_HOME/hydroplan`, else `$HOME/.local/state/hydroplan`.
pub fn default_state_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("HYDROPLAN_STATE_DIR") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_STATE_HOME").filter(|d| !d.is_empty()) {
        return PathBuf::from(d).join("hydroplan");
    }
    let home = std::env::var_os("HOME")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    home.join(".local/state/hydroplan")
}

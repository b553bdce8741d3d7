//! Hydroplan, the app: the Bevy front end ([`app`], behind the default `gui` feature) and the
//! headless command line ([`cli`]) on top of the planner library `hydroplan-core`.

use std::path::Path;

use anyhow::Context;
use hydroplan_core::Machine;

#[cfg(feature = "gui")]
pub mod app;
pub mod cli;
pub mod figure;

/// The machine: from `dir` when given, else the one built into the program.
pub fn load_machine(dir: Option<&Path>) -> anyhow::Result<Machine> {
    Ok(match dir {
        Some(d) => Machine::load_dir(d).with_context(|| format!("the machine in {} does not load", d.display()))?,
        None => Machine::bundled().context("the bundled machine does not load")?,
    })
}

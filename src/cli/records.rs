//! `hydroplan records list|export`: the stored runs as a table, or as JSON `{"runs": [...]}`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};

use crate::records::{Records, RunRecord, default_path};

/// `records` subcommands.
#[derive(Debug, Subcommand)]
pub(super) enum RecordsCommand {
    /// Every stored run, oldest first.
    List(RecordsArgs),
    /// One trainee's runs, oldest first.
    Export {
        /// The trainee's name.
        trainee: String,
        #[command(flatten)]
        args: RecordsArgs,
    },
}

/// Where the records are and where the JSON goes.
#[derive(Debug, Args)]
pub(super) struct RecordsArgs {
    /// The records file (default: records.sqlite in the state folder, beside the autosaved path:
    /// $HYDROPLAN_STATE_DIR, else ~/.local/state/hydroplan).
    #[arg(long, value_name = "FILE")]
    records: Option<PathBuf>,
    /// Write the runs as JSON here: {"runs": [...]}, each with trainee, started_at (RFC 3339),
    /// preset, payload_kg, time_s, optimal_time_s, ratio, max_deviation_m, fence_breaches and more.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

/// Runs a `records` subcommand. A missing records file is an error, not an empty list: a
/// mistyped `--records` must not look like a trainee with no runs, and a reader never creates one.
pub(super) fn run_records(cmd: RecordsCommand) -> Result<()> {
    let (args, runs) = match cmd {
        RecordsCommand::List(args) => {
            let r = open(&args)?;
            let runs = r.list_runs()?;
            (args, runs)
        }
        RecordsCommand::Export { trainee, args } => {
            let r = open(&args)?;
            let runs = r.runs_of(&trainee)?;
            (args, runs)
        }
    };
    match &args.json {
        Some(file) => {
            let text = serde_json::to_string_pretty(&serde_json::json!({ "runs": runs }))?;
            std::fs::write(file, text + "\n").with_context(|| format!("cannot write {}", file.display()))?;
            outln!("wrote {} run(s) to {}", runs.len(), file.display())?;
        }
        None => out!("{}", table(&runs))?,
    }
    Ok(())
}

fn open(args: &RecordsArgs) -> Result<Records> {
    let path = args.records.clone().unwrap_or_else(default_path);
    Ok(Records::open_existing(&path)?)
}

/// The runs as a table with units, one line each.
fn table(runs: &[RunRecord]) -> String {
    if runs.is_empty() {
        return "no runs stored\n".to_string();
    }
    let mut out = format!(
        "{:<16} {:<24} {:<28} {:>8} {:>8} {:>8} {:>6} {:>7} {:>6} {:>7}\n",
        "trainee", "started (UTC)", "preset", "payload", "time", "optimum", "ratio", "max dev", "fences", "arrived"
    );
    out += &format!(
        "{:<16} {:<24} {:<28} {:>8} {:>8} {:>8} {:>6} {:>7} {:>6} {:>7}\n",
        "", "", "", "kg", "s", "s", "", "m", "", ""
    );
    for r in runs {
        out += &format!(
            "{:<16} {:<24} {:<28} {:>8.0} {:>8.2} {:>8.2} {:>6.2} {:>7.3} {:>6} {:>7}\n",
            r.trainee,
            r.started_at,
            r.preset,
            r.payload_kg,
            r.time_s,
            r.optimal_time_s,
            r.ratio,
            r.max_deviation_m,
            r.fence_breaches,
            if r.arrived { "yes" } else { "no" }
        );
    }
    out
}

//! The progress line a long command keeps on stderr while it plans, on a terminal only.

use std::io::IsTerminal;
use std::sync::atomic::AtomicBool;

use anyhow::Result;
use hydroplan_core::{Machine, Plan, PlanRequest, Progress, ProgressEvent, plan};

/// Plans the request with a progress line on a terminal, labelled `label`.
pub(super) fn plan_with_progress(machine: &Machine, req: &PlanRequest, label: &str) -> Result<Plan> {
    Ok(with_progress(label, |progress| plan(machine, req, progress))?)
}

/// Runs `f` with a progress line on a terminal, labelled `label`, cleared when it returns.
pub(super) fn with_progress<T>(label: &str, f: impl FnOnce(&Progress) -> T) -> T {
    let tty = std::io::stderr().is_terminal();
    let cancel = AtomicBool::new(false);
    let report = |e: &ProgressEvent| {
        if tty && e.evaluations.is_multiple_of(25) {
            eprint!(
                "\r{label}: run {} · {} evaluations · best {:.3} s   ",
                e.run, e.evaluations, e.best_time_s
            );
        }
    };
    let progress = Progress {
        cancel: &cancel,
        on_event: &report,
    };
    let result = f(&progress);
    if tty {
        eprint!("\r{:width$}\r", "", width = label.len() + 60);
    }
    result
}

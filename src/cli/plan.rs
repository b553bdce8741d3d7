//! `hydroplan plan`: the plan's summary on stdout, its samples and summary to `--csv`/`--json`;
//! with `--fly`, the plan flown through the dynamic twin, in words and as the JSON's `flight`.

use anyhow::{Context, Result};
use clap::Args;
use hydroplan_core::energy::plan_energy;
use hydroplan_core::twin::Feedback;
use hydroplan_core::{Machine, Plan, export};

use super::flight::Flown;
use super::plan_flags::{Files, PlanArgs, plan_from_args, plan_request};

/// `plan` arguments: the planning flags, and `--fly`.
#[derive(Debug, Args)]
pub(super) struct PlanCmdArgs {
    /// Fly the plan through the dynamic twin with the tracking controller (as `simulate` does):
    /// a line in words on how close it flies and when it arrives, and the JSON gains `flight`
    /// (simulate's keys).
    #[arg(long)]
    fly: bool,
    #[command(flatten)]
    plan: PlanArgs,
}

/// `hydroplan plan`: plans the preset as the flags say and prints the summary.
pub(super) fn plan_cmd(files: &Files, c: &PlanCmdArgs) -> Result<()> {
    let a = &c.plan;
    let (machine, preset, req) = plan_request(files, a)?;
    let payload = req.payload_kg;
    let p = plan_from_args(&machine, &req, a)?;
    let name = preset.name.clone().unwrap_or_else(|| a.preset.clone());
    outln!("{name}")?;
    let crossover = p.options.crossover.unwrap_or(machine.hydraulics.crossover_on());
    outln!(
        "  {} knots, payload {payload} kg, {} λ, cross-overs {}, braking {}",
        p.knots_joint.len(),
        p.lambda_method.name(),
        if crossover { "on" } else { "off" },
        p.options.braking.name()
    )?;
    outln!(
        "  lower bound V0' (3.48):  {} s (sum {:.3} s)",
        fmt_list(&p.v0_lower_bound),
        p.v0_lower_bound.iter().sum::<f64>()
    )?;
    outln!(
        "  first feasible vertex:   {:.3} s (λ = {:.3})",
        p.start_time_s,
        p.lambda_v0
    )?;
    for (i, r) in p.runs.iter().enumerate() {
        let note = if r.converged { "" } else { " (evaluation cap reached)" };
        outln!(
            "  run {}: {:.3} s -> {:.3} s in {} evaluations{note}",
            i + 1,
            r.start_time_s,
            r.final_time_s,
            r.evaluations
        )?;
    }
    outln!(
        "  motion time:             {:.3} s ({} timing; constant scaling {:.3} s; grid {})",
        p.duration(),
        p.timing.name(),
        p.constant_scaling_time_s,
        p.grid
    )?;
    let least = p.samples().iter().map(|s| s.tip_margin).fold(f64::INFINITY, f64::min);
    match p.options.min_tip_margin {
        Some(m) => outln!("  least tip margin:        {least:.3} (minimum {m})")?,
        None => outln!("  least tip margin:        {least:.3} (no stability constraint)")?,
    }
    outln!("  intervals h_i:           {} s", fmt_list(p.intervals()))?;
    let evals = p.evaluations();
    if evals == 0 {
        outln!(
            "  planning time:           {:.0} ms (the given intervals, no search)",
            p.planning_ms
        )?;
    } else {
        outln!(
            "  planning time:           {:.0} ms ({evals} evaluations, {:.0} µs per evaluation)",
            p.planning_ms,
            p.planning_ms * 1e3 / evals as f64
        )?;
    }
    let energy = plan_energy(&machine, &p);
    outln!(
        "  pump energy:             {:.1} kJ, fuel {:.1} g ({:.0} % through the open centres)",
        energy.energy_kj,
        energy.fuel_g,
        100.0 * energy.share_open_centre()
    )?;
    let flown = if c.fly {
        let f = Flown::fly(&machine, &p, Feedback::Track)?;
        outln!("  flown (track):           {}", f.flight.summary())?;
        Some(f)
    } else {
        None
    };
    write_plan_exports(&machine, &p, a, flown.as_ref())
}

/// The plan's `--csv` and `--json` files, where asked (the JSON with the plan's energy and fuel).
pub(super) fn write_exports(machine: &Machine, p: &Plan, a: &PlanArgs) -> Result<()> {
    write_plan_exports(machine, p, a, None)
}

/// [`write_exports`], the JSON with the plan's flight under `flight` where it was flown.
fn write_plan_exports(machine: &Machine, p: &Plan, a: &PlanArgs, flown: Option<&Flown>) -> Result<()> {
    if let Some(path) = &a.csv {
        let f = std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
        export::write_csv(p, std::io::BufWriter::new(f)).with_context(|| format!("cannot write {}", path.display()))?;
        outln!("  wrote {} ({} rows)", path.display(), p.samples().len())?;
    }
    if let Some(path) = &a.json {
        let mut v = export::to_json(p);
        export::insert_energy(&mut v, &plan_energy(machine, p));
        if let (Some(f), Some(map)) = (flown, v.as_object_mut()) {
            map.insert("flight".to_string(), f.to_json());
        }
        let text = serde_json::to_string_pretty(&v)?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        outln!("  wrote {}", path.display())?;
    }
    Ok(())
}

/// Numbers as `1.234 5.678` (s, three decimals).
fn fmt_list(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(" ")
}

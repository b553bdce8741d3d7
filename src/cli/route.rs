//! `hydroplan route`: the fastest route through the work cell, from a preset's first knot to its
//! last (or `--from`/`--to`), with a progress line on a terminal; the winner is flown through the
//! dynamic twin after the search, in words and as the JSON's `flight`.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, bail};
use clap::Args;
use hydroplan_core::energy::plan_energy;
use hydroplan_core::twin::Feedback;
use hydroplan_core::{Knots, PlanOptions, PlanRequest, RouteEvent, RouteProgress, RouteRequest, export, route};

use super::flight::Flown;
use super::plan_flags::{Common, Files, ReserveArg, load, options};

/// `route` arguments.
#[derive(Debug, Args)]
pub(super) struct RouteArgs {
    /// Preset: a file, or a bundled name (`hydroplan presets` lists them); its work cell, payload
    /// and (without --from/--to) its first and last knot.
    preset: String,
    /// Start here instead of the preset's first knot: X,Y,Z (m).
    #[arg(
        long,
        value_name = "X,Y,Z",
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "to"
    )]
    from: Option<Vec<f64>>,
    /// End here instead of the preset's last knot: X,Y,Z (m).
    #[arg(
        long,
        value_name = "X,Y,Z",
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "from"
    )]
    to: Option<Vec<f64>>,
    /// Spacing of the joint-space roadmap (degrees, every joint).
    #[arg(long, value_name = "R", default_value_t = 15.0)]
    resolution: f64,
    /// Time the search may take before it reports its best and the gap to the bound (s); the
    /// knot-tolerance polish comes after.
    #[arg(long, value_name = "S", default_value_t = 4.0)]
    time_budget: f64,
    /// Payload at the grapple (kg); overrides the preset's.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    payload: Option<f64>,
    /// Write the route's plan as JSON here (plan's keys and the route's).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write the route's samples as CSV here (plan's columns).
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    #[command(flatten)]
    reserve: ReserveArg,
    #[command(flatten)]
    common: Common,
}

/// `--from`/`--to` as a point.
fn point(flag: &str, v: &[f64]) -> Result<[f64; 3]> {
    match v {
        &[x, y, z] if [x, y, z].iter().all(|c| c.is_finite()) => Ok([x, y, z]),
        _ => bail!("{flag} needs three numbers X,Y,Z (m), got {v:?}"),
    }
}

/// `hydroplan route`: searches the roadmap, prints the taught and the route's time.
pub(super) fn route_cmd(files: &Files, a: &RouteArgs) -> Result<()> {
    let (machine, preset) = load(files, &a.preset)?;
    let payload = a.payload.unwrap_or(preset.payload_kg);
    let (knots, taught) = match (&a.from, &a.to) {
        (Some(f), Some(t)) => (Knots::Cartesian(vec![point("--from", f)?, point("--to", t)?]), false),
        _ => (preset.knots.clone(), true),
    };
    let req = RouteRequest {
        resolution_deg: a.resolution,
        time_budget_s: a.time_budget,
        ..RouteRequest::new(
            PlanRequest {
                options: PlanOptions {
                    reserve: a.reserve.or_default(),
                    ..options(&a.common)
                },
                scene: preset.scene.clone(),
                ..PlanRequest::new(knots, payload)
            },
            taught,
        )
    };
    let tty = std::io::stderr().is_terminal();
    let cancel = AtomicBool::new(false);
    let report = |e: &RouteEvent| {
        if tty {
            eprint!(
                "\rrouting: {} candidates · best {:.3} s · bound {:.3} s   ",
                e.candidates_planned, e.best_time_s, e.bound_s
            );
        }
    };
    let found = route(
        &machine,
        &req,
        &RouteProgress {
            cancel: &cancel,
            on_event: &report,
        },
    );
    if tty {
        eprint!("\r{:70}\r", "");
    }
    let r = found?;
    let name = preset.name.clone().unwrap_or_else(|| a.preset.clone());
    outln!("{name}")?;
    outln!(
        "  roadmap:                 {} deg, {} nodes, {} edges; payload {payload} kg",
        a.resolution,
        r.roadmap_size.0,
        r.roadmap_size.1
    )?;
    match r.taught_time_s {
        Some(t) => outln!("  taught path:             {t:.3} s")?,
        None if taught => outln!("  taught path:             infeasible")?,
        None => outln!("  taught path:             none (--from/--to)")?,
    }
    outln!(
        "  route:                   {:.3} s through {} knots ({} candidates planned in {:.2} s)",
        r.route_time_s,
        r.route_knots_xyz.len(),
        r.candidates_planned,
        r.search_time_s
    )?;
    if r.proved_best_on_roadmap {
        outln!(
            "  lower bound:             {:.3} s: the route is the best on this roadmap",
            r.lower_bound_s
        )?;
    } else {
        outln!(
            "  lower bound:             {:.3} s: the time budget ran out, a roadmap route may be up to {:.3} s faster",
            r.lower_bound_s,
            r.route_time_s - r.lower_bound_s
        )?;
    }
    outln!(
        "  after the polish:        {:.3} s (knots within 0.1 m)",
        r.plan.duration()
    )?;
    let flown = Flown::fly(&machine, &r.plan, Feedback::Track)?;
    outln!("  flown (track):           {}", flown.flight.summary())?;
    if let Some(path) = &a.csv {
        let f = std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
        export::write_csv(&r.plan, std::io::BufWriter::new(f))
            .with_context(|| format!("cannot write {}", path.display()))?;
        outln!("  wrote {} ({} rows)", path.display(), r.plan.samples().len())?;
    }
    if let Some(path) = &a.json {
        let mut v = export::route_to_json(&r);
        export::insert_energy(&mut v, &plan_energy(&machine, &r.plan));
        if let Some(map) = v.as_object_mut() {
            map.insert("flight".to_string(), flown.to_json());
        }
        let text = serde_json::to_string_pretty(&v)?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        outln!("  wrote {}", path.display())?;
    }
    Ok(())
}

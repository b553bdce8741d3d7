//! `hydroplan study …`: the thesis's studies as tables on stdout (and CSV/JSON where asked), and
//! our time–fuel study in [`energy`].

mod energy;
mod reserve;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use hydroplan_core::planner::{
    PayloadStart, PayloadStudyRow, RunSummary, crossover_study, study_knots, study_path_error, study_payload,
};
use hydroplan_core::{Progress, demos};

use super::plan_flags::{Common, Files, load, options, preset_request};
use super::progress::with_progress;
use crate::load_machine;

#[derive(Debug, Subcommand)]
pub(super) enum Study {
    /// Table 4.1: motion time against the number of control variables (3, 5, 7, 9).
    Knots(StudyArgs),
    /// Motion time at 0, 500 and 5000 kg payload; with --from-optimum Sec. 4.1's workflow.
    Payload(PayloadArgs),
    /// Motion time at 0, 500 and 5000 kg without and with the cross-over valves (Sec. 2.1).
    Crossover(StudyArgs),
    /// Fig. 4.39: the distance of the planned grapple path from the polyline through the
    /// preset's knots against the knot count (knots re-sampled along that polyline).
    PathError(PathErrorArgs),
    /// Sec. 3.2.1: the one-, two- and three-link demonstrations (eq. 3.24) at 0, 500, 1000 kg.
    Actuator(ActuatorArgs),
    /// Ours: pump energy and fuel of the plan's motion stretched to σ times its minimum time,
    /// uniformly and with the least-pump-energy timing of the same path (every `plan` flag;
    /// --json and --csv write the study).
    Energy(energy::EnergyStudyArgs),
    /// Ours: the price of flying: the preset planned with each reserve held back for the
    /// feedback (--reserve 0,0.05,0.1,0.2), each plan flown with the tracking controller.
    Reserve(reserve::ReserveStudyArgs),
}

/// Runs a `study` subcommand.
pub(super) fn run_study(files: &Files, s: Study) -> Result<()> {
    match s {
        Study::Knots(a) => study_knots_cmd(files, &a),
        Study::Payload(a) => study_payload_cmd(files, &a),
        Study::PathError(a) => study_path_error_cmd(files, &a),
        Study::Actuator(a) => study_actuator(files, &a),
        Study::Crossover(a) => study_crossover(files, &a),
        Study::Energy(a) => energy::study_energy_cmd(files, &a),
        Study::Reserve(a) => reserve::study_reserve_cmd(files, &a),
    }
}

#[derive(Debug, Args)]
pub(super) struct ActuatorArgs {
    /// Write every sample (pressures, spools, available and desired flows, k) as CSV here.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Samples per demonstration (plus the last).
    #[arg(long, value_name = "N", default_value_t = 200)]
    samples: usize,
}

#[derive(Debug, Args)]
pub(super) struct StudyArgs {
    /// Preset: a file, or a bundled name (`hydroplan presets` lists them).
    preset: String,
    /// Also write the table as CSV here.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Payload for `study knots` (kg); overrides the preset's. The payload and cross-over
    /// studies set each row's payload themselves and refuse it.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    payload: Option<f64>,
    /// Knot counts for `study knots` [default: 4,6,8,10,14,20]; the other studies refuse it.
    #[arg(long, value_name = "N,…", value_delimiter = ',')]
    counts: Option<Vec<usize>>,
    /// Also write the study as JSON here: {"rows": [...]}.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    #[command(flatten)]
    common: Common,
}

/// Knot counts of `study knots` when `--counts` is not given.
const KNOT_STUDY_COUNTS: [usize; 6] = [4, 6, 8, 10, 14, 20];

impl StudyArgs {
    /// Refuses the flags only `study knots` reads, naming them, so a study never ignores one.
    fn refuse_knot_flags(&self, study: &str) -> Result<()> {
        if self.payload.is_some() {
            bail!("study {study} sets each row's payload itself; leave out --payload");
        }
        if self.counts.is_some() {
            bail!("study {study} plans the preset's own knots; --counts is for study knots and study path-error");
        }
        Ok(())
    }
}

/// `study payload` arguments: the study's, and where each payload's search starts.
#[derive(Debug, Args)]
pub(super) struct PayloadArgs {
    #[command(flatten)]
    study: StudyArgs,
    /// Sec. 4.1's workflow: plan at 0 kg, then for each payload above 0 convert the 0 kg optimum's
    /// intervals for it (what-if, constant timing) and optimize again from there.
    #[arg(long)]
    from_optimum: bool,
}

/// `study path-error` arguments.
#[derive(Debug, Args)]
pub(super) struct PathErrorArgs {
    /// Preset: a file, or a bundled name (`hydroplan presets` lists them).
    preset: String,
    /// Knot counts, each re-sampled at equal arc length along the polyline through the preset's knots.
    #[arg(long, value_name = "N,…", value_delimiter = ',', default_value = "2,4,8,16")]
    counts: Vec<usize>,
    /// Payload (kg); overrides the preset's.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    payload: Option<f64>,
    /// Also write the table as CSV here.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Also write the study as JSON here: {"rows": [...]}.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    #[command(flatten)]
    common: Common,
}

/// A study's `--counts`: every path needs at least 2 knots.
fn check_counts(counts: &[usize]) -> Result<()> {
    if let Some(n) = counts.iter().find(|n| **n < 2) {
        bail!("--counts {n}: a path needs at least 2 knots");
    }
    Ok(())
}

/// The run columns of a study's row: start and final motion time (s) of the first two simplex
/// runs, as many as ran (the label and the evaluations are the row's other columns).
fn study_row(runs: &[RunSummary]) -> Vec<f64> {
    let mut row = Vec::new();
    for r in runs.iter().take(2) {
        row.push(r.start_time_s);
        row.push(r.final_time_s);
    }
    row
}

/// Prints a study's table (label, the runs of [`study_row`], the evaluations, then the
/// `extra` columns named in `extra_head`, in s) and writes it as CSV to `csv`.
fn print_table(head: &str, rows: &[(String, Vec<f64>, usize)], csv: Option<&Path>) -> Result<()> {
    print_table_with(head, &[], rows, &[], csv)
}

fn print_table_with(
    head: &str,
    extra_head: &[&str],
    rows: &[(String, Vec<f64>, usize)],
    extra: &[Vec<f64>],
    csv: Option<&Path>,
) -> Result<()> {
    let shown: String = extra_head.iter().map(|h| format!(" | {h:>14}")).collect();
    outln!("{head:>10} | run 1 start | run 1 final | run 2 start | run 2 final | evaluations{shown}")?;
    let named: String = extra_head.iter().map(|h| format!(",{h}")).collect();
    let mut text = format!(
        "{},run1_start_s,run1_final_s,run2_start_s,run2_final_s,evaluations{named}\n",
        head.trim().replace(' ', "_")
    );
    for (i, (label, v, evals)) in rows.iter().enumerate() {
        let more = extra.get(i).map_or(&[][..], Vec::as_slice);
        let cells: Vec<String> = v.iter().map(|x| format!("{x:>11.3}")).collect();
        let shown: String = more.iter().map(|x| format!(" | {x:>14.3}")).collect();
        outln!("{label:>10} | {} | {evals:>11}{shown}", cells.join(" | "))?;
        let named: String = more.iter().map(|x| format!(",{x:.6}")).collect();
        text.push_str(&format!(
            "{label},{},{evals}{named}\n",
            v.iter().map(|x| format!("{x:.6}")).collect::<Vec<_>>().join(",")
        ));
    }
    if let Some(path) = csv {
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        outln!("wrote {}", path.display())?;
    }
    Ok(())
}

fn study_knots_cmd(files: &Files, a: &StudyArgs) -> Result<()> {
    let (machine, preset) = load(files, &a.preset)?;
    let counts = a.counts.as_deref().unwrap_or(&KNOT_STUDY_COUNTS);
    check_counts(counts)?;
    let req = preset_request(&preset, a.payload.unwrap_or(preset.payload_kg), options(&a.common));
    let study = with_progress("knot study", |progress| study_knots(&machine, &req, counts, progress))?;
    let rows: Vec<(String, Vec<f64>, usize)> = study
        .iter()
        .map(|r| ((r.knots - 1).to_string(), study_row(&r.runs), r.evaluations))
        .collect();
    print_table("variables", &rows, a.csv.as_deref())?;
    write_rows_json(a.json.as_deref(), &study)
}

/// Writes `{"rows": rows}` as JSON to `path`, where one is given.
fn write_rows_json(path: Option<&Path>, rows: &impl serde::Serialize) -> Result<()> {
    if let Some(path) = path {
        let text = serde_json::to_string_pretty(&serde_json::json!({ "rows": rows }))?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        outln!("wrote {}", path.display())?;
    }
    Ok(())
}

fn study_payload_cmd(files: &Files, a: &PayloadArgs) -> Result<()> {
    a.study.refuse_knot_flags("payload")?;
    let (machine, preset) = load(files, &a.study.preset)?;
    // The study sets each row's payload itself.
    let req = preset_request(&preset, 0.0, options(&a.study.common));
    let start = if a.from_optimum {
        PayloadStart::FromOptimum
    } else {
        PayloadStart::LowerBound
    };
    let study = with_progress("payload study", |progress| {
        study_payload(&machine, &req, start, progress)
    })?;
    let rows: Vec<(String, Vec<f64>, usize)> = study
        .iter()
        .map(|r| (format!("{}", r.payload_kg), study_row(&r.runs), r.evaluations))
        .collect();
    let what_if = |r: &PayloadStudyRow| r.what_if_time_s.into_iter();
    let extra: Vec<Vec<f64>> = study
        .iter()
        .map(|r| [r.start_time_s, r.final_time_s].into_iter().chain(what_if(r)).collect())
        .collect();
    let heads: &[&str] = if a.from_optimum {
        &["start_time_s", "final_time_s", "what_if_time_s"]
    } else {
        &["start_time_s", "final_time_s"]
    };
    print_table_with("payload kg", heads, &rows, &extra, a.study.csv.as_deref())?;
    write_rows_json(a.study.json.as_deref(), &study)
}

fn study_path_error_cmd(files: &Files, a: &PathErrorArgs) -> Result<()> {
    let (machine, preset) = load(files, &a.preset)?;
    check_counts(&a.counts)?;
    let req = preset_request(&preset, a.payload.unwrap_or(preset.payload_kg), options(&a.common));
    let rows = with_progress("path-error study", |progress| {
        study_path_error(&machine, &req, &a.counts, progress)
    })?;
    outln!("{:>6} | max error m | mean error m | motion time s", "knots")?;
    let mut text = String::from("knots,max_error_m,mean_error_m,motion_time_s\n");
    for r in &rows {
        outln!(
            "{:>6} | {:>11.4} | {:>12.4} | {:>13.3}",
            r.knots,
            r.max_error_m,
            r.mean_error_m,
            r.motion_time_s
        )?;
        text.push_str(&format!(
            "{},{:.9},{:.9},{:.6}\n",
            r.knots, r.max_error_m, r.mean_error_m, r.motion_time_s
        ));
    }
    if let Some(path) = &a.csv {
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        outln!("wrote {}", path.display())?;
    }
    write_rows_json(a.json.as_deref(), &rows)
}

fn study_actuator(files: &Files, a: &ActuatorArgs) -> Result<()> {
    let machine = load_machine(files.machine.as_deref())?;
    let runs = demos::run_all(&machine, a.samples.max(1));
    outln!(
        "{:>10} | {:>7} | {:>6} | max P1 MPa | max P2 MPa | max P1+P2 | min Q avail L/min | min k",
        "demo",
        "payload",
        "T s"
    )?;
    for r in &runs {
        let s = &r.samples;
        let max = |f: &dyn Fn(&hydroplan_core::Sample) -> f64| s.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        let min = |f: &dyn Fn(&hydroplan_core::Sample) -> f64| s.iter().map(f).fold(f64::INFINITY, f64::min);
        outln!(
            "{:>10} | {:>7} | {:>6.2} | {:>10.2} | {:>10.2} | {:>9.2} | {:>17.1} | {:>5.3}",
            r.demo,
            r.payload_kg,
            s.last().map_or(0.0, |x| x.t),
            max(&|x| x.hydraulics.p1 / 1e6),
            max(&|x| x.hydraulics.p2 / 1e6),
            max(&|x| (x.hydraulics.p1 + x.hydraulics.p2) / 1e6),
            min(&|x| x.hydraulics.q_available * 60_000.0),
            min(&|x| x.hydraulics.k),
        )?;
    }
    if let Some(path) = &a.csv {
        let f = std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
        demos::write_csv(&runs, std::io::BufWriter::new(f))
            .with_context(|| format!("cannot write {}", path.display()))?;
        outln!(
            "wrote {} ({} rows)",
            path.display(),
            runs.iter().map(|r| r.samples.len()).sum::<usize>()
        )?;
    }
    Ok(())
}

fn study_crossover(files: &Files, a: &StudyArgs) -> Result<()> {
    a.refuse_knot_flags("crossover")?;
    let (machine, preset) = load(files, &a.preset)?;
    if a.common.crossover.is_some() {
        bail!("study crossover plans both circuits; leave out --crossover");
    }
    eprintln!("planning 3 payloads x 2 circuits ...");
    // The study sets each row's payload itself.
    let req = preset_request(&preset, 0.0, options(&a.common));
    let rows = crossover_study(&machine, &req, &Progress::none())?;
    outln!("{:>10} | without cross-overs | with cross-overs | change", "payload kg")?;
    let mut text = String::from("payload_kg,without_s,with_s\n");
    for r in &rows {
        outln!(
            "{:>10} | {:>17.3} s | {:>14.3} s | {:+6.1} %",
            r.payload_kg,
            r.without_s,
            r.with_s,
            100.0 * (r.with_s / r.without_s - 1.0)
        )?;
        text.push_str(&format!("{},{:.6},{:.6}\n", r.payload_kg, r.without_s, r.with_s));
    }
    if let Some(path) = &a.csv {
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        outln!("wrote {}", path.display())?;
    }
    write_rows_json(a.json.as_deref(), &rows)
}

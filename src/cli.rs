//! The command line: `hydroplan` opens the app; `hydroplan plan|study …` plans headless.
//! Without the `gui` feature the window, `--screenshot` and `replay` answer that they need it.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use hydroplan_core::energy::plan_energy;
use hydroplan_core::planner::{
    PayloadStart, PayloadStudyRow, RunSummary, crossover_study, study_knots, study_path_error, study_payload,
};
use hydroplan_core::preset::KnotTolerance;
use hydroplan_core::{
    BoxLimits, Intervals, JerkLimit, Knots, LambdaMethod, Machine, Plan, PlanOptions, PlanRequest, Preset, Progress,
    ProgressEvent, RouteEvent, RouteProgress, RouteRequest, Search, Timing, demos, export, plan, resample_knots, route,
};

#[cfg(feature = "gui")]
use crate::app::controller::ControlMode;
#[cfg(feature = "gui")]
use crate::app::{GuiOptions, run_gui};
use crate::load_machine;

/// Minimum-time motion planner for a hydraulic log loader (Dilimot 1999).
#[derive(Debug, Parser)]
#[command(
    name = "hydroplan",
    version,
    about,
    after_help = "Without a command, hydroplan opens the app window. The window, --screenshot and `replay` run the app and need the `gui` feature (on by default); `plan`, `figure`, `simulate`, `study`, `check`, `presets` and `records` do not (`cargo install --path . --no-default-features` builds them without Bevy)."
)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Machine folder holding cat215b.urdf and hydraulics.toml (default: the bundled Cat 215B).
    #[arg(long, value_name = "DIR", global = true)]
    machine: Option<PathBuf>,
    /// Folder of extra presets, opened by name before the bundled ones.
    #[arg(long, value_name = "DIR", global = true)]
    presets: Option<PathBuf>,
    /// Open this preset (a file, or a bundled name such as example1_pick_and_place) instead of
    /// the last taught path.
    #[arg(long, global = false)]
    preset: Option<String>,
    /// Render the window once at --at seconds of playback, save a PNG here and exit (needs the
    /// `gui` feature).
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// Playback time for --screenshot (s).
    #[arg(long)]
    at: Option<f64>,
    /// Control mode to open in: mouse, teach (jog and capture) or teleop (drive the valves).
    #[arg(long, value_enum, default_value_t = ModeArg::Mouse)]
    mode: ModeArg,
    /// Teleop's mouse levers at start: swing,boom,stick, each −1 … 1 (positive = swing left,
    /// boom up, stick out), e.g. `--mode teleop --levers 1,0,1` to show the stick starved.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    levers: Option<Vec<f64>>,
    /// The app's trainee records (SQLite) instead of `records.sqlite` in the state folder.
    #[arg(long, value_name = "FILE")]
    records: Option<PathBuf>,
    /// Report on stderr why the planner did what it did (each fallback it took): -v for info,
    /// -vv for debug; without it only warnings (headless commands; the app logs through Bevy).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
}

/// `--mode` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ModeArg {
    Mouse,
    Teach,
    Teleop,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Plan the fastest feasible motion along a preset's path and print a summary.
    Plan(PlanArgs),
    /// List the presets that open by name: the bundled ones and those in --presets DIR.
    Presets,
    /// Check the taught path without planning: reach and limits of every knot, the joint limits
    /// along the path, collisions with the work cell; exit code 0 when clean, 1 otherwise.
    Check(CheckArgs),
    /// Find the fastest route from a preset's first to its last knot (or --from/--to) through its
    /// work cell: a joint-space roadmap searched in the order of a lower bound, each candidate
    /// fully planned, the best polished; prints the taught and the route's time.
    Route(RouteArgs),
    /// Plan as `plan` does (with every flag of plan), then fly the plan through the dynamic
    /// model of the machine (oil compressibility, valve lags, pump regulator, relief valves):
    /// how far the grapple strays from the planned path, the pressures, the pumps' energy.
    /// --csv and --json write the simulation's samples and summary.
    Simulate(crate::simulate::SimulateArgs),
    /// Reproduce the thesis's studies.
    #[command(subcommand)]
    Study(Study),
    /// Plan a preset as `plan` does and draw one of the app's plots to a PNG or SVG file.
    Figure(FigureArgs),
    /// Apply a script of path edits and plan commands headless, through the app's own logic and
    /// autosave (one line per frame; see `hydroplan replay --help`). Needs the `gui` feature.
    Replay(ReplayArgs),
    /// Trainees' scored runs stored in the records file: `list` them all, or `export` one trainee's.
    #[command(subcommand)]
    Records(crate::records::RecordsCommand),
}

/// `route` arguments.
#[derive(Debug, Args)]
struct RouteArgs {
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
    common: Common,
}

/// `check` arguments.
#[derive(Debug, Args)]
struct CheckArgs {
    /// Preset: a file, or a bundled name (`hydroplan presets` lists them).
    preset: String,
    /// Payload at the grapple (kg); overrides the preset's.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    payload: Option<f64>,
}

/// `replay` arguments.
#[derive(Debug, Args)]
#[command(
    after_help = "Script lines (# starts a comment): move K X Y Z (m) · payload KG · append · delete K · select K · undo · redo · plan · wait-plan · frames N (1/60 s each) · trainee NAME · mode teleop|teach|mouse · record · levers S B T (held until the next levers line) · wait-stop.\nThe path is the autosaved one ($HYDROPLAN_STATE_DIR, else ~/.local/state/hydroplan) unless --preset is given; every edit is autosaved there."
)]
struct ReplayArgs {
    /// The script file.
    script: PathBuf,
    /// Start from this preset (a file or a bundled name) instead of the autosaved path.
    #[arg(long)]
    preset: Option<String>,
    /// Store the runs a `trainee` line signs in for here instead of `records.sqlite` in the state folder.
    #[arg(long, value_name = "FILE")]
    records: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct Common {
    /// Use the thesis's one-shot λ = 1/min k instead of the exact feasible scaling.
    #[arg(long)]
    one_shot_lambda: bool,
    /// Least tip-over margin every sample keeps (1 = fully stable, 0 = on a tipping line);
    /// default 0.1.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    min_tip_margin: Option<f64>,
    /// Plan without the tip-over stability constraint.
    #[arg(long, conflicts_with = "min_tip_margin")]
    no_tip_constraint: bool,
    /// Cross-over valves (Sec. 2.1) on or off, overriding the machine file's `[crossover] enabled`.
    #[arg(long, value_enum, value_name = "on|off")]
    crossover: Option<OnOff>,
}

/// `--crossover` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum OnOff {
    On,
    Off,
}

#[derive(Debug, Args)]
pub(crate) struct PlanArgs {
    /// Preset: a file, or a bundled name (`hydroplan presets` lists them).
    pub(crate) preset: String,
    /// How far the planner may move each inner knot (m) to shorten the motion and keep it clear
    /// of the work cell; overrides the preset's `knot_tolerance_m`.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    knot_tolerance: Option<f64>,
    /// Payload at the grapple (kg); overrides the preset's.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub(crate) payload: Option<f64>,
    /// Re-sample the path to this many knots (equal arc length).
    #[arg(long, value_name = "N")]
    knots: Option<usize>,
    /// Write the plan as JSON here.
    #[arg(long, value_name = "FILE")]
    pub(crate) json: Option<PathBuf>,
    /// Write the plan's samples as CSV here.
    #[arg(long, value_name = "FILE")]
    pub(crate) csv: Option<PathBuf>,
    /// Timing of the reported motion: optimal (time-optimal along the spline) or constant (λ).
    #[arg(long, value_enum, default_value_t = TimingArg::Optimal)]
    timing: TimingArg,
    /// Search over the intervals: default (restarts while a run gains 1 % of the time) or simplex (the thesis's).
    #[arg(long, value_enum, default_value_t = SearchArg::Default)]
    search: SearchArg,
    /// Plan the spline with these intervals h_i (s), one per pair of knots; skips the search.
    #[arg(long, value_name = "H1,…,Hn", value_delimiter = ',', allow_hyphen_values = true)]
    intervals: Option<Vec<f64>>,
    /// Joint boxes replacing the hydraulic model: velocities (deg/s) : accelerations (deg/s²).
    #[arg(long, value_name = "V1,V2,V3:A1,A2,A3", allow_hyphen_values = true)]
    box_limits: Option<String>,
    /// Grid intervals of the optimal parameterization (at least 10).
    #[arg(long, value_name = "N")]
    grid: Option<usize>,
    /// Joint jerk bound of the optimal timing: none, machine (motion.toml), or deg/s³.
    #[arg(long, value_name = "none|machine|DEG_S3", allow_hyphen_values = true)]
    jerk_limit: Option<String>,
    #[command(flatten)]
    common: Common,
}

/// `figure` arguments: `plan`'s, the plot, the file, the instant.
#[derive(Debug, Args)]
struct FigureArgs {
    #[command(flatten)]
    plan: PlanArgs,
    /// The plot: flows (desired flows and pump flow), scaling (k1, k2, k, λ), velocities (joint
    /// velocities) or gauges (the state at --at as bars).
    #[arg(long, value_name = "NAME")]
    plot: crate::figure::PlotKind,
    /// The file to write: .png (1280×720 pixels) or .svg.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Instant (s) the gauges show, or the time plots' cursor; default for gauges: the busiest
    /// instant (the most flow demanded of one pump).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    at: Option<f64>,
}

/// `--timing` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum TimingArg {
    Optimal,
    Constant,
}

/// `--search` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum SearchArg {
    Default,
    Simplex,
}

/// `--box-limits V1,V2,V3:A1,A2,A3` (deg/s, deg/s²) as rad/s, rad/s².
fn parse_box_limits(text: &str) -> Result<BoxLimits> {
    let usage = "--box-limits needs V1,V2,V3:A1,A2,A3 (three positive velocities in deg/s, a colon, three positive accelerations in deg/s²)";
    let Some((v, a)) = text.split_once(':') else {
        bail!("{usage}, got {text:?}")
    };
    let three = |part: &str| -> Result<[f64; 3]> {
        let vals: Vec<f64> = part
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| anyhow::anyhow!("{usage}, got {text:?}"))?;
        match vals.as_slice() {
            &[x, y, z] if [x, y, z].iter().all(|v| v.is_finite() && *v > 0.0) => Ok([x, y, z].map(f64::to_radians)),
            _ => bail!("{usage}, got {text:?}"),
        }
    };
    Ok(BoxLimits {
        velocity: three(v)?,
        acceleration: three(a)?,
    })
}

/// `--jerk-limit none|machine|DEG_S3`.
fn parse_jerk_limit(text: &str) -> Result<JerkLimit> {
    match text.trim() {
        "none" => Ok(JerkLimit::Off),
        "machine" => Ok(JerkLimit::Machine),
        v => match v.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Ok(JerkLimit::Value(x.to_radians())),
            _ => bail!("--jerk-limit needs none, machine or a positive number of deg/s³, got {text:?}"),
        },
    }
}

/// The plan options the `plan` flags set, on top of the common ones.
fn plan_options(a: &PlanArgs) -> Result<PlanOptions> {
    let base = options(&a.common);
    Ok(PlanOptions {
        timing: match a.timing {
            TimingArg::Optimal => Timing::Optimal,
            TimingArg::Constant => Timing::Constant,
        },
        search: match a.search {
            SearchArg::Default => Search::Default,
            SearchArg::Simplex => Search::Simplex,
        },
        box_limits: a.box_limits.as_deref().map(parse_box_limits).transpose()?,
        grid: a.grid.unwrap_or(base.grid),
        jerk_limit: a
            .jerk_limit
            .as_deref()
            .map(parse_jerk_limit)
            .transpose()?
            .unwrap_or(base.jerk_limit),
        ..base
    })
}

#[derive(Debug, Subcommand)]
enum Study {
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
    Energy(crate::energy::EnergyStudyArgs),
}

#[derive(Debug, Args)]
struct ActuatorArgs {
    /// Write every sample (pressures, spools, available and desired flows, k) as CSV here.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Samples per demonstration (plus the last).
    #[arg(long, value_name = "N", default_value_t = 200)]
    samples: usize,
}

#[derive(Debug, Args)]
struct StudyArgs {
    /// Preset: a file, or a bundled name (`hydroplan presets` lists them).
    preset: String,
    /// Also write the table as CSV here.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Payload for `study knots` (kg); overrides the preset's.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    payload: Option<f64>,
    /// Knot counts for `study knots`.
    #[arg(long, value_name = "N,…", value_delimiter = ',', default_value = "4,6,8,10,14,20")]
    counts: Vec<usize>,
    /// Also write the study as JSON here: {"rows": [...]} (`study knots`, `study payload`).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    #[command(flatten)]
    common: Common,
}

/// `study payload` arguments: the study's, and where each payload's search starts.
#[derive(Debug, Args)]
struct PayloadArgs {
    #[command(flatten)]
    study: StudyArgs,
    /// Sec. 4.1's workflow: plan at 0 kg, then for each payload above 0 convert the 0 kg optimum's
    /// intervals for it (what-if, constant timing) and optimize again from there.
    #[arg(long)]
    from_optimum: bool,
}

/// `study path-error` arguments.
#[derive(Debug, Args)]
struct PathErrorArgs {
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

/// Runs the command line; errors are printed as one line and give exit code 1.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    // The window and `replay` run the app, whose Bevy logger takes the planner's events.
    if !matches!(cli.command, None | Some(Command::Replay(_))) {
        install_tracing(cli.verbose);
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// The planner's `tracing` events on stderr, at info with `-v`, debug with `-vv`, else warnings.
fn install_tracing(verbose: u8) {
    let level = match verbose {
        0 => tracing::Level::WARN,
        1 => tracing::Level::INFO,
        _ => tracing::Level::DEBUG,
    };
    let subscriber = tracing_subscriber::fmt()
        .with_max_level(level)
        .with_writer(std::io::stderr)
        .with_target(false)
        .without_time()
        .finish();
    // Only fails where a subscriber is already installed, which then keeps the events.
    let _ = tracing::subscriber::set_global_default(subscriber);
}

fn run(cli: Cli) -> Result<()> {
    let files = Files {
        machine: cli.machine.clone(),
        presets: cli.presets.clone(),
    };
    match cli.command {
        #[cfg(not(feature = "gui"))]
        None => {
            let asked = if cli.screenshot.is_some() {
                "--screenshot"
            } else {
                "the app window"
            };
            let _window_options = (cli.preset, cli.at, cli.mode, cli.levers, cli.records);
            bail!(
                "{asked} needs the `gui` feature, which this hydroplan was built without: build it with that feature (the default), e.g. `cargo install --path .`"
            )
        }
        #[cfg(feature = "gui")]
        None => {
            let mode = match cli.mode {
                ModeArg::Mouse => ControlMode::Mouse,
                ModeArg::Teach => ControlMode::Teach,
                ModeArg::Teleop => ControlMode::Teleop,
            };
            let levers = match cli.levers.as_deref() {
                None => [0.0; 3],
                Some(&[s, b, t]) if [s, b, t].iter().all(|v| v.is_finite() && v.abs() <= 1.0) => [s, b, t],
                Some(v) => bail!("--levers needs three numbers from -1 to 1 (swing,boom,stick), got {v:?}"),
            };
            run_gui(GuiOptions {
                preset: cli.preset,
                screenshot: cli.screenshot,
                at: cli.at,
                mode,
                levers,
                machine_dir: files.machine,
                presets_dir: files.presets,
                records: cli.records,
            })
        }
        Some(Command::Plan(a)) => plan_cmd(&files, &a),
        Some(Command::Simulate(a)) => crate::simulate::simulate_cmd(&files, &a),
        Some(Command::Figure(a)) => figure_cmd(&files, &a),
        Some(Command::Route(a)) => route_cmd(&files, &a),
        Some(Command::Presets) => list_presets(&files),
        Some(Command::Check(a)) => check_cmd(&files, &a),
        Some(Command::Study(Study::Knots(a))) => study_knots_cmd(&files, &a),
        Some(Command::Study(Study::Payload(a))) => study_payload_cmd(&files, &a),
        Some(Command::Study(Study::PathError(a))) => study_path_error_cmd(&files, &a),
        Some(Command::Study(Study::Actuator(a))) => study_actuator(&files, &a),
        Some(Command::Study(Study::Crossover(a))) => study_crossover(&files, &a),
        Some(Command::Study(Study::Energy(a))) => crate::energy::study_energy_cmd(&files, &a),
        Some(Command::Records(c)) => crate::records::run_records(c),
        #[cfg(feature = "gui")]
        Some(Command::Replay(a)) => {
            crate::app::replay::run_replay(a.script, a.preset, files.machine, files.presets, a.records)
        }
        #[cfg(not(feature = "gui"))]
        Some(Command::Replay(a)) => {
            let _start = (a.preset, a.records);
            bail!(
                "replay {} runs the app's logic and needs the `gui` feature, which this hydroplan was built without: build it with that feature (the default), e.g. `cargo install --path .`",
                a.script.display()
            )
        }
    }
}

/// Where the machine and the presets come from: the bundled ones unless overridden.
#[derive(Debug, Clone, Default)]
pub(crate) struct Files {
    machine: Option<PathBuf>,
    presets: Option<PathBuf>,
}

/// The request a command plans: the preset's knots and work cell, at `payload_kg`, with `options`.
fn preset_request(preset: &Preset, payload_kg: f64, options: PlanOptions) -> PlanRequest {
    PlanRequest {
        options,
        scene: preset.scene.clone(),
        ..PlanRequest::new(preset.knots.clone(), payload_kg)
    }
}

/// A study's `--counts`: every path needs at least 2 knots.
fn check_counts(counts: &[usize]) -> Result<()> {
    if let Some(n) = counts.iter().find(|n| **n < 2) {
        bail!("--counts {n}: a path needs at least 2 knots");
    }
    Ok(())
}

fn check_cmd(files: &Files, a: &CheckArgs) -> Result<()> {
    let (machine, preset) = load(files, &a.preset)?;
    let req = preset_request(&preset, a.payload.unwrap_or(preset.payload_kg), PlanOptions::default());
    let r = hydroplan_core::check_path(&machine, &req)?;
    println!("{}", preset.name.clone().unwrap_or_else(|| a.preset.clone()));
    for (k, c) in r.knots.iter().enumerate() {
        match (&c.problem, &c.joints) {
            (Some(e), _) => println!(
                "  knot {k} at ({:.2}, {:.2}, {:.2}) m: {e}",
                c.xyz[0], c.xyz[1], c.xyz[2]
            ),
            (None, Some(q)) => println!(
                "  knot {k} at ({:.2}, {:.2}, {:.2}) m: reachable, swing {:.1} boom {:.1} stick {:.1} deg",
                c.xyz[0],
                c.xyz[1],
                c.xyz[2],
                q[0].to_degrees(),
                q[1].to_degrees(),
                q[2].to_degrees()
            ),
            (None, None) => println!("  knot {k}: not checked"),
        }
    }
    if let Some(e) = &r.path {
        println!("  along the path: {e}");
    }
    match (&r.collision, r.least_clearance_m) {
        (Some(e), _) => println!("  collision: {e}"),
        (None, Some(c)) => println!("  no collision: least clearance {c:.3} m over {} samples", r.samples),
        (None, None) => {}
    }
    if r.is_clean() {
        println!("  clean");
        Ok(())
    } else {
        bail!("the taught path has the problems listed above")
    }
}

fn list_presets(files: &Files) -> Result<()> {
    if let Some(d) = &files.presets
        && !d.is_dir()
    {
        bail!("--presets {}: no such folder", d.display());
    }
    for name in hydroplan_core::preset::names(files.presets.as_deref()) {
        let p = Preset::open(&name, files.presets.as_deref())?;
        let what = p.name.unwrap_or_default();
        println!("{name:<28} {:>2} knots  {:>6} kg  {what}", p.knots.len(), p.payload_kg);
    }
    Ok(())
}

fn load(files: &Files, preset: &str) -> Result<(Machine, Preset)> {
    let machine = load_machine(files.machine.as_deref())?;
    let preset = Preset::open(preset, files.presets.as_deref())?;
    Ok((machine, preset))
}

fn options(common: &Common) -> PlanOptions {
    let d = PlanOptions::default();
    PlanOptions {
        lambda: if common.one_shot_lambda {
            LambdaMethod::OneShot
        } else {
            LambdaMethod::Exact
        },
        min_tip_margin: if common.no_tip_constraint {
            None
        } else {
            common.min_tip_margin.or(d.min_tip_margin)
        },
        crossover: common.crossover.map(|c| c == OnOff::On),
        ..d
    }
}

/// Plans the request with a progress line on a terminal, labelled `label`.
fn plan_with_progress(machine: &Machine, req: &PlanRequest, label: &str) -> Result<Plan> {
    Ok(with_progress(label, |progress| plan(machine, req, progress))?)
}

/// Runs `f` with a progress line on a terminal, labelled `label`, cleared when it returns.
fn with_progress<T>(label: &str, f: impl FnOnce(&Progress) -> T) -> T {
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

fn knots_for(machine: &Machine, preset: &Preset, n: Option<usize>) -> Result<Knots> {
    match n {
        None => Ok(preset.knots.clone()),
        Some(n) if n < 2 => bail!("--knots {n}: a path needs at least 2 knots"),
        Some(n) if n == preset.knots.len() => Ok(preset.knots.clone()),
        Some(n) => Ok(resample_knots(machine, &preset.knots, n)),
    }
}

fn fmt_list(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(" ")
}

/// The machine, the preset and the request the `plan` flags describe.
pub(crate) fn plan_request(files: &Files, a: &PlanArgs) -> Result<(Machine, Preset, PlanRequest)> {
    let (machine, preset) = load(files, &a.preset)?;
    let payload = a.payload.unwrap_or(preset.payload_kg);
    let knots = knots_for(&machine, &preset, a.knots)?;
    let n = knots.len();
    // Given intervals are planned as they are; otherwise the knots move within --knot-tolerance,
    // else within the preset's per-knot tolerance.
    let (intervals, knot_tolerance_m) = match &a.intervals {
        Some(h) => (Intervals::Given(h.clone()), Vec::new()),
        None => (
            Intervals::Search,
            match (a.knot_tolerance, &preset.knot_tolerance_m) {
                (Some(r), _) => KnotTolerance::Inner(r).per_knot(n),
                (None, Some(t)) => t.per_knot(n),
                (None, None) => Vec::new(),
            },
        ),
    };
    let req = PlanRequest {
        knots,
        payload_kg: payload,
        options: plan_options(a)?,
        scene: preset.scene.clone(),
        intervals,
        knot_tolerance_m,
    };
    Ok((machine, preset, req))
}

/// Plans a preset as `plan` does with its flags: the machine, the preset, the plan.
pub(crate) fn planned(files: &Files, a: &PlanArgs) -> Result<(Machine, Preset, Plan)> {
    let (machine, preset, req) = plan_request(files, a)?;
    let p = plan_from_args(&machine, &req, a)?;
    Ok((machine, preset, p))
}

/// Plans what the `plan` flags describe, with a progress line unless the intervals are given.
pub(crate) fn plan_from_args(machine: &Machine, req: &PlanRequest, a: &PlanArgs) -> Result<Plan> {
    match &a.intervals {
        Some(_) => Ok(plan(machine, req, &Progress::none())?),
        None => plan_with_progress(machine, req, "planning"),
    }
}

fn plan_cmd(files: &Files, a: &PlanArgs) -> Result<()> {
    let (machine, preset, req) = plan_request(files, a)?;
    let payload = req.payload_kg;
    let p = plan_from_args(&machine, &req, a)?;
    let name = preset.name.clone().unwrap_or_else(|| a.preset.clone());
    println!("{name}");
    let crossover = p.options.crossover.unwrap_or(machine.hydraulics.crossover_on());
    println!(
        "  {} knots, payload {payload} kg, {} λ, cross-overs {}",
        p.knots_joint.len(),
        p.lambda_method.name(),
        if crossover { "on" } else { "off" }
    );
    println!(
        "  lower bound V0' (3.48):  {} s (sum {:.3} s)",
        fmt_list(&p.v0_lower_bound),
        p.v0_lower_bound.iter().sum::<f64>()
    );
    println!(
        "  first feasible vertex:   {:.3} s (λ = {:.3})",
        p.start_time_s, p.lambda_v0
    );
    for (i, r) in p.runs.iter().enumerate() {
        let note = if r.converged { "" } else { " (evaluation cap reached)" };
        println!(
            "  run {}: {:.3} s -> {:.3} s in {} evaluations{note}",
            i + 1,
            r.start_time_s,
            r.final_time_s,
            r.evaluations
        );
    }
    println!(
        "  motion time:             {:.3} s ({} timing; constant scaling {:.3} s; grid {})",
        p.duration(),
        p.timing.name(),
        p.constant_scaling_time_s,
        p.grid
    );
    let least = p.samples().iter().map(|s| s.tip_margin).fold(f64::INFINITY, f64::min);
    match p.options.min_tip_margin {
        Some(m) => println!("  least tip margin:        {least:.3} (minimum {m})"),
        None => println!("  least tip margin:        {least:.3} (no stability constraint)"),
    }
    println!("  intervals h_i:           {} s", fmt_list(p.intervals()));
    let evals = p.evaluations();
    if evals == 0 {
        println!(
            "  planning time:           {:.0} ms (the given intervals, no search)",
            p.planning_ms
        );
    } else {
        println!(
            "  planning time:           {:.0} ms ({evals} evaluations, {:.0} µs per evaluation)",
            p.planning_ms,
            p.planning_ms * 1e3 / evals as f64
        );
    }
    let energy = plan_energy(&machine, &p);
    println!(
        "  pump energy:             {:.1} kJ, fuel {:.1} g ({:.0} % through the open centres)",
        energy.energy_kj,
        energy.fuel_g,
        100.0 * energy.share_open_centre()
    );
    write_exports(&machine, &p, a)
}

/// The plan's `--csv` and `--json` files, where asked (the JSON with the plan's energy and fuel).
fn write_exports(machine: &Machine, p: &Plan, a: &PlanArgs) -> Result<()> {
    if let Some(path) = &a.csv {
        let f = std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
        export::write_csv(p, std::io::BufWriter::new(f)).with_context(|| format!("cannot write {}", path.display()))?;
        println!("  wrote {} ({} rows)", path.display(), p.samples().len());
    }
    if let Some(path) = &a.json {
        let mut v = export::to_json(p);
        export::insert_energy(&mut v, &plan_energy(machine, p));
        let text = serde_json::to_string_pretty(&v)?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        println!("  wrote {}", path.display());
    }
    Ok(())
}

/// `figure`: the plan, then the plot; the file's extension is checked before planning.
fn figure_cmd(files: &Files, a: &FigureArgs) -> Result<()> {
    crate::figure::Format::of(&a.out)?;
    let (machine, preset, p) = planned(files, &a.plan)?;
    let name = preset.name.clone().unwrap_or_else(|| a.plan.preset.clone());
    let drawn = crate::figure::draw(a.plot, &p, &machine, &name, a.at, &a.out)?;
    match drawn.at_s {
        Some(t) if drawn.busiest => println!(
            "wrote {} ({} at t = {t:.3} s, the busiest instant)",
            a.out.display(),
            a.plot
        ),
        Some(t) => println!("wrote {} ({} at t = {t:.3} s)", a.out.display(), a.plot),
        None => println!("wrote {} ({})", a.out.display(), a.plot),
    }
    write_exports(&machine, &p, &a.plan)
}

/// `--from`/`--to` as a point.
fn point(flag: &str, v: &[f64]) -> Result<[f64; 3]> {
    match v {
        &[x, y, z] if [x, y, z].iter().all(|c| c.is_finite()) => Ok([x, y, z]),
        _ => bail!("{flag} needs three numbers X,Y,Z (m), got {v:?}"),
    }
}

fn route_cmd(files: &Files, a: &RouteArgs) -> Result<()> {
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
                options: options(&a.common),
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
    println!("{name}");
    println!(
        "  roadmap:                 {} deg, {} nodes, {} edges; payload {payload} kg",
        a.resolution, r.roadmap_size.0, r.roadmap_size.1
    );
    match r.taught_time_s {
        Some(t) => println!("  taught path:             {t:.3} s"),
        None if taught => println!("  taught path:             infeasible"),
        None => println!("  taught path:             none (--from/--to)"),
    }
    println!(
        "  route:                   {:.3} s through {} knots ({} candidates planned in {:.2} s)",
        r.route_time_s,
        r.route_knots_xyz.len(),
        r.candidates_planned,
        r.search_time_s
    );
    if r.proved_best_on_roadmap {
        println!(
            "  lower bound:             {:.3} s: the route is the best on this roadmap",
            r.lower_bound_s
        );
    } else {
        println!(
            "  lower bound:             {:.3} s: the time budget ran out, a roadmap route may be up to {:.3} s faster",
            r.lower_bound_s,
            r.route_time_s - r.lower_bound_s
        );
    }
    println!(
        "  after the polish:        {:.3} s (knots within 0.1 m)",
        r.plan.duration()
    );
    if let Some(path) = &a.csv {
        let f = std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
        export::write_csv(&r.plan, std::io::BufWriter::new(f))
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("  wrote {} ({} rows)", path.display(), r.plan.samples().len());
    }
    if let Some(path) = &a.json {
        let mut v = export::route_to_json(&r);
        export::insert_energy(&mut v, &plan_energy(&machine, &r.plan));
        let text = serde_json::to_string_pretty(&v)?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        println!("  wrote {}", path.display());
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
    println!("{head:>10} | run 1 start | run 1 final | run 2 start | run 2 final | evaluations{shown}");
    let named: String = extra_head.iter().map(|h| format!(",{h}")).collect();
    let mut text = format!(
        "{},run1_start_s,run1_final_s,run2_start_s,run2_final_s,evaluations{named}\n",
        head.trim().replace(' ', "_")
    );
    for (i, (label, v, evals)) in rows.iter().enumerate() {
        let more = extra.get(i).map_or(&[][..], Vec::as_slice);
        let cells: Vec<String> = v.iter().map(|x| format!("{x:>11.3}")).collect();
        let shown: String = more.iter().map(|x| format!(" | {x:>14.3}")).collect();
        println!("{label:>10} | {} | {evals:>11}{shown}", cells.join(" | "));
        let named: String = more.iter().map(|x| format!(",{x:.6}")).collect();
        text.push_str(&format!(
            "{label},{},{evals}{named}\n",
            v.iter().map(|x| format!("{x:.6}")).collect::<Vec<_>>().join(",")
        ));
    }
    if let Some(path) = csv {
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn study_knots_cmd(files: &Files, a: &StudyArgs) -> Result<()> {
    let (machine, preset) = load(files, &a.preset)?;
    check_counts(&a.counts)?;
    let req = preset_request(&preset, a.payload.unwrap_or(preset.payload_kg), options(&a.common));
    let study = with_progress("knot study", |progress| {
        study_knots(&machine, &req, &a.counts, progress)
    })?;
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
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn study_payload_cmd(files: &Files, a: &PayloadArgs) -> Result<()> {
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
    println!("{:>6} | max error m | mean error m | motion time s", "knots");
    let mut text = String::from("knots,max_error_m,mean_error_m,motion_time_s\n");
    for r in &rows {
        println!(
            "{:>6} | {:>11.4} | {:>12.4} | {:>13.3}",
            r.knots, r.max_error_m, r.mean_error_m, r.motion_time_s
        );
        text.push_str(&format!(
            "{},{:.9},{:.9},{:.6}\n",
            r.knots, r.max_error_m, r.mean_error_m, r.motion_time_s
        ));
    }
    if let Some(path) = &a.csv {
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    write_rows_json(a.json.as_deref(), &rows)
}

fn study_actuator(files: &Files, a: &ActuatorArgs) -> Result<()> {
    let machine = load_machine(files.machine.as_deref())?;
    let runs = demos::run_all(&machine, a.samples.max(1));
    println!(
        "{:>10} | {:>7} | {:>6} | max P1 MPa | max P2 MPa | max P1+P2 | min Q avail L/min | min k",
        "demo", "payload", "T s"
    );
    for r in &runs {
        let s = &r.samples;
        let max = |f: &dyn Fn(&hydroplan_core::Sample) -> f64| s.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        let min = |f: &dyn Fn(&hydroplan_core::Sample) -> f64| s.iter().map(f).fold(f64::INFINITY, f64::min);
        println!(
            "{:>10} | {:>7} | {:>6.2} | {:>10.2} | {:>10.2} | {:>9.2} | {:>17.1} | {:>5.3}",
            r.demo,
            r.payload_kg,
            s.last().map_or(0.0, |x| x.t),
            max(&|x| x.hydraulics.p1 / 1e6),
            max(&|x| x.hydraulics.p2 / 1e6),
            max(&|x| (x.hydraulics.p1 + x.hydraulics.p2) / 1e6),
            min(&|x| x.hydraulics.q_available * 60_000.0),
            min(&|x| x.hydraulics.k),
        );
    }
    if let Some(path) = &a.csv {
        let f = std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
        demos::write_csv(&runs, std::io::BufWriter::new(f))
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!(
            "wrote {} ({} rows)",
            path.display(),
            runs.iter().map(|r| r.samples.len()).sum::<usize>()
        );
    }
    Ok(())
}

fn study_crossover(files: &Files, a: &StudyArgs) -> Result<()> {
    let (machine, preset) = load(files, &a.preset)?;
    if a.common.crossover.is_some() {
        bail!("study crossover plans both circuits; leave out --crossover");
    }
    eprintln!("planning 3 payloads x 2 circuits ...");
    // The study sets each row's payload itself.
    let req = preset_request(&preset, 0.0, options(&a.common));
    let rows = crossover_study(&machine, &req, &Progress::none())?;
    println!("{:>10} | without cross-overs | with cross-overs | change", "payload kg");
    let mut text = String::from("payload_kg,without_s,with_s\n");
    for r in &rows {
        println!(
            "{:>10} | {:>17.3} s | {:>14.3} s | {:+6.1} %",
            r.payload_kg,
            r.without_s,
            r.with_s,
            100.0 * (r.with_s / r.without_s - 1.0)
        );
        text.push_str(&format!("{},{:.6},{:.6}\n", r.payload_kg, r.without_s, r.with_s));
    }
    if let Some(path) = &a.csv {
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

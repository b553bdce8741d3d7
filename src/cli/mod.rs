//! The command line: `hydroplan` opens the app; `hydroplan plan|study …` plans headless.
//! Without the `gui` feature the window, `--screenshot` and `replay` answer that they need it.
//!
//! This file holds the clap tree and the dispatch; each command family has its own file, and
//! `plan_flags` (the planning flags and the files they name) is the leaf they all read, and
//! `flight` (a flown plan's CSV and JSON) the one that `simulate`, `plan --fly` and `route` read.
//! Everything a command prints goes through `outln!`, so a closed stdout (`hydroplan … | head`)
//! ends it quietly with exit code 0.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::{Parser, Subcommand};

#[cfg(feature = "gui")]
use crate::app::controller::ControlMode;
#[cfg(feature = "gui")]
use crate::app::{GuiOptions, run_gui};

/// `println!` that hands back the write's error instead of panicking on it: a command returns it
/// with `?`, and [`main`] ends quietly on a closed pipe.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout(), $($arg)*)
    }};
}

/// `print!` as [`outln!`] is `println!`: the write's error is handed back.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout(), $($arg)*)
    }};
}

mod check;
mod figure;
mod flight;
mod plan;
mod plan_flags;
mod presets;
mod progress;
mod records;
mod replay;
mod route;
mod simulate;
mod study;

use plan_flags::Files;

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
    /// Plan the fastest feasible motion along a preset's path and print a summary; with --fly,
    /// also fly it through the dynamic twin and say how close it flies and when it arrives.
    Plan(plan::PlanCmdArgs),
    /// List the presets that open by name: the bundled ones and those in --presets DIR.
    Presets,
    /// Check the taught path without planning: reach and limits of every knot, the joint limits
    /// along the path, collisions with the work cell; exit code 0 when clean, 1 otherwise.
    Check(check::CheckArgs),
    /// Find the fastest route from a preset's first to its last knot (or --from/--to) through its
    /// work cell: a joint-space roadmap searched in the order of a lower bound, each candidate
    /// fully planned, the best polished, then flown through the dynamic twin; prints the taught
    /// and the route's time and, in words, how the route flies.
    Route(route::RouteArgs),
    /// Plan as `plan` does (with every flag of plan), then fly the plan through the dynamic
    /// model of the machine (oil compressibility, valve lags, pump regulator, relief valves):
    /// how far the grapple strays from the planned path, the pressures, the pumps' energy.
    /// --csv and --json write the simulation's samples and summary.
    Simulate(simulate::SimulateArgs),
    /// Reproduce the thesis's studies.
    #[command(subcommand)]
    Study(study::Study),
    /// Plan a preset as `plan` does and draw one of the app's plots to a PNG or SVG file.
    Figure(figure::FigureArgs),
    /// Apply a script of path edits and plan commands headless, through the app's own logic and
    /// autosave (one line per frame; see `hydroplan replay --help`). Needs the `gui` feature.
    Replay(replay::ReplayArgs),
    /// Trainees' scored runs stored in the records file: `list` them all, or `export` one trainee's.
    #[command(subcommand)]
    Records(records::RecordsCommand),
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
        // A reader that stopped reading (`| head`) ends the command, as it ends `ls`: no message.
        Err(e) if closed_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Whether `e` comes from a write to a pipe whose reader has gone (stdout, or a `--csv` into it).
fn closed_pipe(e: &anyhow::Error) -> bool {
    e.chain()
        .filter_map(|c| c.downcast_ref::<std::io::Error>())
        .any(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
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
        Some(Command::Plan(a)) => plan::plan_cmd(&files, &a),
        Some(Command::Simulate(a)) => simulate::simulate_cmd(&files, &a),
        Some(Command::Figure(a)) => figure::figure_cmd(&files, &a),
        Some(Command::Route(a)) => route::route_cmd(&files, &a),
        Some(Command::Presets) => presets::list_presets(&files),
        Some(Command::Check(a)) => check::check_cmd(&files, &a),
        Some(Command::Study(s)) => study::run_study(&files, s),
        Some(Command::Records(c)) => records::run_records(c),
        Some(Command::Replay(a)) => replay::run_replay(files, a),
    }
}

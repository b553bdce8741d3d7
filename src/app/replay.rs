//! Headless replay: a script of path edits and plan commands applied through the app's own
//! logic ([`LogicPlugin`] under `MinimalPlugins`, no window), one line per frame, with the same
//! autosave as the window. For scripts, and for testing that nothing is lost when the program
//! is killed mid-edit or mid-plan.
//!
//! Script lines (`#` starts a comment): `move K X Y Z` (m, base frame), `payload KG`,
//! `append`, `delete K`, `select K`, `undo`, `redo`, `plan`, `wait-plan`, `frames N`; and to fly
//! a scripted teleop run and store it: `trainee NAME` (sign in; the run is stored under them),
//! `mode teleop|teach|mouse`, `record` (the machine goes to the first knot, as R does),
//! `levers S B T` (−1 … 1, held until the next `levers` line), `wait-stop` (until the run ends
//! at the last knot, or the machine stops short of it). Frames are 1/60 s of the app's clock.
//! Each applied line prints `ok LINE rev REVISION` on standard output.

use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use bevy::prelude::*;

use super::controller::{ControlMode, SetMode};
use super::knots::{PathEdit, TaughtPath};
use super::planning::{PlanCommand, PlanStatus, Planner};
use super::teleop::{REST_SPEED_RAD_S, Recording, Teleop, TeleopCommand};
use super::trainee::{TraineeCommand, TraineeRecords};
use super::{LogicPlugin, Notices};

/// The longest `wait-plan` waits for the planner before giving up.
const PLAN_WAIT_LIMIT: Duration = Duration::from_secs(120);
/// One frame of the app's clock in a replay (s).
const FRAME_S: f64 = 1.0 / 60.0;
/// The most frames `wait-stop` runs (two minutes of the app's clock).
const STOP_WAIT_FRAMES: usize = 7200;
/// Frames the machine must stay at rest for `wait-stop` to call a run stopped short.
const REST_FRAMES: usize = 30;

/// One line of a replay script.
#[derive(Debug, Clone, PartialEq)]
enum Step {
    Edit(Box<PathEdit>),
    Plan,
    WaitPlan,
    Frames(usize),
    Trainee(String),
    Mode(ControlMode),
    Record,
    Levers([f64; 3]),
    WaitStop,
}

/// Parses a script, naming the line of the first problem.
fn parse(script: &str) -> Result<Vec<(usize, Step)>> {
    let mut steps = Vec::new();
    for (i, raw) in script.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let n = i + 1;
        let words: Vec<&str> = line.split_whitespace().collect();
        let num = |k: usize| -> Result<f64> {
            let w = words
                .get(k)
                .with_context(|| format!("line {n}: `{}` needs more numbers", words[0]))?;
            let v: f64 = w.parse().with_context(|| format!("line {n}: `{w}` is not a number"))?;
            if !v.is_finite() {
                bail!("line {n}: `{w}` is not a finite number");
            }
            Ok(v)
        };
        let index = |k: usize| -> Result<usize> {
            let w = words
                .get(k)
                .with_context(|| format!("line {n}: `{}` needs a knot index", words[0]))?;
            w.parse()
                .with_context(|| format!("line {n}: `{w}` is not a knot index"))
        };
        let arity = |want: usize| -> Result<()> {
            if words.len() != want + 1 {
                bail!(
                    "line {n}: `{}` takes {want} argument(s), got {}",
                    words[0],
                    words.len() - 1
                );
            }
            Ok(())
        };
        let step = match words[0] {
            "move" => {
                arity(4)?;
                Step::Edit(Box::new(PathEdit::Move {
                    knot: index(1)?,
                    to: [num(2)?, num(3)?, num(4)?],
                    drag: false,
                }))
            }
            "payload" => {
                arity(1)?;
                Step::Edit(Box::new(PathEdit::SetPayload(num(1)?)))
            }
            "append" => {
                arity(0)?;
                Step::Edit(Box::new(PathEdit::Append))
            }
            "delete" => {
                arity(1)?;
                Step::Edit(Box::new(PathEdit::Delete(index(1)?)))
            }
            "select" => {
                arity(1)?;
                Step::Edit(Box::new(PathEdit::Select(Some(index(1)?))))
            }
            "undo" => {
                arity(0)?;
                Step::Edit(Box::new(PathEdit::Undo))
            }
            "redo" => {
                arity(0)?;
                Step::Edit(Box::new(PathEdit::Redo))
            }
            "plan" => {
                arity(0)?;
                Step::Plan
            }
            "wait-plan" => {
                arity(0)?;
                Step::WaitPlan
            }
            "frames" => {
                arity(1)?;
                Step::Frames(index(1)?)
            }
            "trainee" => {
                let name = line["trainee".len()..].trim();
                if name.is_empty() {
                    bail!("line {n}: `trainee` needs a name");
                }
                Step::Trainee(name.to_string())
            }
            "mode" => {
                arity(1)?;
                Step::Mode(match words[1] {
                    "teleop" => ControlMode::Teleop,
                    "teach" => ControlMode::Teach,
                    "mouse" => ControlMode::Mouse,
                    w => bail!("line {n}: `mode {w}`: the modes are teleop, teach and mouse"),
                })
            }
            "record" => {
                arity(0)?;
                Step::Record
            }
            "levers" => {
                arity(3)?;
                let l = [num(1)?, num(2)?, num(3)?];
                if l.iter().any(|v| v.abs() > 1.0) {
                    bail!("line {n}: levers run from -1 to 1");
                }
                Step::Levers(l)
            }
            "wait-stop" => {
                arity(0)?;
                Step::WaitStop
            }
            other => bail!(
                "line {n}: unknown command `{other}` (move, payload, append, delete, select, undo, redo, plan, wait-plan, frames, trainee, mode, record, levers, wait-stop)"
            ),
        };
        steps.push((n, step));
    }
    Ok(steps)
}

/// Runs a script against the taught path (the autosaved one unless `preset` is given).
pub fn run_replay(
    script: PathBuf,
    preset: Option<String>,
    machine_dir: Option<PathBuf>,
    presets_dir: Option<PathBuf>,
    records: Option<PathBuf>,
) -> Result<()> {
    crate::load_machine(machine_dir.as_deref())?;
    let text =
        std::fs::read_to_string(&script).with_context(|| format!("cannot read the script {}", script.display()))?;
    let steps = parse(&text).with_context(|| format!("in {}", script.display()))?;
    let mut app = App::new();
    app.add_plugins(MinimalPlugins).add_plugins(LogicPlugin {
        preset: preset.map(PathBuf::from),
        machine_dir,
        presets_dir,
        state_dir: None,
        plan_at_start: false,
        records,
    });
    app.insert_resource(bevy::time::TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        FRAME_S,
    )));
    app.update();
    let mut out = std::io::stdout().lock();
    for n in &app.world().resource::<Notices>().items {
        writeln!(out, "{n}")?;
    }
    for (line, step) in steps {
        match step {
            Step::Edit(e) => {
                app.world_mut().write_message(*e);
                app.update();
            }
            Step::Plan => {
                app.world_mut().write_message(PlanCommand::Start);
                app.update();
            }
            Step::WaitPlan => {
                let start = Instant::now();
                while app.world().resource::<Planner>().is_running() {
                    if start.elapsed() > PLAN_WAIT_LIMIT {
                        bail!(
                            "line {line}: the planner did not finish within {} s",
                            PLAN_WAIT_LIMIT.as_secs()
                        );
                    }
                    std::thread::sleep(Duration::from_millis(2));
                    app.update();
                }
                match &app.world().resource::<Planner>().status {
                    PlanStatus::Finished { planning_ms } => writeln!(out, "planned in {planning_ms:.0} ms")?,
                    other => writeln!(out, "planner: {other:?}")?,
                }
            }
            Step::Frames(k) => {
                for _ in 0..k {
                    app.update();
                }
            }
            Step::Trainee(name) => {
                app.world_mut().write_message(TraineeCommand::SignIn(name));
                app.update();
                if let Some(e) = &app.world().resource::<TraineeRecords>().error {
                    bail!("line {line}: {e}");
                }
            }
            Step::Mode(m) => {
                app.world_mut().write_message(SetMode(m));
                app.update();
            }
            Step::Record => {
                app.world_mut().write_message(TeleopCommand::ToggleRecording);
                app.update();
            }
            Step::Levers(l) => {
                app.world_mut().write_message(TeleopCommand::SetPanelLevers(l));
                app.update();
            }
            Step::WaitStop => wait_stop(&mut app, line, &mut out)?,
        }
        let path = app.world().resource::<TaughtPath>();
        writeln!(out, "ok {line} rev {}", path.revision)?;
        out.flush()?;
    }
    let path = app.world().resource::<TaughtPath>();
    writeln!(
        out,
        "path: {} knots, {:.0} kg, rev {}",
        path.knots.len(),
        path.payload_kg,
        path.revision
    )?;
    Ok(())
}

/// Runs frames until the recorded run arrives at the last knot, or the machine has stopped short
/// of it; prints the run's time and its score card's ratio.
fn wait_stop(app: &mut App, line: usize, out: &mut impl Write) -> Result<()> {
    let mut resting = 0;
    for _ in 0..STOP_WAIT_FRAMES {
        app.update();
        let tp = app.world().resource::<Teleop>();
        match &tp.recording {
            Recording::Done { operator_s, .. } => {
                match &tp.score {
                    Some(c) => writeln!(
                        out,
                        "arrived in {operator_s:.3} s: {:.3} × the optimum ({:.3} s), deviation up to {:.3} m",
                        c.ratio, c.optimal_time_s, c.max_deviation_m
                    )?,
                    None => writeln!(
                        out,
                        "arrived in {operator_s:.3} s (no current plan to score it against)"
                    )?,
                }
                return Ok(());
            }
            Recording::Running { .. } => {
                let still = tp.state.qd.iter().all(|v| v.abs() < REST_SPEED_RAD_S);
                resting = if still { resting + 1 } else { 0 };
                if resting >= REST_FRAMES {
                    writeln!(out, "stopped short of the last knot")?;
                    return Ok(());
                }
            }
            Recording::Armed { .. } => {}
            Recording::Off => bail!("line {line}: `wait-stop` without a run: give `record` first (in `mode teleop`)"),
        }
    }
    bail!(
        "line {line}: the run neither arrived nor stopped within {:.0} s",
        STOP_WAIT_FRAMES as f64 * FRAME_S
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_parse_and_bad_lines_are_named() {
        let s = parse("# a comment\nmove 1 4.0 0.5 -3\n\npayload 500\nplan\nwait-plan\nframes 3\n").unwrap();
        assert_eq!(s.len(), 5);
        assert_eq!(
            s[0],
            (
                2,
                Step::Edit(Box::new(PathEdit::Move {
                    knot: 1,
                    to: [4.0, 0.5, -3.0],
                    drag: false
                }))
            )
        );
        assert_eq!(s[4], (7, Step::Frames(3)));
        let run = parse("trainee Ada Lovelace\nmode teleop\nrecord\nlevers 0 -0.5 1\nframes 30\nwait-stop\n").unwrap();
        assert_eq!(
            run.iter().map(|(_, s)| s.clone()).collect::<Vec<_>>(),
            vec![
                Step::Trainee("Ada Lovelace".into()),
                Step::Mode(ControlMode::Teleop),
                Step::Record,
                Step::Levers([0.0, -0.5, 1.0]),
                Step::Frames(30),
                Step::WaitStop,
            ]
        );
        for (bad, needle) in [
            ("move 1 2 3", "line 1"),
            ("jump", "unknown command"),
            ("payload NaN", "finite"),
            ("delete x", "knot index"),
            ("\nundo 3", "line 2"),
            ("levers 2 0 0", "-1 to 1"),
            ("levers 0 0", "3 argument"),
            ("mode fly", "modes are"),
            ("trainee", "needs a name"),
            ("wait-stop now", "0 argument"),
        ] {
            let e = format!("{:#}", parse(bad).unwrap_err());
            assert!(e.contains(needle), "{bad:?} gave {e:?}");
        }
    }
}

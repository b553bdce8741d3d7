//! Nothing is lost when the real program is killed: `hydroplan replay` streams path edits through
//! the app's logic and autosave, and is killed with SIGKILL in the middle of the stream or in the
//! middle of a plan; each time the saved path must load, hold only states the script produced,
//! and be what the restarted program opens.

// The app (Bevy) is behind the default `gui` feature.
#![cfg(feature = "gui")]

use std::path::Path;
use std::process::Command;

use hydroplan_core::{Knots, Preset};

use crate::common::{self, Scratch, example1, example1_xyz, xorshift};

/// The program with its state folder at `state`.
fn bin(state: &Path) -> Command {
    let mut c = common::bin();
    c.env("HYDROPLAN_STATE_DIR", state);
    c
}

/// Knot `k`'s position at step `i` of the edit stream: within 0.1 m of where Example 1 has it.
fn target(base: &[[f64; 3]], i: usize) -> (usize, [f64; 3]) {
    let k = 1 + i % (base.len() - 2);
    let f = (i / (base.len() - 2)) as f64;
    let b = base[k];
    (
        k,
        [
            b[0] + 0.1 * (f * 0.7).sin(),
            b[1] + 0.1 * (f * 1.3).cos(),
            b[2] + 0.05 * (f * 0.4).sin(),
        ],
    )
}

const PAYLOADS: [f64; 3] = [0.0, 500.0, 1200.0];

fn script(base: &[[f64; 3]], edits: usize, plan_at_end: bool) -> String {
    let mut s = String::new();
    for i in 0..edits {
        let (k, p) = target(base, i);
        s += &format!("move {k} {} {} {}\n", p[0], p[1], p[2]);
        if i % 50 == 49 {
            s += &format!("payload {}\n", PAYLOADS[(i / 50) % 3]);
        }
        if i % 200 == 199 {
            // A plan started while edits keep coming: the edits cancel it.
            s += "plan\n";
        }
    }
    if plan_at_end {
        s += "plan\nwait-plan\n";
    }
    s
}

/// Every state the saved path may legitimately hold: each knot at Example 1's position or at one
/// of the script's targets for it, and one of the script's payloads.
fn check_saved(state: &Path, base: &[[f64; 3]], edits: usize) -> Preset {
    let file = state.join("last_path.toml");
    let saved = Preset::load(&file).unwrap_or_else(|e| panic!("the saved path does not load: {e}"));
    let Knots::Cartesian(k) = &saved.knots else {
        panic!("the autosave is Cartesian")
    };
    assert_eq!(k.len(), base.len());
    for (j, p) in k.iter().enumerate() {
        let ok = (0..edits)
            .map(|i| target(base, i))
            .filter(|(kk, _)| *kk == j)
            .map(|(_, t)| t)
            .chain(std::iter::once(base[j]))
            .any(|t| (0..3).all(|a| (t[a] - p[a]).abs() < 1e-9));
        assert!(ok, "knot {j} at {p:?} is no state the script produced");
    }
    assert!(PAYLOADS.contains(&saved.payload_kg), "payload {}", saved.payload_kg);
    saved
}

/// Starts the replay and kills it after `after` lines of its output that satisfy `count`.
fn run_and_kill(state: &Path, script_path: &Path, after: usize, count: impl Fn(&str) -> bool) -> usize {
    let mut replay = bin(state);
    replay.arg("replay").arg(script_path);
    common::run_and_kill(replay, after, count)
}

#[test]
fn sigkill_mid_edits_and_mid_plan_never_loses_the_saved_path() {
    let base = example1_xyz();
    let state = Scratch::new("kill-state");
    // Seed the autosave with Example 1 (opening a preset is not an edit; a payload change is).
    let seed = state.join("seed.txt");
    std::fs::write(&seed, "payload 0\n").unwrap();
    let preset = example1();
    let out = bin(&state)
        .arg("replay")
        .arg(&seed)
        .arg("--preset")
        .arg(&preset)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    let edits = 3000;
    let stream = state.join("stream.txt");
    std::fs::write(&stream, script(&base, edits, false)).unwrap();
    let planned = state.join("plan.txt");
    std::fs::write(&planned, script(&base, 40, true)).unwrap();
    let plan_line = script(&base, 40, true).lines().count() - 1;
    let mut kills = 0;
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    for round in 0..24 {
        xorshift(&mut rng);
        if round % 2 == 0 {
            // Mid-stream: after a random number of applied edits.
            let after = 5 + (rng % 600) as usize;
            let seen = run_and_kill(&state, &stream, after, |l| l.starts_with("ok "));
            assert_eq!(seen, after, "the replay ended before the kill");
        } else {
            // Mid-plan: right after the final `plan` line was applied, while `wait-plan` waits.
            let seen = run_and_kill(&state, &planned, 1, |l| l.starts_with(&format!("ok {plan_line} ")));
            assert_eq!(seen, 1, "the replay never reached its plan");
        }
        kills += 1;
        let saved = check_saved(&state, &base, edits.max(40));
        // The restarted program opens exactly that path.
        let empty = state.join("empty.txt");
        std::fs::write(&empty, "").unwrap();
        let out = bin(&state).arg("replay").arg(&empty).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(text.contains("opened the last taught path"), "round {round}: {text}");
        assert!(
            text.contains(&format!("path: {} knots, {:.0} kg", base.len(), saved.payload_kg)),
            "round {round}: {text}"
        );
    }
    assert!(kills >= 20);
}

//! A committed run survives a killed process: a child writes runs to a records file one
//! transaction at a time, saying after each commit which it was, and is killed with SIGKILL in
//! the middle of the stream; every run it reported is there, nothing half-written is, and the
//! file opens clean and passes SQLite's integrity check. The child is this test binary run again
//! on the ignored test `child_writes_runs_until_killed`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use hydroplan::records::{NewRun, Records};
use hydroplan_core::{Optimum, RecordedRun, RunSample, ScoreCard, ScoreOptions, score};

use crate::common::{self, Scratch, xorshift};

/// Names the records file the child writes to.
const WRITER_ENV: &str = "HYDROPLAN_RECORDS_KILL_FILE";

/// Run `i`'s card: a straight run to (2,0,0) in 2 + i/1000 s against a 2 s optimum.
fn card(i: usize) -> ScoreCard {
    let t = 2.0 + i as f64 / 1000.0;
    let at = |t: f64, x: f64| RunSample {
        t,
        xyz: [x, 0.0, 0.0],
        ..RunSample::default()
    };
    let run = RecordedRun {
        samples: vec![at(0.0, 0.0), at(t / 2.0, 1.0), at(t, 2.0)],
        fence_breaches: i % 3,
    };
    let optimum = Optimum {
        knots_xyz: vec![[0.0; 3], [2.0, 0.0, 0.0]],
        knot_times: vec![0.0, 2.0],
        grapple_path: vec![[0.0; 3], [2.0, 0.0, 0.0]],
        flown_arrival_s: None,
    };
    score(&run, &optimum, &ScoreOptions::default()).unwrap()
}

#[test]
#[ignore = "the writer the kill test starts and kills; it runs only there"]
fn child_writes_runs_until_killed() {
    let file = PathBuf::from(std::env::var_os(WRITER_ENV).expect("run by the kill test"));
    let round: usize = std::env::var("HYDROPLAN_RECORDS_KILL_ROUND").unwrap().parse().unwrap();
    let mut r = Records::open(&file).unwrap();
    let trainee = r.add_trainee(&format!("trainee {round}")).unwrap();
    let session = r.start_session(trainee).unwrap();
    let mut out = std::io::stdout().lock();
    for i in 0.. {
        let run = NewRun {
            preset: format!("round {round} run {i}"),
            payload_kg: i as f64,
            knots_xyz: vec![[0.0; 3], [2.0, 0.0, 0.0]],
            started_at: None,
            score: card(i),
        };
        r.add_run(session, &run).unwrap();
        writeln!(out, "committed {i}").unwrap();
        out.flush().unwrap();
    }
}

/// Starts the writer for `round` and kills it once it has reported `after` commits; returns how
/// many it reported.
fn run_and_kill(file: &Path, round: usize, after: usize) -> usize {
    // The writer by its full name in this binary (`module_path!()` is `it::records_kill`, the
    // test's name drops the crate), so `--exact` matches it alone.
    let module = module_path!().split_once("::").map_or("", |(_, m)| m);
    let mut writer = Command::new(std::env::current_exe().unwrap());
    writer
        .arg(format!("{module}::child_writes_runs_until_killed"))
        .args(["--exact", "--ignored", "--nocapture"])
        .env(WRITER_ENV, file)
        .env("HYDROPLAN_RECORDS_KILL_ROUND", round.to_string());
    common::run_and_kill(writer, after, |l| l.starts_with("committed "))
}

#[test]
fn sigkill_mid_stream_keeps_every_committed_run_and_the_file_opens_clean() {
    let dir = Scratch::new("records-kill");
    let file = dir.join("records.sqlite");
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut reported_total = 0;
    let rounds = 12;
    for round in 0..rounds {
        let after = 1 + (xorshift(&mut rng) % 80) as usize;
        let reported = run_and_kill(&file, round, after);
        assert_eq!(reported, after, "round {round}: the writer ended before the kill");
        reported_total += reported;

        let raw = rusqlite::Connection::open(&file).unwrap();
        let check: String = raw.query_row("PRAGMA integrity_check", [], |r| r.get(0)).unwrap();
        assert_eq!(check, "ok", "round {round}");
        drop(raw);
        let r = Records::open_existing(&file).unwrap();
        let runs = r.runs_of(&format!("trainee {round}")).unwrap();
        // Every reported run is there, whole, and runs are numbered without a gap; the writer
        // commits on until the signal lands, so runs it had no time to report may follow.
        assert!(
            runs.len() >= reported,
            "round {round}: {} runs stored, {reported} reported",
            runs.len()
        );
        for (i, run) in runs.iter().enumerate() {
            assert_eq!(run.preset, format!("round {round} run {i}"));
            assert_eq!(run.score, card(i));
            assert_eq!(run.fence_breaches, (i % 3) as u64);
        }
    }
    let all = Records::open_existing(&file).unwrap().list_runs().unwrap();
    assert!(all.len() >= reported_total);
    println!(
        "{rounds} kills, {reported_total} committed runs reported, {} stored",
        all.len()
    );
}

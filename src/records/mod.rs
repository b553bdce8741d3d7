//! Trainee records: trainees, their sessions and their scored runs (`hydroplan_core::score`) in
//! one SQLite file, by default `records.sqlite` in the state folder beside the autosaved path
//! ([`default_path`]); the CLI's `--records FILE` names another.
//!
//! A run is committed in one transaction; SQLite keeps a committed transaction through a killed
//! process in any journal mode, and `synchronous = FULL` through a power cut. The journal is the
//! write-ahead log (WAL), so a reader (the history panel, `hydroplan records list`) reads the
//! committed runs while a writer holds a transaction. WAL's readers and writer share memory
//! through a file beside the database: **the file belongs on a local disk**, not a network share
//! (NFS, SMB), where that sharing and SQLite's locks do not hold.
//!
//! Schema (version in `PRAGMA user_version`, migrated on open, each step in its own transaction):
//! - v1: `trainees(id, name UNIQUE, created_at)`, `sessions(id, trainee_id, started_at)`,
//!   `runs(id, session_id, started_at, preset, payload_kg, knots_json, time_s, optimal_time_s,
//!   score_json)`; times are RFC 3339 UTC text, `knots_json` the path's knots (m) as
//!   `[[x, y, z], …]`, `score_json` the score card;
//! - v2: `runs.max_deviation_m` and `runs.fence_breaches`, the score card's figures the lists
//!   and the history read, filled for v1 runs from their score card.
//!
//! Here: the schema and its migrations ([`SCHEMA_VERSION`], opening a file), the values stored
//! and read (`rows`), the writes (`store`), the reads (`queries`) and the errors.

mod error;
mod queries;
mod rows;
mod schema;
mod store;

use std::path::{Path, PathBuf};

use rusqlite::Connection;

pub use error::{RecordsError, Result};
pub use rows::{NewRun, RunId, RunRecord, SessionId, SessionPoint, TraineeId};
pub use schema::SCHEMA_VERSION;

/// `records.sqlite` in the state folder, beside the autosaved path ([`crate::default_state_dir`]).
pub fn default_path() -> PathBuf {
    crate::default_state_dir().join("records.sqlite")
}

/// An open records file.
#[derive(Debug)]
pub struct Records {
    conn: Connection,
    path: PathBuf,
}

impl Records {
    /// The file these records are in.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// An SQLite error on this file, a damaged one named as such.
    fn err(&self, e: rusqlite::Error) -> RecordsError {
        error::error(&self.path, e)
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use hydroplan_core::{Optimum, RecordedRun, RunSample, ScoreCard, ScoreOptions, score};
    use rusqlite::{Connection, params};

    use super::schema::MIGRATIONS;
    use super::*;

    fn fresh(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("hydroplan-records-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d.join("records.sqlite")
    }

    /// A straight run from (0,0,0) to (`end`,0,0) in `time_s`, against a 2 s optimum to (2,0,0);
    /// `dz` lifts the middle sample off the planned path.
    fn card(time_s: f64, end: f64, dz: f64, fences: usize) -> ScoreCard {
        let at = |t: f64, x: f64, z: f64| RunSample {
            t,
            xyz: [x, 0.0, z],
            ..RunSample::default()
        };
        let run = RecordedRun {
            samples: vec![at(0.0, 0.0, 0.0), at(time_s / 2.0, end / 2.0, dz), at(time_s, end, 0.0)],
            fence_breaches: fences,
        };
        let optimum = Optimum {
            knots_xyz: vec![[0.0; 3], [2.0, 0.0, 0.0]],
            knot_times: vec![0.0, 2.0],
            grapple_path: vec![[0.0; 3], [2.0, 0.0, 0.0]],
            flown_arrival_s: None,
        };
        score(&run, &optimum, &ScoreOptions::default()).unwrap()
    }

    fn new_run(score: ScoreCard, started_at: Option<&str>) -> NewRun {
        NewRun {
            preset: "example1_pick_and_place".into(),
            payload_kg: 500.0,
            knots_xyz: vec![[0.0; 3], [2.0, 0.0, 0.0]],
            started_at: started_at.map(str::to_string),
            score,
        }
    }

    #[test]
    fn an_empty_file_is_migrated_to_the_latest_schema_in_wal_with_full_sync() {
        let path = fresh("empty");
        std::fs::write(&path, b"").unwrap();
        let r = Records::open(&path).unwrap();
        assert_eq!(r.version().unwrap(), SCHEMA_VERSION);
        let mode: String = r.conn.query_row("PRAGMA journal_mode", [], |x| x.get(0)).unwrap();
        assert_eq!(mode, "wal");
        let sync: i64 = r.conn.query_row("PRAGMA synchronous", [], |x| x.get(0)).unwrap();
        assert_eq!(sync, 2, "FULL");
        assert!(r.list_runs().unwrap().is_empty());
        drop(r);
        // Opening again migrates nothing and keeps the version.
        assert_eq!(
            Records::open_existing(&path).unwrap().version().unwrap(),
            SCHEMA_VERSION
        );
    }

    #[test]
    fn a_version_1_file_is_migrated_and_its_runs_gain_the_score_cards_columns() {
        let path = fresh("v1");
        let c = card(3.0, 2.0, 0.4, 2);
        {
            // A file as version 1 wrote it: its schema, one run, user_version 1.
            let conn = Connection::open(&path).unwrap();
            conn.execute_batch(MIGRATIONS[0]).unwrap();
            conn.pragma_update(None, "user_version", 1).unwrap();
            conn.execute_batch(
                "INSERT INTO trainees (name, created_at) VALUES ('Ada', '2026-01-05T08:00:00.000Z');
                 INSERT INTO sessions (trainee_id, started_at) VALUES (1, '2026-01-05T08:00:00.000Z');",
            )
            .unwrap();
            conn.execute(
                "INSERT INTO runs (session_id, started_at, preset, payload_kg, knots_json, time_s, optimal_time_s, score_json)
                 VALUES (1, '2026-01-05T08:10:00.000Z', 'example1_pick_and_place', 0, '[[0,0,0],[2,0,0]]', ?1, ?2, ?3)",
                params![c.time_s, c.optimal_time_s, serde_json::to_string(&c).unwrap()],
            )
            .unwrap();
        }
        let r = Records::open_existing(&path).unwrap();
        assert_eq!(r.version().unwrap(), 2);
        let runs = r.runs_of("Ada").unwrap();
        assert_eq!(runs.len(), 1);
        // The new columns hold the figures of the run's own score card.
        assert_eq!(runs[0].fence_breaches, 2);
        assert!((runs[0].max_deviation_m - 0.4).abs() < 1e-12);
        assert!((runs[0].ratio - 1.5).abs() < 1e-12);
        assert_eq!(runs[0].started_at, "2026-01-05T08:10:00.000Z");
        assert_eq!(runs[0].score, c);
    }

    #[test]
    fn newer_damaged_or_missing_files_are_refused_naming_them() {
        let newer = fresh("newer");
        Connection::open(&newer)
            .unwrap()
            .pragma_update(None, "user_version", SCHEMA_VERSION + 1)
            .unwrap();
        let e = Records::open(&newer).unwrap_err();
        assert!(matches!(e, RecordsError::NewerSchema { found, .. } if found == SCHEMA_VERSION + 1));
        let junk = fresh("junk");
        std::fs::write(
            &junk,
            "this is not a database, only text long enough to be read as a header".repeat(20),
        )
        .unwrap();
        let e = Records::open(&junk).unwrap_err();
        assert!(matches!(e, RecordsError::Corrupt { .. }), "{e:?}");
        assert!(e.to_string().contains(&junk.display().to_string()), "{e}");
        let missing = fresh("missing").with_file_name("nothing.sqlite");
        let e = Records::open_existing(&missing).unwrap_err();
        assert!(matches!(e, RecordsError::Missing { .. }));
        assert!(!missing.exists(), "a reader never creates the file");
    }

    #[test]
    fn runs_are_listed_per_trainee_with_best_last_and_the_history_per_session() {
        let path = fresh("runs");
        let mut r = Records::open(&path).unwrap();
        let ada = r.add_trainee(" Ada ").unwrap();
        assert_eq!(r.add_trainee("Ada").unwrap(), ada, "a name is one trainee");
        let bo = r.add_trainee("Bo").unwrap();
        let s1 = r.start_session(ada).unwrap();
        r.add_run(s1, &new_run(card(4.0, 2.0, 0.0, 0), Some("2026-02-01T09:00:00Z")))
            .unwrap();
        r.add_run(s1, &new_run(card(3.0, 2.0, 0.2, 1), Some("2026-02-01T09:05:00+01:00")))
            .unwrap();
        let s2 = r.start_session(ada).unwrap();
        // Fast but stopped 1 m short: not the best, whatever its ratio.
        r.add_run(s2, &new_run(card(1.0, 1.0, 0.0, 0), Some("2026-02-02T09:00:00Z")))
            .unwrap();
        r.add_run(s2, &new_run(card(2.5, 2.0, 0.0, 0), Some("2026-02-02T09:10:00Z")))
            .unwrap();
        let sb = r.start_session(bo).unwrap();
        r.add_run(sb, &new_run(card(2.2, 2.0, 0.0, 0), None)).unwrap();

        assert_eq!(r.list_runs().unwrap().len(), 5);
        let ada_runs = r.runs_of("Ada").unwrap();
        let ratios: Vec<f64> = ada_runs.iter().map(|x| x.ratio).collect();
        // Oldest first; the +01:00 run is stored in UTC, before the first.
        assert_eq!(ada_runs[0].started_at, "2026-02-01T08:05:00.000Z");
        assert_eq!(ratios, vec![1.5, 2.0, 0.5, 1.25]);
        assert_eq!(r.best_of("Ada").unwrap().unwrap().ratio, 1.25);
        assert_eq!(r.last_of("Ada").unwrap().unwrap().ratio, 1.25);
        let h = r.history("Ada").unwrap();
        assert_eq!(h.len(), 2);
        assert_eq!((h[0].runs, h[0].arrived_runs), (2, 2));
        assert_eq!(h[0].best_ratio, Some(1.5));
        assert_eq!(h[0].mean_ratio, Some(1.75));
        assert_eq!((h[1].runs, h[1].arrived_runs), (2, 1));
        assert_eq!(h[1].best_ratio, Some(1.25));
        let e = r.runs_of("Cy").unwrap_err();
        assert!(
            e.to_string().contains("'Cy'") && e.to_string().contains("Ada, Bo"),
            "{e}"
        );
        assert!(matches!(r.add_trainee("  "), Err(RecordsError::EmptyName)));
        assert!(matches!(
            r.add_run(SessionId(99), &new_run(card(2.0, 2.0, 0.0, 0), None)),
            Err(RecordsError::UnknownSession { id: 99, .. })
        ));
        assert!(matches!(
            r.add_run(s1, &new_run(card(2.0, 2.0, 0.0, 0), Some("yesterday"))),
            Err(RecordsError::BadTime { .. })
        ));
        let mut nan = new_run(card(2.0, 2.0, 0.0, 0), None);
        nan.payload_kg = f64::NAN;
        assert!(matches!(
            r.add_run(s1, &nan),
            Err(RecordsError::NotFinite { what: "payload" })
        ));
        // A refused run leaves nothing behind.
        assert_eq!(r.list_runs().unwrap().len(), 5);
    }

    #[test]
    fn a_reader_sees_the_committed_runs_while_a_writer_holds_an_exclusive_transaction() {
        let path = fresh("wal");
        let mut w = Records::open(&path).unwrap();
        let t = w.add_trainee("Ada").unwrap();
        let s = w.start_session(t).unwrap();
        w.add_run(s, &new_run(card(3.0, 2.0, 0.0, 0), None)).unwrap();
        // Another writer takes the write lock and adds a run it has not committed. Under a
        // rollback journal EXCLUSIVE would lock readers out; under WAL they read on.
        let writer = Connection::open(&path).unwrap();
        writer.execute_batch("BEGIN EXCLUSIVE").unwrap();
        writer
            .execute(
                "INSERT INTO runs (session_id, started_at, preset, payload_kg, knots_json, time_s, optimal_time_s, score_json)
                 SELECT session_id, started_at, preset, payload_kg, knots_json, time_s, optimal_time_s, score_json FROM runs",
                [],
            )
            .unwrap();
        let reader = Records::open_existing(&path).unwrap();
        reader.conn.busy_timeout(Duration::ZERO).unwrap();
        assert_eq!(reader.list_runs().unwrap().len(), 1);
        writer.execute_batch("COMMIT").unwrap();
        assert_eq!(reader.list_runs().unwrap().len(), 2);
    }
}

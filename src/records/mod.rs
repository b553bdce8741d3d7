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

mod cli;

use std::path::{Path, PathBuf};
use std::time::Duration;

use hydroplan_core::ScoreCard;
use rusqlite::{Connection, ErrorCode, OptionalExtension, params};
use serde::Serialize;

pub use cli::{RecordsArgs, RecordsCommand, run_records};

/// Schema version this program writes; older files are migrated on open.
pub const SCHEMA_VERSION: i64 = 2;

/// The migration from version `i` to `i + 1`, in order.
const MIGRATIONS: [&str; 2] = [
    "CREATE TABLE trainees (
         id INTEGER PRIMARY KEY,
         name TEXT NOT NULL UNIQUE,
         created_at TEXT NOT NULL
     );
     CREATE TABLE sessions (
         id INTEGER PRIMARY KEY,
         trainee_id INTEGER NOT NULL REFERENCES trainees(id),
         started_at TEXT NOT NULL
     );
     CREATE TABLE runs (
         id INTEGER PRIMARY KEY,
         session_id INTEGER NOT NULL REFERENCES sessions(id),
         started_at TEXT NOT NULL,
         preset TEXT NOT NULL,
         payload_kg REAL NOT NULL,
         knots_json TEXT NOT NULL,
         time_s REAL NOT NULL,
         optimal_time_s REAL NOT NULL,
         score_json TEXT NOT NULL
     );
     CREATE INDEX sessions_trainee ON sessions(trainee_id);
     CREATE INDEX runs_session ON runs(session_id);",
    "ALTER TABLE runs ADD COLUMN max_deviation_m REAL NOT NULL DEFAULT 0;
     ALTER TABLE runs ADD COLUMN fence_breaches INTEGER NOT NULL DEFAULT 0;
     UPDATE runs SET
         max_deviation_m = coalesce(json_extract(score_json, '$.max_deviation_m'), 0),
         fence_breaches = coalesce(json_extract(score_json, '$.fence_breaches'), 0);",
];

/// SQLite's present time as RFC 3339 UTC with milliseconds.
const NOW: &str = "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')";

/// How long a statement waits for another connection's lock before it gives up.
const BUSY_WAIT: Duration = Duration::from_secs(5);

/// Everything that can go wrong with a records file; each message names the file or the trainee.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordsError {
    /// The file is not there (readers never create one).
    #[error(
        "no records file at {}: no run has been stored there yet; record a run in the app, or give --records FILE",
        path.display()
    )]
    Missing {
        /// The file asked for.
        path: PathBuf,
    },
    /// The file is not an SQLite database, or it is damaged.
    #[error("{} is not a records database or it is damaged ({msg}); give another --records FILE, or move this one away", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// SQLite's words.
        msg: String,
    },
    /// The file was written by a newer program.
    #[error("{} has records schema version {found}, newer than this program's {SCHEMA_VERSION}; update hydroplan", path.display())]
    NewerSchema {
        /// The file.
        path: PathBuf,
        /// Its `user_version`.
        found: i64,
    },
    /// No trainee of that name.
    #[error("no trainee named '{name}' in {}; its trainees are: {}", path.display(), if known.is_empty() { "none yet".to_string() } else { known.join(", ") })]
    UnknownTrainee {
        /// The name asked for.
        name: String,
        /// The file.
        path: PathBuf,
        /// The trainees it has.
        known: Vec<String>,
    },
    /// A trainee needs a name.
    #[error("a trainee's name cannot be empty; give one")]
    EmptyName,
    /// No session of that id.
    #[error("no session {id} in {}; start one first", path.display())]
    UnknownSession {
        /// The session id asked for.
        id: i64,
        /// The file.
        path: PathBuf,
    },
    /// A run's start time is not an RFC 3339 time.
    #[error("the run's start time '{value}' is not an RFC 3339 time such as 2026-03-01T09:30:00Z")]
    BadTime {
        /// The text given.
        value: String,
    },
    /// A number of a run to store is NaN or infinite (it would be stored as null).
    #[error("the run's {what} is not a finite number; score the run again")]
    NotFinite {
        /// Which number.
        what: &'static str,
    },
    /// A stored run's knots or score card does not parse.
    #[error("{}: run {run} has an unreadable {what}: {msg}", path.display())]
    BadRow {
        /// The file.
        path: PathBuf,
        /// The run's id.
        run: i64,
        /// `knots` or `score card`.
        what: &'static str,
        /// The parser's words.
        msg: String,
    },
    /// The records' folder cannot be made.
    #[error("cannot make the records folder {}: {source}", path.display())]
    Folder {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Any other failure of SQLite or of the file system.
    #[error("records {}: {source}", path.display())]
    Sqlite {
        /// The file.
        path: PathBuf,
        /// SQLite's error.
        source: rusqlite::Error,
    },
}

/// Result of the records functions.
pub type Result<T> = std::result::Result<T, RecordsError>;

/// A trainee's id in a records file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub struct TraineeId(pub i64);

/// A session's id in a records file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub struct SessionId(pub i64);

/// A run's id in a records file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub struct RunId(pub i64);

/// A run to store: what was flown and its score card.
#[derive(Debug, Clone, PartialEq)]
pub struct NewRun {
    /// The preset flown (its name or file).
    pub preset: String,
    /// Payload at the grapple (kg).
    pub payload_kg: f64,
    /// The path's knots (m).
    pub knots_xyz: Vec<[f64; 3]>,
    /// When the run started, RFC 3339; `None` for now.
    pub started_at: Option<String>,
    /// The run's score card.
    pub score: ScoreCard,
}

/// A stored run. The first nine fields are the JSON keys `hydroplan records` promises.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRecord {
    /// The trainee's name.
    pub trainee: String,
    /// When the run started (RFC 3339, UTC).
    pub started_at: String,
    /// The preset flown.
    pub preset: String,
    /// Payload (kg).
    pub payload_kg: f64,
    /// The run's time (s).
    pub time_s: f64,
    /// The optimum's time (s).
    pub optimal_time_s: f64,
    /// `time_s / optimal_time_s`.
    pub ratio: f64,
    /// Largest distance of the grapple from the planned grapple path (m).
    pub max_deviation_m: f64,
    /// Fence breaches.
    pub fence_breaches: u64,
    /// Whether the run ended at the last knot.
    pub arrived: bool,
    /// The run's id.
    pub id: RunId,
    /// Its session's id.
    pub session: SessionId,
    /// The path's knots (m); the JSON key is `knots_xyz_m`.
    #[serde(rename = "knots_xyz_m")]
    pub knots_xyz: Vec<[f64; 3]>,
    /// The whole score card.
    pub score: ScoreCard,
}

/// One session of a trainee's history: the ratio to the optimum of its runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SessionPoint {
    /// The session's id.
    pub session: SessionId,
    /// When it started (RFC 3339, UTC).
    pub started_at: String,
    /// Runs stored in it.
    pub runs: usize,
    /// Those that arrived at the last knot (the ones the ratios are over).
    pub arrived_runs: usize,
    /// Best (lowest) ratio of an arrived run; `None` without one.
    pub best_ratio: Option<f64>,
    /// Mean ratio of the arrived runs; `None` without one.
    pub mean_ratio: Option<f64>,
}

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
    /// Opens the records at `path`, creating the file (and its folder) when missing, migrating an
    /// older schema.
    pub fn open(path: &Path) -> Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| RecordsError::Folder {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        Self::connect(path)
    }

    /// Opens existing records at `path` (migrating an older schema); a missing file is
    /// [`RecordsError::Missing`], never created.
    pub fn open_existing(path: &Path) -> Result<Self> {
        if !path.is_file() {
            return Err(RecordsError::Missing {
                path: path.to_path_buf(),
            });
        }
        Self::connect(path)
    }

    fn connect(path: &Path) -> Result<Self> {
        let conn = Connection::open(path).map_err(|e| error(path, e))?;
        let mut r = Records {
            conn,
            path: path.to_path_buf(),
        };
        r.configure().map_err(|e| error(path, e))?;
        r.migrate()?;
        Ok(r)
    }

    /// WAL, full sync, foreign keys, a wait for locks.
    fn configure(&self) -> rusqlite::Result<()> {
        self.conn.busy_timeout(BUSY_WAIT)?;
        // The first statement that reads the file: a file that is not a database fails here.
        let mode: String = self.conn.query_row("PRAGMA journal_mode = WAL", [], |r| r.get(0))?;
        if !mode.eq_ignore_ascii_case("wal") {
            tracing::warn!("records {}: journal mode {mode}, not WAL", self.path.display());
        }
        self.conn.pragma_update(None, "synchronous", "FULL")?;
        self.conn.pragma_update(None, "foreign_keys", true)?;
        Ok(())
    }

    /// Brings the schema to [`SCHEMA_VERSION`], one transaction per step.
    fn migrate(&mut self) -> Result<()> {
        let found = self.version()?;
        if found > SCHEMA_VERSION {
            return Err(RecordsError::NewerSchema {
                path: self.path.clone(),
                found,
            });
        }
        for v in found..SCHEMA_VERSION {
            let path = self.path.clone();
            let mut step = || -> rusqlite::Result<()> {
                let tx = self.conn.transaction()?;
                tx.execute_batch(MIGRATIONS[v as usize])?;
                tx.pragma_update(None, "user_version", v + 1)?;
                tx.commit()
            };
            step().map_err(|e| error(&path, e))?;
            tracing::info!("records {}: schema migrated to version {}", path.display(), v + 1);
        }
        Ok(())
    }

    /// The file's schema version (`PRAGMA user_version`; 0 for a new file).
    pub fn version(&self) -> Result<i64> {
        self.conn
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .map_err(|e| self.err(e))
    }

    /// The file these records are in.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn err(&self, e: rusqlite::Error) -> RecordsError {
        error(&self.path, e)
    }

    /// The trainee named `name` (trimmed), added when new.
    pub fn add_trainee(&self, name: &str) -> Result<TraineeId> {
        let name = name.trim();
        if name.is_empty() {
            return Err(RecordsError::EmptyName);
        }
        self.conn
            .execute(
                &format!("INSERT INTO trainees (name, created_at) VALUES (?1, {NOW}) ON CONFLICT(name) DO NOTHING"),
                [name],
            )
            .map_err(|e| self.err(e))?;
        self.conn
            .query_row("SELECT id FROM trainees WHERE name = ?1", [name], |r| r.get(0))
            .map(TraineeId)
            .map_err(|e| self.err(e))
    }

    /// Every trainee's name, in alphabetical order.
    pub fn trainees(&self) -> Result<Vec<String>> {
        let mut st = self
            .conn
            .prepare("SELECT name FROM trainees ORDER BY name")
            .map_err(|e| self.err(e))?;
        st.query_map([], |r| r.get(0))
            .and_then(|rows| rows.collect())
            .map_err(|e| self.err(e))
    }

    /// The trainee named `name`, or [`RecordsError::UnknownTrainee`] listing those there are.
    pub fn trainee(&self, name: &str) -> Result<TraineeId> {
        let id = self
            .conn
            .query_row("SELECT id FROM trainees WHERE name = ?1", [name.trim()], |r| r.get(0))
            .optional()
            .map_err(|e| self.err(e))?;
        match id {
            Some(id) => Ok(TraineeId(id)),
            None => Err(RecordsError::UnknownTrainee {
                name: name.to_string(),
                path: self.path.clone(),
                known: self.trainees()?,
            }),
        }
    }

    /// Starts a session of `trainee` now.
    pub fn start_session(&self, trainee: TraineeId) -> Result<SessionId> {
        self.conn
            .execute(
                &format!("INSERT INTO sessions (trainee_id, started_at) VALUES (?1, {NOW})"),
                [trainee.0],
            )
            .map_err(|e| self.err(e))?;
        Ok(SessionId(self.conn.last_insert_rowid()))
    }

    /// Stores a run in `session`, in one transaction: all of it or, if anything fails or the
    /// process dies before the commit, none of it.
    pub fn add_run(&mut self, session: SessionId, run: &NewRun) -> Result<RunId> {
        let path = self.path.clone();
        let s = &run.score;
        let card = [
            s.time_s,
            s.optimal_time_s,
            s.ratio,
            s.mean_deviation_m,
            s.max_deviation_m,
        ];
        if !card.iter().all(|v| v.is_finite()) {
            return Err(RecordsError::NotFinite { what: "score card" });
        }
        if !run.payload_kg.is_finite() {
            return Err(RecordsError::NotFinite { what: "payload" });
        }
        if !run.knots_xyz.iter().flatten().all(|v| v.is_finite()) {
            return Err(RecordsError::NotFinite { what: "knots" });
        }
        let score_json = serde_json::to_string(&run.score).map_err(|e| RecordsError::BadRow {
            path: path.clone(),
            run: 0,
            what: "score card",
            msg: e.to_string(),
        })?;
        let knots_json = serde_json::to_string(&run.knots_xyz).map_err(|e| RecordsError::BadRow {
            path: path.clone(),
            run: 0,
            what: "knots",
            msg: e.to_string(),
        })?;
        let tx = self.conn.transaction().map_err(|e| error(&path, e))?;
        let known: Option<i64> = tx
            .query_row("SELECT id FROM sessions WHERE id = ?1", [session.0], |r| r.get(0))
            .optional()
            .map_err(|e| error(&path, e))?;
        if known.is_none() {
            return Err(RecordsError::UnknownSession { id: session.0, path });
        }
        let started: Option<String> = tx
            .query_row(
                "SELECT strftime('%Y-%m-%dT%H:%M:%fZ', coalesce(?1, 'now'))",
                [&run.started_at],
                |r| r.get(0),
            )
            .map_err(|e| error(&path, e))?;
        let started = match (started, &run.started_at) {
            (Some(s), None) => s,
            (Some(s), Some(given)) if given.contains('T') => s,
            (_, given) => {
                return Err(RecordsError::BadTime {
                    value: given.clone().unwrap_or_default(),
                });
            }
        };
        tx.execute(
            "INSERT INTO runs (session_id, started_at, preset, payload_kg, knots_json, time_s, optimal_time_s,
                               score_json, max_deviation_m, fence_breaches)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
            params![
                session.0,
                started,
                run.preset,
                run.payload_kg,
                knots_json,
                s.time_s,
                s.optimal_time_s,
                score_json,
                s.max_deviation_m,
                s.fence_breaches as i64
            ],
        )
        .map_err(|e| error(&path, e))?;
        let id = tx.last_insert_rowid();
        tx.commit().map_err(|e| error(&path, e))?;
        Ok(RunId(id))
    }

    /// Runs matching `filter` (an SQL condition on `t`, trainees, and `r`, runs), oldest first.
    fn query_runs(&self, filter: &str, args: &[&dyn rusqlite::ToSql]) -> Result<Vec<RunRecord>> {
        let sql = format!(
            "SELECT t.name, r.started_at, r.preset, r.payload_kg, r.time_s, r.optimal_time_s,
                    r.max_deviation_m, r.fence_breaches, r.id, r.session_id, r.knots_json, r.score_json
             FROM runs r JOIN sessions s ON s.id = r.session_id JOIN trainees t ON t.id = s.trainee_id
             WHERE {filter} ORDER BY r.started_at, r.id"
        );
        let mut st = self.conn.prepare(&sql).map_err(|e| self.err(e))?;
        type Row = (
            String,
            String,
            String,
            f64,
            f64,
            f64,
            f64,
            i64,
            i64,
            i64,
            String,
            String,
        );
        let rows: Vec<Row> = st
            .query_map(args, |r| {
                Ok((
                    r.get(0)?,
                    r.get(1)?,
                    r.get(2)?,
                    r.get(3)?,
                    r.get(4)?,
                    r.get(5)?,
                    r.get(6)?,
                    r.get(7)?,
                    r.get(8)?,
                    r.get(9)?,
                    r.get(10)?,
                    r.get(11)?,
                ))
            })
            .and_then(|rows| rows.collect())
            .map_err(|e| self.err(e))?;
        rows.into_iter()
            .map(
                |(
                    trainee,
                    started_at,
                    preset,
                    payload_kg,
                    time_s,
                    optimal_time_s,
                    dev,
                    fences,
                    id,
                    session,
                    knots,
                    score,
                )| {
                    let bad = |what, e: serde_json::Error| RecordsError::BadRow {
                        path: self.path.clone(),
                        run: id,
                        what,
                        msg: e.to_string(),
                    };
                    let knots_xyz = serde_json::from_str(&knots).map_err(|e| bad("knots", e))?;
                    let score: ScoreCard = serde_json::from_str(&score).map_err(|e| bad("score card", e))?;
                    Ok(RunRecord {
                        trainee,
                        started_at,
                        preset,
                        payload_kg,
                        time_s,
                        optimal_time_s,
                        ratio: time_s / optimal_time_s,
                        max_deviation_m: dev,
                        fence_breaches: fences.max(0) as u64,
                        arrived: score.arrived,
                        id: RunId(id),
                        session: SessionId(session),
                        knots_xyz,
                        score,
                    })
                },
            )
            .collect()
    }

    /// Every stored run, oldest first.
    pub fn list_runs(&self) -> Result<Vec<RunRecord>> {
        self.query_runs("1", &[])
    }

    /// The runs of the trainee named `name`, oldest first; an unknown name is an error.
    pub fn runs_of(&self, name: &str) -> Result<Vec<RunRecord>> {
        let id = self.trainee(name)?;
        self.query_runs("t.id = ?1", &[&id.0])
    }

    /// The trainee's best run: the lowest ratio among the runs that arrived.
    pub fn best_of(&self, name: &str) -> Result<Option<RunRecord>> {
        Ok(self
            .runs_of(name)?
            .into_iter()
            .filter(|r| r.arrived)
            .min_by(|a, b| a.ratio.total_cmp(&b.ratio)))
    }

    /// The trainee's last stored run.
    pub fn last_of(&self, name: &str) -> Result<Option<RunRecord>> {
        Ok(self.runs_of(name)?.pop())
    }

    /// The trainee's history: per session, oldest first, the ratio of its arrived runs.
    pub fn history(&self, name: &str) -> Result<Vec<SessionPoint>> {
        let id = self.trainee(name)?;
        let mut st = self
            .conn
            .prepare("SELECT id, started_at FROM sessions WHERE trainee_id = ?1 ORDER BY started_at, id")
            .map_err(|e| self.err(e))?;
        let sessions: Vec<(i64, String)> = st
            .query_map([id.0], |r| Ok((r.get(0)?, r.get(1)?)))
            .and_then(|rows| rows.collect())
            .map_err(|e| self.err(e))?;
        let runs = self.runs_of(name)?;
        Ok(sessions
            .into_iter()
            .map(|(sid, started_at)| {
                let of: Vec<&RunRecord> = runs.iter().filter(|r| r.session.0 == sid).collect();
                let ratios: Vec<f64> = of.iter().filter(|r| r.arrived).map(|r| r.ratio).collect();
                SessionPoint {
                    session: SessionId(sid),
                    started_at,
                    runs: of.len(),
                    arrived_runs: ratios.len(),
                    best_ratio: ratios.iter().copied().min_by(f64::total_cmp),
                    mean_ratio: (!ratios.is_empty()).then(|| ratios.iter().sum::<f64>() / ratios.len() as f64),
                }
            })
            .collect())
    }
}

/// An SQLite error on `path`: a file that is not a database, or a damaged one, is
/// [`RecordsError::Corrupt`].
fn error(path: &Path, e: rusqlite::Error) -> RecordsError {
    if let rusqlite::Error::SqliteFailure(f, msg) = &e
        && matches!(f.code, ErrorCode::NotADatabase | ErrorCode::DatabaseCorrupt)
    {
        return RecordsError::Corrupt {
            path: path.to_path_buf(),
            msg: msg.clone().unwrap_or_else(|| f.to_string()),
        };
    }
    RecordsError::Sqlite {
        path: path.to_path_buf(),
        source: e,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hydroplan_core::{Optimum, RecordedRun, RunSample, ScoreOptions, score};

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

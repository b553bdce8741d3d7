//! The schema, its migrations and opening a file: WAL, full sync, foreign keys, a wait for
//! locks, an older schema migrated one transaction per step.

use std::path::Path;
use std::time::Duration;

use rusqlite::Connection;

use super::error::error;
use super::{Records, RecordsError, Result};

/// Schema version this program writes; older files are migrated on open.
pub const SCHEMA_VERSION: i64 = 2;

/// The migration from version `i` to `i + 1`, in order.
pub(super) const MIGRATIONS: [&str; 2] = [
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

/// How long a statement waits for another connection's lock before it gives up.
const BUSY_WAIT: Duration = Duration::from_secs(5);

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
}

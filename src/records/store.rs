//! The writes: trainees, sessions and runs, each run in one transaction.

use rusqlite::{OptionalExtension, params};

use super::error::error;
use super::{NewRun, Records, RecordsError, Result, RunId, SessionId, TraineeId};

/// SQLite's present time as RFC 3339 UTC with milliseconds.
const NOW: &str = "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')";

impl Records {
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
}

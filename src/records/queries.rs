//! The reads: trainees by name, runs oldest first (all, one trainee's, the best, the last), and
//! a trainee's history per session.

use hydroplan_core::ScoreCard;
use rusqlite::OptionalExtension;

use super::{Records, RecordsError, Result, RunId, RunRecord, SessionId, SessionPoint, TraineeId};

impl Records {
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

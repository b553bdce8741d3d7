//! The values stored and read: the ids of a records file, a run to store, a stored run, and a
//! session's point of a trainee's history.

use hydroplan_core::ScoreCard;
use serde::Serialize;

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

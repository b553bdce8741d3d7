//! The planner's one error type: every way a request, a machine file or a preset can be wrong,
//! and the positions (line, column) in a file that its messages give.

use std::path::PathBuf;
use std::sync::Arc;

/// Everything that can go wrong in the core; the `Display` of each variant says what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A Cartesian knot lies outside the arm's reach (inverse kinematics, eq. A.6).
    #[error("knot {knot} at ({:.3}, {:.3}, {:.3}) m is unreachable: {reason}; move it closer to the machine", point[0], point[1], point[2])]
    Unreachable {
        /// Index of the knot in the path (from 0).
        knot: usize,
        /// The knot's end-effector position x, y, z in the base frame (m).
        point: [f64; 3],
        /// Why the inverse kinematics has no solution there.
        reason: String,
    },
    /// A joint angle lies outside its limits (Table A.1).
    #[error("knot {knot}: {joint} angle {value:.2} deg is outside its limits {min:.1} .. {max:.1} deg; move the knot")]
    JointLimit {
        /// Index of the knot in the path (from 0), or the knot nearest the offending point.
        knot: usize,
        /// Name of the joint (`swing`, `boom` or `stick`).
        joint: &'static str,
        /// The joint angle there (deg).
        value: f64,
        /// The joint's lower limit (deg).
        min: f64,
        /// The joint's upper limit (deg).
        max: f64,
    },
    /// The path has fewer than two knots.
    #[error("a path needs at least 2 knots, this one has {count}; add knots")]
    TooFewKnots {
        /// Number of knots the path has.
        count: usize,
    },
    /// Two consecutive knots coincide, so the interval between them carries no motion.
    #[error("knots {first} and {second} are the same point; delete one of them")]
    DuplicateKnot {
        /// Index of the first of the two knots (from 0).
        first: usize,
        /// Index of the second knot, the one right after `first`.
        second: usize,
    },
    /// A number in the request is NaN or infinite.
    #[error("{what} is not a finite number ({value}); give a real value")]
    NotFinite {
        /// Which number it is (the payload, a knot's coordinate or joint angle).
        what: String,
        /// The value given (NaN or ±infinity).
        value: f64,
    },
    /// The payload is negative.
    #[error("payload {payload_kg} kg is negative; give 0 kg or more")]
    NegativePayload {
        /// Payload given (kg).
        payload_kg: f64,
    },
    /// Holding the payload somewhere on the path needs more than the relief pressure.
    #[error(
        "payload too heavy: near knot {knot} the {actuator} would need {pressure_mpa:.1} MPa just to hold it, above the {relief_mpa:.1} MPa {}; lighten the payload or bring the path closer",
        if *reserve > 0.0 { format!("its relief leaves with {:.0} % held back for the feedback (try a smaller --reserve)", reserve * 100.0) } else { "relief".to_string() }
    )]
    PayloadTooHeavy {
        /// Index of the knot nearest where it happens (from 0).
        knot: usize,
        /// The actuator that falls short (swing motor, boom cylinders or stick cylinder).
        actuator: &'static str,
        /// Holding pressure needed (MPa).
        pressure_mpa: f64,
        /// The actuator's relief pressure, less the reserve (MPa).
        relief_mpa: f64,
        /// The reserve held back for the feedback (fraction; 0 for none).
        reserve: f64,
    },
    /// Even held still, the payload leaves the machine a tip-over margin below the minimum
    /// (`stability.rs`: 1 fully stable, 0 on a tipping line, negative tips).
    #[error("near knot {knot} the machine {} even at rest: tip margin {margin:.3}, below the required {min_margin:.2} (1 = fully stable, 0 = on the tipping line); lighten the payload or bring the knot closer to the machine", if *margin < 0.0 { "tips over" } else { "is too close to tipping" })]
    TipOver {
        /// Index of the knot nearest where it happens (from 0).
        knot: usize,
        /// Tip-over margin there (dimensionless: 1 fully stable, 0 on a tipping line).
        margin: f64,
        /// The least margin the request allows (dimensionless).
        min_margin: f64,
    },
    /// An option of the request is out of range.
    #[error("option {name} = {value} is invalid: {reason}")]
    BadOption {
        /// Name of the option, as in the request.
        name: &'static str,
        /// The value given (for a count or a flag, that number as `f64`).
        value: f64,
        /// What the option needs.
        reason: &'static str,
    },
    /// Given intervals h_i do not fit the path (wrong count, non-positive or NaN).
    #[error(
        "{count} intervals given for a path that needs {expected}: {reason}; give {expected} positive durations in seconds"
    )]
    BadIntervals {
        /// Number of intervals given.
        count: usize,
        /// Number of intervals the path needs: one per pair of consecutive knots.
        expected: usize,
        /// What is wrong with them.
        reason: &'static str,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error that stopped it.
        #[source]
        source: IoError,
    },
    /// A preset file is malformed (TOML syntax, unknown key, wrong type).
    #[error("{}:{line}:{column}: {msg}", path.display())]
    Preset {
        /// The preset file.
        path: PathBuf,
        /// Line of the error in the file (from 1).
        line: usize,
        /// Column of the error in that line (from 1).
        column: usize,
        /// What is wrong there.
        msg: String,
    },
    /// A machine file does not parse (XML or TOML syntax, unknown key, wrong type): where, and why.
    #[error("machine file {}:{line}:{column}: {msg}", path.display())]
    MachineSyntax {
        /// The machine file.
        path: PathBuf,
        /// Line of the error in the file (from 1).
        line: usize,
        /// Column of the error in that line (from 1).
        column: usize,
        /// What is wrong there.
        msg: String,
    },
    /// No preset file or bundled preset has this name.
    #[error("no preset file or bundled preset named '{name}'; give a path to a .toml file or one of: {}", available.join(", "))]
    UnknownPreset {
        /// The name or path asked for.
        name: String,
        /// Names of the presets that can be given instead.
        available: Vec<String>,
    },
    /// A machine description (URDF or hydraulics file) parses but is inconsistent or out of range.
    #[error("machine file {}: {msg}", path.display())]
    Machine {
        /// The machine file.
        path: PathBuf,
        /// What is inconsistent or out of range.
        msg: String,
    },
    /// No feasible motion exists along this path (every timing breaks a constraint).
    #[error("no feasible timing for this path: {reason}")]
    Infeasible {
        /// Why no timing works.
        reason: String,
    },
    /// The work cell of a preset or request is wrong (an obstacle's shape or sizes, the ground).
    #[error("scene: {msg}")]
    BadScene {
        /// What is wrong with the work cell.
        msg: String,
    },
    /// The motion brings an arm part closer than the clearance margin to an obstacle, the ground
    /// or the machine's own undercarriage (`collision/`).
    #[error(
        "the {link} comes within {clearance_m:.3} m of {obstacle} at t = {t_s:.2} s near knot {knot}, closer than the {margin_m:.2} m margin; move that knot away from {obstacle}"
    )]
    Collision {
        /// The arm's link that comes too close (URDF name).
        link: String,
        /// What it comes close to: an obstacle's name, `ground`, or the undercarriage's link name.
        obstacle: String,
        /// Time of the contact from the start of the motion (s).
        t_s: f64,
        /// Index of the knot passed nearest that time (from 0).
        knot: usize,
        /// Least distance between them there; 0 when touching or overlapping (m).
        clearance_m: f64,
        /// The clearance margin the request asks for (m).
        margin_m: f64,
    },
    /// The motion crosses a virtual fence of the preset's `[fences]` (`fences/`): a ceiling, a
    /// floor, the swing sector or a keep-out volume.
    #[error(
        "the {link} crosses the fence '{fence}' {}, {beyond_m:.3} m beyond it; move that knot back inside the fences or move the fence in the preset's [fences]",
        match t_s { Some(t) => format!("at t = {t:.2} s near knot {knot}"), None => format!("at knot {knot}") }
    )]
    FenceCrossed {
        /// The fence: `ceiling`, `floor`, `swing min`, `swing max` or the keep-out's name.
        fence: String,
        /// The arm's link that crosses it (URDF name), or `swing` for the swing sector.
        link: String,
        /// Time of the crossing from the start of the motion (s); `None` for a knot found beyond
        /// a fence before anything is planned.
        t_s: Option<f64>,
        /// Index of the knot passed nearest that time, or the knot beyond the fence (from 0).
        knot: usize,
        /// How far beyond the fence the arm is there (m; for the swing sector, of arc at the
        /// grapple's radius).
        beyond_m: f64,
    },
    /// The route search (Sec. 5.2's candidate paths) found no collision-free, feasible way from
    /// the start to the goal through the work cell.
    #[error("no route: {reason}")]
    NoRoute {
        /// Why: the pose that is blocked and by what, or the roadmap that closes the way.
        reason: String,
    },
    /// The run was cancelled by the caller.
    #[error("planning cancelled")]
    Cancelled,
    /// The dynamic twin's solver could not fly the plan.
    #[error("the dynamic simulation stopped at t = {t_s:.3} s: {reason}")]
    Simulation {
        /// Time reached (s).
        t_s: f64,
        /// The solver's message.
        reason: String,
    },
    /// A recorded operator run, or the optimum it is set against, cannot be scored
    /// (`score.rs`): too few samples, time running backwards, a number that is not finite.
    #[error("cannot score the run: {reason}; record it again")]
    BadRun {
        /// What is wrong, naming the sample or knot.
        reason: String,
    },
}

/// A `std::io::Error` kept as the source of [`Error::Io`], shared so that the error stays
/// `Clone`; two compare equal when their kind and message are.
#[derive(Debug, Clone)]
pub struct IoError(pub Arc<std::io::Error>);

impl IoError {
    /// An error of `kind` with this message, where no system call failed (a file missing from a
    /// set of sources).
    pub fn new(kind: std::io::ErrorKind, msg: &str) -> Self {
        Self(Arc::new(std::io::Error::new(kind, msg.to_string())))
    }
}

impl From<std::io::Error> for IoError {
    fn from(e: std::io::Error) -> Self {
        Self(Arc::new(e))
    }
}

impl PartialEq for IoError {
    fn eq(&self, other: &Self) -> bool {
        self.0.kind() == other.0.kind() && self.0.to_string() == other.0.to_string()
    }
}

impl std::fmt::Display for IoError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for IoError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(self.0.as_ref())
    }
}

impl Error {
    /// A file `path` that could not be read or written, and why.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source: source.into(),
        }
    }
}

/// 1-based line and column of a byte offset in `text`: where a TOML or URDF file's error lies.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The bytes of a file as text; for invalid UTF-8, the 1-based line and column of the first bad
/// byte and a message.
pub(crate) fn decode_utf8(bytes: &[u8]) -> std::result::Result<&str, (usize, usize, String)> {
    std::str::from_utf8(bytes).map_err(|e| {
        let good = &bytes[..e.valid_up_to()];
        // The valid prefix is UTF-8 by definition.
        let prefix = std::str::from_utf8(good).unwrap_or_default();
        let (line, column) = line_col(prefix, prefix.len());
        (line, column, "the file is not UTF-8 text".to_string())
    })
}

/// Shorthand used across the core.
pub type Result<T, E = Error> = std::result::Result<T, E>;

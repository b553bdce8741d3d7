//! What a flight reports beside its deviation (ours): the contour deviation (the grapple's
//! distance to the planned path near the reference's progress), the arrival and settling at the
//! last knot, the swing's overrun past each turn of the planned swing, and the time the make-up
//! checks and port reliefs pass oil. Pure functions over sample series, so each definition can
//! be checked on a hand-made series.

use super::flight::FlightSample;

/// Arrival radius (m): the grapple has arrived when it is this close to the last knot (and
/// slower than [`AT_REST_SPEED_M_S`]); the contract's definition.
pub const ARRIVAL_RADIUS_M: f64 = 0.05;
/// Speed below which the grapple counts as at rest (m/s); the contract's definition.
pub const AT_REST_SPEED_M_S: f64 = 0.05;
/// How long the grapple must stay at rest to count as settled (s); the contract's definition.
pub const SETTLE_HOLD_S: f64 = 0.5;
/// How long a flight runs on past the plan's end, at most, waiting to settle (s); the
/// contract's definition.
pub const MAX_SETTLE_S: f64 = 3.0;
/// Flow above which a make-up check or a port relief counts as passing (m³/s, 1 L/min); the
/// contract's definition.
pub const VALVE_PASSING_M3_S: f64 = 1.0 / 60_000.0;
/// Half-width of the window of planned time around the reference's progress within which the
/// contour deviation looks for the nearest planned point (s): wide enough for a grapple that
/// lags the reference, narrow enough that a path passing near itself later does not count.
pub const CONTOUR_WINDOW_S: f64 = 1.0;

/// The planned grapple path as a polyline with the plan's time at each vertex (for the contour
/// deviation).
#[derive(Debug, Clone, Default)]
pub struct PlannedPath {
    times: Vec<f64>,
    points: Vec<[f64; 3]>,
}

impl PlannedPath {
    /// A path through `points` at increasing `times` (the shorter length of the two is used).
    pub fn new(times: Vec<f64>, points: Vec<[f64; 3]>) -> Self {
        let n = times.len().min(points.len());
        let (mut times, mut points) = (times, points);
        times.truncate(n);
        points.truncate(n);
        Self { times, points }
    }

    /// Distance from `p` to the nearest point of the path's stretch between planned times
    /// `progress − window` and `progress + window` (m); ∞ for an empty path.
    pub fn contour_distance(&self, p: &[f64; 3], progress: f64, window: f64) -> f64 {
        let n = self.points.len();
        if n == 0 {
            return f64::INFINITY;
        }
        if n == 1 {
            return distance(p, &self.points[0]);
        }
        // Segments [i, i + 1] that overlap the window.
        let first = self.times.partition_point(|&t| t < progress - window).saturating_sub(1);
        let last = self
            .times
            .partition_point(|&t| t <= progress + window)
            .clamp(first + 1, n - 1);
        (first..last).fold(f64::INFINITY, |m, i| {
            m.min(segment_distance(p, &self.points[i], &self.points[i + 1]))
        })
    }
}

/// Distance from `p` to the segment from `a` to `b` (m).
fn segment_distance(p: &[f64; 3], a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let ab: [f64; 3] = std::array::from_fn(|i| b[i] - a[i]);
    let ap: [f64; 3] = std::array::from_fn(|i| p[i] - a[i]);
    let len2 = dot(&ab, &ab);
    let w = if len2 > 0.0 {
        (dot(&ap, &ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q: [f64; 3] = std::array::from_fn(|i| a[i] + w * ab[i]);
    distance(p, &q)
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Euclidean distance between two points (m).
pub(super) fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The first time the grapple is within [`ARRIVAL_RADIUS_M`] of `end` and slower than
/// [`AT_REST_SPEED_M_S`] (s); `None` if it never is.
pub fn arrival_time(samples: &[FlightSample], end: &[f64; 3]) -> Option<f64> {
    samples
        .iter()
        .find(|s| distance(&s.xyz, end) <= ARRIVAL_RADIUS_M && s.speed_m_s < AT_REST_SPEED_M_S)
        .map(|s| s.t)
}

/// The index of the sample that closes the first stretch, starting at or after `from_t`, over
/// which the grapple stays slower than [`AT_REST_SPEED_M_S`] for [`SETTLE_HOLD_S`]; `None` if
/// the series ends first.
pub fn settle_index(samples: &[FlightSample], from_t: f64) -> Option<usize> {
    let mut still_since: Option<f64> = None;
    for (i, s) in samples.iter().enumerate() {
        if s.t < from_t || s.speed_m_s >= AT_REST_SPEED_M_S {
            still_since = None;
            continue;
        }
        let since = *still_since.get_or_insert(s.t);
        // A hair of slack so that a stretch of whole 10 ms samples reaches 0.5 s.
        if s.t - since >= SETTLE_HOLD_S - 1e-9 {
            return Some(i);
        }
    }
    None
}

/// The largest overrun of the flown swing past the end of each monotone stretch of the planned
/// swing (rad, zero or more): after a stretch that ends at angle θ_e moving in direction d, the
/// largest d (θ − θ_e) of the flown swing until the next stretch ends (or the series ends).
pub fn swing_overrun(samples: &[FlightSample]) -> f64 {
    // Ends of the planned swing's monotone stretches: (index, direction).
    let mut ends: Vec<(usize, f64)> = Vec::new();
    let mut dir = 0.0;
    let mut last_moving = 0;
    for i in 1..samples.len() {
        let step = samples[i].planned_joints[0] - samples[i - 1].planned_joints[0];
        if step.abs() <= 1e-12 {
            continue;
        }
        if dir != 0.0 && step.signum() != dir {
            ends.push((last_moving, dir));
        }
        dir = step.signum();
        last_moving = i;
    }
    if dir != 0.0 {
        ends.push((last_moving, dir));
    }
    let mut worst = 0.0_f64;
    for (k, &(end, d)) in ends.iter().enumerate() {
        let until = ends.get(k + 1).map_or(samples.len(), |next| next.0 + 1);
        let target = samples[end].planned_joints[0];
        for s in &samples[end..until] {
            worst = worst.max(d * (s.joints[0] - target));
        }
    }
    worst
}

/// How many samples `passing` holds for, and the time they cover (s): each sample's share of
/// the series, half the span to each neighbour.
pub fn time_passing(samples: &[FlightSample], passing: impl Fn(&FlightSample) -> bool) -> (usize, f64) {
    let n = samples.len();
    let mut count = 0;
    let mut seconds = 0.0;
    for (i, s) in samples.iter().enumerate() {
        if !passing(s) {
            continue;
        }
        count += 1;
        let before = if i > 0 { s.t - samples[i - 1].t } else { 0.0 };
        let after = if i + 1 < n { samples[i + 1].t - s.t } else { 0.0 };
        seconds += 0.5 * (before + after);
    }
    (count, seconds)
}

#[cfg(test)]
mod tests {
    use approx::assert_relative_eq;

    use super::*;

    /// A U-shaped planned path, sampled every 10 ms: out along x (y = 0) for 2 s, across to
    /// y = `gap` in 0.2 s, back along x for 2 s; it passes within `gap` of itself.
    fn hairpin(gap: f64) -> PlannedPath {
        let mut times = Vec::new();
        let mut points = Vec::new();
        for i in 0..=420 {
            let t = f64::from(i) * 0.01;
            let p = if t <= 2.0 {
                [t, 0.0, 0.0]
            } else if t <= 2.2 {
                [2.0, gap * (t - 2.0) / 0.2, 0.0]
            } else {
                [2.0 - (t - 2.2), gap, 0.0]
            };
            times.push(t);
            points.push(p);
        }
        PlannedPath::new(times, points)
    }

    fn at_rest(t: f64, xyz: [f64; 3], speed: f64) -> FlightSample {
        FlightSample {
            t,
            xyz,
            speed_m_s: speed,
            ..FlightSample::default()
        }
    }

    #[test]
    fn a_path_offset_by_a_known_distance_reads_that_distance() {
        let path = hairpin(0.3);
        let offset = 0.07;
        for i in 0..=42 {
            let t = f64::from(i) * 0.1;
            // Straight above the planned point at the same time: the nearest planned point.
            let p = path.points[(i * 10) as usize];
            let flown = [p[0], p[1], p[2] + offset];
            assert_relative_eq!(
                path.contour_distance(&flown, t, CONTOUR_WINDOW_S),
                offset,
                epsilon = 1e-12
            );
        }
    }

    #[test]
    fn a_grapple_behind_on_the_path_is_on_the_contour() {
        // Half a second behind on the out leg: metres of deviation in time, none from the path.
        let path = hairpin(0.3);
        let (t, behind) = (1.5, [1.0, 0.0, 0.0]);
        assert!(distance(&behind, &[t, 0.0, 0.0]) > 0.4);
        assert!(path.contour_distance(&behind, t, CONTOUR_WINDOW_S) < 1e-12);
    }

    #[test]
    fn a_path_that_passes_near_itself_hides_nothing() {
        // At t = 0.5 s (planned at x = 0.5 on the out leg) the grapple sits on the return leg,
        // which passes 0.3 m from the out leg: the nearest planned point anywhere is the return
        // leg under it, but within the window around the progress it is the out leg, 0.3 m off.
        let path = hairpin(0.3);
        let flown = [1.2, 0.3, 0.0];
        let anywhere = path.contour_distance(&flown, 2.1, 10.0);
        assert!(anywhere < 1e-12, "{anywhere}");
        assert_relative_eq!(
            path.contour_distance(&flown, 0.5, CONTOUR_WINDOW_S),
            0.3,
            epsilon = 1e-12
        );
    }

    #[test]
    fn arrival_is_the_first_sample_near_the_end_and_at_rest() {
        let end = [1.0, 0.0, 0.0];
        // Passing through the arrival radius fast, then coming back slowly.
        let samples = vec![
            at_rest(0.0, [0.9, 0.0, 0.0], 0.5),
            at_rest(0.1, [0.99, 0.0, 0.0], 0.5),
            at_rest(0.2, [1.08, 0.0, 0.0], 0.04),
            at_rest(0.3, [1.04, 0.0, 0.0], 0.04),
            at_rest(0.4, [1.01, 0.0, 0.0], 0.01),
        ];
        assert_eq!(arrival_time(&samples, &end), Some(0.3));
        assert_eq!(arrival_time(&samples[..3], &end), None);
    }

    #[test]
    fn settling_needs_half_a_second_at_rest_after_the_given_time() {
        let mut samples: Vec<FlightSample> = (0..=200)
            .map(|i| {
                let t = f64::from(i) * 0.01;
                // At rest from 0.3 s on, except a twitch at 0.7 s.
                let speed = if t < 0.3 || (t - 0.7).abs() < 0.005 { 0.2 } else { 0.0 };
                at_rest(t, [0.0; 3], speed)
            })
            .collect();
        // Still over [0.3, 0.69], too short, then over [0.71, 1.21]: settled at 1.21 s.
        let i = settle_index(&samples, 0.0).unwrap();
        assert_relative_eq!(samples[i].t, 1.21, epsilon = 1e-9);
        // From 1.5 s on, still at once: settled at 2.0 s.
        let i = settle_index(&samples, 1.5).unwrap();
        assert_relative_eq!(samples[i].t, 2.0, epsilon = 1e-9);
        // Moving to the end: never settled.
        for s in &mut samples[100..] {
            s.speed_m_s = 0.06;
        }
        assert_eq!(settle_index(&samples, 0.0), None);
    }

    /// Planned: up 0 → 1 rad over 1 s, back down to 0.5 rad over 1 s, still for 1 s. Flown: on
    /// the plan, but past the turn it holds, overshooting it by `turn` rad, and past the end it
    /// overshoots by `end` rad.
    fn swing_series(turn: f64, end: f64) -> Vec<FlightSample> {
        let bump = |t: f64, at: f64| (-(t - at).powi(2) / 0.001).exp();
        (0..=300)
            .map(|i| {
                let t = f64::from(i) * 0.01;
                let planned = if t <= 1.0 {
                    t
                } else if t <= 2.0 {
                    1.0 - 0.5 * (t - 1.0)
                } else {
                    0.5
                };
                let flown = if t > 1.0 && t <= 1.5 {
                    1.0 + turn * bump(t, 1.1)
                } else if t > 2.0 {
                    0.5 - end * bump(t, 2.3)
                } else {
                    planned
                };
                let mut s = FlightSample {
                    t,
                    ..FlightSample::default()
                };
                s.planned_joints[0] = planned;
                s.joints[0] = flown;
                s
            })
            .collect()
    }

    #[test]
    fn the_swing_overrun_is_measured_past_each_turn() {
        assert_relative_eq!(swing_overrun(&swing_series(0.1, 0.03)), 0.1, max_relative = 1e-3);
        assert_relative_eq!(swing_overrun(&swing_series(0.0, 0.03)), 0.03, max_relative = 1e-3);
        // A flight on the plan overruns nothing.
        assert_relative_eq!(swing_overrun(&swing_series(0.0, 0.0)), 0.0, epsilon = 1e-12);
    }

    #[test]
    fn time_passing_counts_the_samples_and_their_share_of_time() {
        let samples: Vec<FlightSample> = (0..10)
            .map(|i| at_rest(f64::from(i) * 0.01, [0.0; 3], f64::from(i)))
            .collect();
        let (n, s) = time_passing(&samples, |s| s.speed_m_s >= 3.0 && s.speed_m_s <= 5.0);
        assert_eq!(n, 3);
        assert_relative_eq!(s, 0.03, epsilon = 1e-12);
        assert_eq!(time_passing(&samples, |_| false), (0, 0.0));
    }
}

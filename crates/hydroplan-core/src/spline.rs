//! The 4-3-…-3-4 joint spline of Sec. 3.1.1 and Appendix B, and its constant time scaling (3.6).

use crate::kinematics::Joints;

/// Position, velocity and acceleration of the three joints at one instant (rad, rad/s, rad/s²):
/// θ, θ̇, θ̈ of eq. (2.1).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointState {
    /// θ (rad).
    pub pos: Joints,
    /// θ̇ (rad/s).
    pub vel: Joints,
    /// θ̈ (rad/s²).
    pub acc: Joints,
}

/// One polynomial piece Θ(τ) = Σ c_i τ^i on 0 ≤ τ ≤ h, eqs. (3.1)/(3.2), (B.1)/(B.8).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    c: [f64; 6],
}

impl Piece {
    /// Θ, Θ', Θ'' at local time τ (Horner's rule).
    fn eval(&self, t: f64) -> (f64, f64, f64) {
        let c = &self.c;
        let p = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
        let (v, a) = self.rates(t);
        (p, v, a)
    }

    /// Θ', Θ'', Θ''' at local time τ (Horner's rule; Θ''' of the quartic and quintic pieces too).
    fn shape(&self, t: f64) -> (f64, f64, f64) {
        let c = &self.c;
        let (v, a) = self.rates(t);
        let j = 6.0 * c[3] + t * (24.0 * c[4] + t * 60.0 * c[5]);
        (v, a, j)
    }

    /// Θ', Θ'' at local time τ (Horner's rule).
    #[inline]
    fn rates(&self, t: f64) -> (f64, f64) {
        let c = &self.c;
        let v = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
        let a = 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
        (v, a)
    }
}

/// Knot velocities θ'_2 … θ'_{n-1} of one joint from acceleration continuity, eq. (B.14).
///
/// Rows are eqs. (B.12), (B.6) and (B.13) divided by 2·h_k·h_{k+1}, so the matrix is symmetric in
/// form and diagonally dominant; solved by the Thomas algorithm (O(n), one scratch allocation
/// beyond the result: the system is the thesis's own and tridiagonal, so a general solver buys
/// nothing).
///
/// Needs n ≥ 3 knots (fewer: no unknowns, an empty result) and one interval per pair.
pub fn knot_velocities(theta: &[f64], h: &[f64]) -> Vec<f64> {
    let n = theta.len();
    if n < 3 {
        return Vec::new();
    }
    let m = n - 2;
    // The three diagonals and the right-hand side in one allocation.
    let mut rows = vec![0.0; 4 * m];
    let (lower, rest) = rows.split_at_mut(m);
    let (diag, rest) = rest.split_at_mut(m);
    let (upper, rhs) = rest.split_at_mut(m);
    for i in 0..m {
        let k = i + 1; // knot index (0-based) of unknown i
        let (hl, hr) = (h[k - 1], h[k]);
        let (dl, dr) = (theta[k] - theta[k - 1], theta[k + 1] - theta[k]);
        let left_quartic = k == 1;
        let right_quartic = k == n - 2;
        let (dl_coef, rl) = if left_quartic { (3.0, 6.0) } else { (2.0, 3.0) };
        let (dr_coef, rr) = if right_quartic { (3.0, 6.0) } else { (2.0, 3.0) };
        diag[i] = dl_coef / hl + dr_coef / hr;
        lower[i] = if left_quartic { 0.0 } else { 1.0 / hl };
        upper[i] = if right_quartic { 0.0 } else { 1.0 / hr };
        rhs[i] = rl * dl / (hl * hl) + rr * dr / (hr * hr);
    }
    // Thomas algorithm: forward sweep, back substitution.
    for i in 1..m {
        let w = lower[i] / diag[i - 1];
        diag[i] -= w * upper[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    let mut v = vec![0.0; m];
    v[m - 1] = rhs[m - 1] / diag[m - 1];
    for i in (0..m - 1).rev() {
        v[i] = (rhs[i] - upper[i] * v[i + 1]) / diag[i];
    }
    v
}

/// The spline of one joint through its knots over intervals h_i: Sec. 3.1.1's 4-3-…-3-4 form,
/// Appendix B.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpline {
    pieces: Vec<Piece>,
}

impl JointSpline {
    /// Builds the 4-3-…-3-4 spline of eqs. (B.3), (B.9), (B.10) (n ≥ 3) or a rest-to-rest quintic
    /// (ours, n = 2) through `theta`.
    pub fn new(theta: &[f64], h: &[f64]) -> Self {
        assert_eq!(theta.len(), h.len() + 1, "one interval between each pair of knots");
        let n = theta.len();
        if n == 2 {
            // Rest-to-rest quintic: zero velocity and acceleration at both ends (ours, for n = 2).
            let (d, t) = (theta[1] - theta[0], h[0]);
            let c = [
                theta[0],
                0.0,
                0.0,
                10.0 * d / t.powi(3),
                -15.0 * d / t.powi(4),
                6.0 * d / t.powi(5),
            ];
            return Self {
                pieces: vec![Piece { c }],
            };
        }
        let inner = knot_velocities(theta, h);
        let vel = |k: usize| if k == 0 || k == n - 1 { 0.0 } else { inner[k - 1] };
        let mut pieces = Vec::with_capacity(n - 1);
        for s in 0..n - 1 {
            let (p0, p1, hs) = (theta[s], theta[s + 1], h[s]);
            let d = p1 - p0;
            let c = if s == 0 {
                // First segment, quartic with Θ'(0) = Θ''(0) = 0 (B.9).
                let v1 = vel(1);
                [
                    p0,
                    0.0,
                    0.0,
                    4.0 * d / hs.powi(3) - v1 / hs.powi(2),
                    -3.0 * d / hs.powi(4) + v1 / hs.powi(3),
                    0.0,
                ]
            } else if s == n - 2 {
                // Last segment, quartic with Θ'(h) = Θ''(h) = 0 (B.10).
                let v0 = vel(s);
                [
                    p0,
                    v0,
                    (6.0 * d - 3.0 * v0 * hs) / hs.powi(2),
                    (-8.0 * d + 3.0 * v0 * hs) / hs.powi(3),
                    (3.0 * d - v0 * hs) / hs.powi(4),
                    0.0,
                ]
            } else {
                // Intermediate cubic, eq. (B.3).
                let (v0, v1) = (vel(s), vel(s + 1));
                [
                    p0,
                    v0,
                    (3.0 * d / hs - 2.0 * v0 - v1) / hs,
                    (-2.0 * d / hs + v0 + v1) / hs.powi(2),
                    0.0,
                    0.0,
                ]
            };
            pieces.push(Piece { c });
        }
        Self { pieces }
    }

    /// Θ, Θ', Θ'' at local time τ of segment `seg`, eqs. (3.1)/(3.2).
    pub fn eval_segment(&self, seg: usize, tau: f64) -> (f64, f64, f64) {
        self.pieces[seg].eval(tau)
    }

    /// Θ', Θ'', Θ''' at local time τ of segment `seg`, eqs. (3.1)/(3.2) differentiated (that
    /// piece's polynomial, so one-sided at a knot).
    pub fn shape_segment(&self, seg: usize, tau: f64) -> (f64, f64, f64) {
        self.pieces[seg].shape(tau)
    }

    /// The coefficients c_0 … c_5 of segment `seg`'s polynomial Θ(τ) = Σ c_i τ^i, eqs. (3.1)/(3.2).
    pub fn coefficients(&self, seg: usize) -> [f64; 6] {
        self.pieces[seg].c
    }
}

/// Joint trajectory θ(t) of all three joints through the joint knots over the intervals h
/// (Sec. 3.1.1, App. B).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    knots: Vec<Joints>,
    intervals: Vec<f64>,
    starts: Vec<f64>,
    splines: [JointSpline; 3],
}

impl Trajectory {
    /// Builds the three joint splines sharing the intervals `h` (App. B, last paragraph).
    pub fn new(knots: &[Joints], h: &[f64]) -> Self {
        let column = |j: usize| knots.iter().map(|q| q[j]).collect::<Vec<_>>();
        let splines = [
            JointSpline::new(&column(0), h),
            JointSpline::new(&column(1), h),
            JointSpline::new(&column(2), h),
        ];
        let mut starts = Vec::with_capacity(h.len() + 1);
        let mut t = 0.0;
        starts.push(t);
        for hi in h {
            t += hi;
            starts.push(t);
        }
        Self {
            knots: knots.to_vec(),
            intervals: h.to_vec(),
            starts,
            splines,
        }
    }

    /// Total motion time T_f = Σ h_i.
    pub fn duration(&self) -> f64 {
        *self.starts.last().unwrap_or(&0.0)
    }

    /// The intervals h_i (s) of App. B (the simplex's variables, Sec. 3.3).
    pub fn intervals(&self) -> &[f64] {
        &self.intervals
    }

    /// The joint knots θ_1 … θ_n of App. B the trajectory passes through.
    pub fn knots(&self) -> &[Joints] {
        &self.knots
    }

    /// Time at which each knot is passed: 0, h_1, h_1 + h_2, …, T_f.
    pub fn knot_times(&self) -> &[f64] {
        &self.starts
    }

    /// Number of segments, n − 1 (App. B).
    pub fn segments(&self) -> usize {
        self.intervals.len()
    }

    /// State at local time τ of segment `seg`, eqs. (3.1)/(3.2) per joint.
    pub fn at_segment(&self, seg: usize, tau: f64) -> JointState {
        let mut s = JointState::default();
        for j in 0..3 {
            let (p, v, a) = self.splines[j].eval_segment(seg, tau);
            s.pos[j] = p;
            s.vel[j] = v;
            s.acc[j] = a;
        }
        s
    }

    /// θ̇, θ̈ and θ⃛ at local time τ of segment `seg`, eqs. (3.1)/(3.2) differentiated (at a knot,
    /// the jerk of the piece given: it jumps there).
    pub fn shape_at_segment(&self, seg: usize, tau: f64) -> [Joints; 3] {
        let mut d = [[0.0; 3]; 3];
        for j in 0..3 {
            let (v, a, k) = self.splines[j].shape_segment(seg, tau);
            d[0][j] = v;
            d[1][j] = a;
            d[2][j] = k;
        }
        d
    }

    /// Per joint, the coefficients c_0 … c_5 of segment `seg`'s polynomial Θ(τ) = Σ c_i τ^i,
    /// eqs. (3.1)/(3.2).
    pub fn coefficients(&self, seg: usize) -> [[f64; 6]; 3] {
        self.splines.each_ref().map(|s| s.coefficients(seg))
    }

    /// Segment index and local time of time t (clamped to [0, T_f]), the τ of eqs. (3.1)/(3.2).
    pub fn locate(&self, t: f64) -> (usize, f64) {
        let t = t.clamp(0.0, self.duration());
        let seg = match self.starts.binary_search_by(|s| s.total_cmp(&t)) {
            Ok(i) => i.min(self.segments() - 1),
            Err(i) => i.saturating_sub(1).min(self.segments() - 1),
        };
        (seg, t - self.starts[seg])
    }

    /// θ, θ̇, θ̈ at time t (clamped to the motion), eqs. (3.1)/(3.2) on its segment.
    pub fn at(&self, t: f64) -> JointState {
        let (seg, tau) = self.locate(t);
        self.at_segment(seg, tau)
    }

    /// The same path executed λ times slower: h_i → λ h_i, eq. (3.6) with c = 1/λ.
    pub fn scaled(&self, lambda: f64) -> Self {
        let h: Vec<f64> = self.intervals.iter().map(|h| h * lambda).collect();
        Self::new(&self.knots, &h)
    }

    /// Sample points (segment, local time) where Sec. 3.2.1's limits are checked (ours):
    /// `per_segment` evenly spaced per segment, plus T_f.
    /// Every knot time is included.
    pub fn sample_points(&self, per_segment: usize) -> Vec<(usize, f64)> {
        let per = per_segment.max(1);
        let mut out = Vec::with_capacity(self.segments() * per + 1);
        for (seg, h) in self.intervals.iter().enumerate() {
            for i in 0..per {
                out.push((seg, h * i as f64 / per as f64));
            }
        }
        let last = self.segments() - 1;
        out.push((last, self.intervals[last]));
        out
    }

    /// Absolute time of a sample point: its knot time plus τ of eqs. (3.1)/(3.2).
    pub fn time_of(&self, seg: usize, tau: f64) -> f64 {
        self.starts[seg] + tau
    }
}

/// The knot passed nearest to time `t` of a motion whose knots are passed at `knot_times`
/// ([`Trajectory::knot_times`]; 0 for none).
pub(crate) fn nearest_knot(knot_times: &[f64], t: f64) -> usize {
    knot_times
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - t).abs().total_cmp(&(b.1 - t).abs()))
        .map_or(0, |(k, _)| k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn table_4_2() -> Vec<Joints> {
        crate::reference::table_4_2()
    }

    fn check_continuity(knots: &[Joints], h: &[f64]) {
        let tr = Trajectory::new(knots, h);
        // Passes through every knot.
        for (k, q) in knots.iter().enumerate() {
            let s = tr.at(tr.knot_times()[k]);
            for j in 0..3 {
                assert_relative_eq!(s.pos[j], q[j], epsilon = 1e-9);
            }
        }
        // Rest at both ends.
        for t in [0.0, tr.duration()] {
            let s = tr.at(t);
            for j in 0..3 {
                assert!(s.vel[j].abs() < 1e-9 && s.acc[j].abs() < 1e-7, "end state {s:?}");
            }
        }
        // Position, velocity, acceleration continuous at every interior knot.
        for seg in 0..tr.segments() - 1 {
            let end = tr.at_segment(seg, h[seg]);
            let start = tr.at_segment(seg + 1, 0.0);
            for j in 0..3 {
                assert_relative_eq!(end.pos[j], start.pos[j], epsilon = 1e-9);
                assert_relative_eq!(end.vel[j], start.vel[j], epsilon = 1e-8);
                assert_relative_eq!(end.acc[j], start.acc[j], epsilon = 1e-7);
            }
        }
    }

    #[test]
    fn spline_is_c2_and_rests_at_both_ends_for_2_to_8_knots() {
        let all = table_4_2();
        let h_all = [1.44, 1.40, 2.23, 2.51, 2.70, 1.99, 1.43];
        for n in 2..=8 {
            check_continuity(&all[..n], &h_all[..n - 1]);
        }
    }

    #[test]
    fn shape_is_the_pieces_derivatives_and_its_jerk_the_rate_of_the_acceleration() {
        // 8 knots (quartic, cubics, quartic) and 2 knots (the quintic): θ', θ'' as `at_segment`
        // gives them, θ''' as a central difference of θ'' on the same piece.
        let all = table_4_2();
        let h_all = [1.44, 1.40, 2.23, 2.51, 2.70, 1.99, 1.43];
        for n in [2, 8] {
            let tr = Trajectory::new(&all[..n], &h_all[..n - 1]);
            for seg in 0..tr.segments() {
                for k in 0..=10 {
                    let tau = h_all[seg] * k as f64 / 10.0;
                    let [d1, d2, d3] = tr.shape_at_segment(seg, tau);
                    let st = tr.at_segment(seg, tau);
                    let e = 1e-5;
                    let (a, b) = (tr.at_segment(seg, tau - e).acc, tr.at_segment(seg, tau + e).acc);
                    for j in 0..3 {
                        assert_relative_eq!(d1[j], st.vel[j], epsilon = 1e-12);
                        assert_relative_eq!(d2[j], st.acc[j], epsilon = 1e-12);
                        assert_relative_eq!(d3[j], (b[j] - a[j]) / (2.0 * e), epsilon = 1e-6, max_relative = 1e-6);
                    }
                }
            }
        }
    }

    #[test]
    fn first_row_is_eq_b12_and_middle_rows_eq_b6() {
        // (2/h2 + 3/h1) θ'2 + θ'3 / h2 = 3/h2² (θ3 − θ2) + 6/h1² (θ2 − θ1), eq. (B.12), and
        // h_{k+1} θ'_k + 2(h_k + h_{k+1}) θ'_{k+1} + h_k θ'_{k+2} = 3/(h_k h_{k+1}) [...], eq. (B.6).
        let th = [0.1, 0.5, 0.2, 0.9, 1.3, 1.0];
        let h = [0.7, 1.1, 0.9, 1.6, 0.8];
        let v = knot_velocities(&th, &h);
        let vel = |k: usize| if k == 1 || k == 6 { 0.0 } else { v[k - 2] }; // 1-based like the thesis
        let theta = |k: usize| th[k - 1];
        let hh = |k: usize| h[k - 1];
        let lhs = (2.0 / hh(2) + 3.0 / hh(1)) * vel(2) + vel(3) / hh(2);
        let rhs = 3.0 / hh(2).powi(2) * (theta(3) - theta(2)) + 6.0 / hh(1).powi(2) * (theta(2) - theta(1));
        assert_relative_eq!(lhs, rhs, epsilon = 1e-12);
        for k in 2..=3 {
            let lhs = hh(k + 1) * vel(k) + 2.0 * (hh(k) + hh(k + 1)) * vel(k + 1) + hh(k) * vel(k + 2);
            let rhs = 3.0 / (hh(k) * hh(k + 1))
                * (hh(k).powi(2) * (theta(k + 2) - theta(k + 1)) + hh(k + 1).powi(2) * (theta(k + 1) - theta(k)));
            assert_relative_eq!(lhs, rhs, epsilon = 1e-12);
        }
        // Last row, eq. (B.13), with n = 6.
        let n = 6;
        let lhs = (2.0 / hh(n - 2) + 3.0 / hh(n - 1)) * vel(n - 1) + vel(n - 2) / hh(n - 2);
        let rhs = 3.0 / hh(n - 2).powi(2) * (theta(n - 1) - theta(n - 2))
            + 6.0 / hh(n - 1).powi(2) * (theta(n) - theta(n - 1));
        assert_relative_eq!(lhs, rhs, epsilon = 1e-12);
    }

    #[test]
    fn time_scaling_divides_velocity_by_lambda_and_acceleration_by_lambda_squared() {
        let k = table_4_2();
        let tr = Trajectory::new(&k, &[1.0, 0.9, 1.3, 1.5, 1.6, 1.2, 0.8]);
        let lam = 1.7;
        let sc = tr.scaled(lam);
        assert_relative_eq!(sc.duration(), lam * tr.duration(), epsilon = 1e-12);
        for t in [0.3, 2.0, 4.4, 7.9] {
            let (a, b) = (tr.at(t), sc.at(lam * t));
            for j in 0..3 {
                assert_relative_eq!(b.pos[j], a.pos[j], epsilon = 1e-9);
                assert_relative_eq!(b.vel[j], a.vel[j] / lam, epsilon = 1e-9);
                assert_relative_eq!(b.acc[j], a.acc[j] / (lam * lam), epsilon = 1e-9);
            }
        }
    }

    #[test]
    fn sample_points_include_every_knot_time() {
        let tr = Trajectory::new(&table_4_2(), &[1.0; 7]);
        let times: Vec<f64> = tr.sample_points(5).iter().map(|&(s, t)| tr.time_of(s, t)).collect();
        for kt in tr.knot_times() {
            assert!(times.iter().any(|t| (t - kt).abs() < 1e-12));
        }
        assert_eq!(times.len(), 36);
    }
}

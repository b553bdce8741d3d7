//! The feasible solution converter (Sec. 3.3): a candidate timing R′ (intervals h_i) made
//! feasible as R = λR′, λ the least scaling that keeps every sample within the pumps' flow, the
//! reliefs and (ours) the tip-over margin; its objective F(V) = Σ λ h_i is what the simplex
//! minimizes. Ours: the exact λ ([`LambdaMethod::Exact`]); the thesis's one-shot λ = 1 / min k
//! ([`LambdaMethod::OneShot`], Fig. 3.26).

use std::cell::RefCell;

use crate::dynamics::Chain;
use crate::error::Error;
use crate::kinematics::{JOINT_NAMES, Joints};
use crate::machine::Machine;
use crate::scaling::{self, ExactLambda, LambdaOptions, Prepared, PreparedSample};
use crate::simplex::Vertex;
use crate::spline::{JointState, Trajectory};
use crate::stability::{TipPrepared, TipSample};
use crate::topp::BoxLimits;

use super::LambdaMethod;

/// The three actuators, as errors name them.
pub(super) const ACTUATORS: [&str; 3] = ["swing motor", "boom cylinders", "stick cylinder"];

/// The feasible solution converter plus objective F(V) = Σ h_i (Sec. 3.3): R' → R = λR'.
#[derive(Clone, Copy)]
pub(super) struct Converter<'a> {
    pub(super) machine: &'a Machine,
    pub(super) chain: &'a Chain,
    pub(super) joints: &'a [Joints],
    pub(super) per_segment: usize,
    pub(super) method: LambdaMethod,
    pub(super) boxes: Option<BoxLimits>,
    pub(super) min_tip_margin: Option<f64>,
    /// Spool guesses per sample point and the sample that bound λ, carried between evaluations
    /// (`Prepared::exact_lambda_hinted`).
    pub(super) hints: &'a RefCell<scaling::LambdaHints>,
}

/// Why a candidate timing has no feasible scaling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Reject {
    /// The spline leaves a joint's range between knots: (sample time, joint, value).
    Limit(usize, usize, f64),
    /// Gravity alone needs more than relief: (sample, actuator, pressure, relief).
    Hold(usize, usize, f64, f64),
    /// Even at rest the tip margin is below the minimum: (sample, static margin, minimum).
    Tip(usize, f64, f64),
    /// No speed is feasible (numerical or non-positive intervals).
    Other,
    /// The timing is slower than the search's cutoff (its λ was not computed to the end).
    Slower,
}

impl Converter<'_> {
    /// λ for intervals h, or why none exists.
    pub(super) fn lambda(&self, h: &[f64]) -> std::result::Result<(f64, Trajectory), Reject> {
        self.lambda_within(h, f64::INFINITY)
    }

    /// [`Converter::lambda`] for a caller that only needs it when the motion time λ Σh is at
    /// most `max_time` (the simplex's cutoff): `Err(Reject::Slower)` as soon as the exact λ's
    /// search has proved it longer (by more than rounding).
    pub(super) fn lambda_within(&self, h: &[f64], max_time: f64) -> std::result::Result<(f64, Trajectory), Reject> {
        if h.iter().any(|v| !(*v > 0.0 && v.is_finite())) {
            return Err(Reject::Other);
        }
        let tr = Trajectory::new(self.joints, h);
        let pts = tr.sample_points(self.per_segment);
        if let Some(b) = self.boxes {
            let states: Vec<JointState> = pts.iter().map(|&(seg, tau)| tr.at_segment(seg, tau)).collect();
            self.check_limits(states.iter())?;
            let lam = b.exact_lambda(&states);
            return if lam > 0.0 && lam.is_finite() {
                Ok((lam, tr))
            } else {
                Err(Reject::Other)
            };
        }
        // Time = Σh / u: below this speed factor the motion is longer than `max_time`.
        let u_floor = h.iter().sum::<f64>() / (max_time * (1.0 + 1e-9));
        if self.method == LambdaMethod::Exact && max_time.is_finite() {
            return self.exact_lambda_lazily(tr, &pts, u_floor);
        }
        let prepared = Prepared::new(self.chain, &self.machine.hydraulics, &tr, &pts);
        self.check_limits(prepared.samples.iter().map(|s| &s.state))?;
        if let Some(v) = prepared.hold_violation(&self.machine.hydraulics) {
            return Err(Reject::Hold(v.sample, v.actuator, v.pressure, v.relief));
        }
        let u_tip = match self.min_tip_margin {
            Some(min) => self.tip_limit(
                TipPrepared::from_prepared(&self.machine.stability, &self.chain.gravity, &prepared),
                min,
            )?,
            None => f64::INFINITY,
        };
        let lam = match self.method {
            LambdaMethod::Exact => {
                let mut hints = self.hints.borrow_mut();
                let opts = LambdaOptions {
                    u_cap: u_tip,
                    u_floor,
                    hints: Some(&mut *hints),
                };
                match prepared.exact_lambda_with(&self.machine.hydraulics, opts) {
                    ExactLambda::Found(l) => Some(l),
                    ExactLambda::Above => return Err(Reject::Slower),
                    ExactLambda::Infeasible => None,
                }
            }
            LambdaMethod::OneShot => {
                Some(prepared.one_shot_lambda(&self.machine.hydraulics).max(1.0 / u_tip)).filter(|l| l.is_finite())
            }
        };
        lam.map(|l| (l, tr)).ok_or(Reject::Other)
    }

    /// The exact λ of [`Converter::lambda_within`] with a cutoff, each sample's dynamics run
    /// only when the search first looks at it ([`scaling::exact_lambda_search`]): a candidate proved
    /// slower than the cutoff after a few samples costs a few samples' dynamics. The same λ as
    /// the eager path with the same hints where one is found, and a rejection wherever the
    /// eager path would reject (holding and tip-over at rest are checked as each sample is
    /// prepared).
    fn exact_lambda_lazily(
        &self,
        tr: Trajectory,
        pts: &[(usize, f64)],
        u_floor: f64,
    ) -> std::result::Result<(f64, Trajectory), Reject> {
        let hyd = &self.machine.hydraulics;
        let states: Vec<JointState> = pts.iter().map(|&(seg, tau)| tr.at_segment(seg, tau)).collect();
        self.check_limits(states.iter())?;
        let jacobians: Vec<[f64; 2]> = states.iter().map(|s| scaling::cylinder_jacobians(hyd, s)).collect();
        let unit_need: Vec<f64> = states
            .iter()
            .zip(&jacobians)
            .map(|(s, j)| scaling::unit_flow_need(hyd, s, *j))
            .collect();
        let st = &self.machine.stability;
        let touch = |i: usize| {
            let (seg, tau) = pts[i];
            let s = PreparedSample::of_state(self.chain, seg, tau, states[i], jacobians[i]);
            if s.hold_violation(hyd).is_some() {
                return None;
            }
            // As the eager path's least speed limit over the samples (which passes a NaN by).
            let cap = match self.min_tip_margin {
                Some(min) => match TipSample::from_prepared(st, &self.chain.gravity, &s).speed_limit(st, min) {
                    Ok(u) if u.is_nan() => f64::INFINITY,
                    Ok(u) if u > 0.0 => u,
                    _ => return None,
                },
                None => f64::INFINITY,
            };
            Some((s, cap))
        };
        let mut hints = self.hints.borrow_mut();
        let opts = LambdaOptions {
            u_cap: f64::INFINITY,
            u_floor,
            hints: Some(&mut *hints),
        };
        match scaling::exact_lambda_search(hyd, &unit_need, touch, opts) {
            ExactLambda::Found(l) => Ok((l, tr)),
            ExactLambda::Above => Err(Reject::Slower),
            ExactLambda::Infeasible => Err(Reject::Other),
        }
    }

    /// The spline must stay within the joints' ranges between knots.
    fn check_limits<'s>(&self, states: impl Iterator<Item = &'s JointState>) -> std::result::Result<(), Reject> {
        for (i, s) in states.enumerate() {
            for j in 1..3 {
                if let Some(l) = self.machine.kinematics.limits[j] {
                    let tol = 1e-6;
                    if s.pos[j] < l.min - tol || s.pos[j] > l.max + tol {
                        return Err(Reject::Limit(i, j, s.pos[j]));
                    }
                }
            }
        }
        Ok(())
    }

    /// The largest speed factor u = 1/λ keeping the tip margin at every sample at or above the
    /// minimum, or why none does.
    fn tip_limit(&self, tip: TipPrepared, min: f64) -> std::result::Result<f64, Reject> {
        match tip.speed_limit(&self.machine.stability, min) {
            Ok(u) if u > 0.0 => Ok(u),
            Ok(_) => Err(Reject::Tip(0, min, min)),
            Err((i, m)) => Err(Reject::Tip(i, m, min)),
        }
    }

    /// The one-shot method's λ (reported as it is) kept at least as large as the tip-over
    /// constraint needs on this converter's grid.
    pub(super) fn one_shot_tip_lambda(&self, h: &[f64]) -> std::result::Result<f64, Reject> {
        let Some(min) = self.min_tip_margin else { return Ok(1.0) };
        let tr = Trajectory::new(self.joints, h);
        let u = self.tip_limit(
            TipPrepared::new(
                &self.machine.stability,
                self.chain,
                &tr,
                &tr.sample_points(self.per_segment),
            ),
            min,
        )?;
        Ok((1.0 / u).max(1.0))
    }

    /// The simplex's vertex for intervals h; +∞ when infeasible or proved longer than `cutoff`.
    pub(super) fn vertex(&self, h: &[f64], cutoff: f64) -> Vertex {
        match self.lambda_within(h, cutoff) {
            Ok((lam, _)) => {
                let point: Vec<f64> = h.iter().map(|v| v * lam).collect();
                Vertex {
                    value: point.iter().sum(),
                    point,
                }
            }
            Err(_) => Vertex {
                point: h.to_vec(),
                value: f64::INFINITY,
            },
        }
    }
}

/// Turns a rejected starting timing into the error the user reads, naming the nearest knot.
pub(super) fn reject_error(r: Reject, conv: &Converter, h: &[f64]) -> Error {
    let tr = Trajectory::new(conv.joints, h);
    let pts = tr.sample_points(conv.per_segment);
    let nearest_knot = |sample: usize| {
        let (seg, tau) = pts[sample.min(pts.len() - 1)];
        if tau > 0.5 * h[seg] { seg + 1 } else { seg }
    };
    match r {
        Reject::Limit(s, j, v) => {
            let l = conv.machine.kinematics.range(j);
            Error::JointLimit {
                knot: nearest_knot(s),
                joint: JOINT_NAMES[j],
                value: v.to_degrees(),
                min: l.min.to_degrees(),
                max: l.max.to_degrees(),
            }
        }
        Reject::Hold(s, a, p, relief) => Error::PayloadTooHeavy {
            knot: nearest_knot(s),
            actuator: ACTUATORS[a],
            pressure_mpa: p / 1e6,
            relief_mpa: relief / 1e6,
            reserve: conv.machine.hydraulics.reserve,
        },
        Reject::Tip(s, margin, min_margin) => Error::TipOver {
            knot: nearest_knot(s),
            margin,
            min_margin,
        },
        Reject::Other | Reject::Slower => Error::Infeasible {
            reason: "no speed satisfies the pump and relief limits at some instant".into(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::{PlanRequest, evaluate, v0_lower_bound, validate};
    use crate::preset::Preset;

    /// The converter of Example 1's path at `payload_kg`, on `per_segment` samples per segment.
    fn with_converter(payload_kg: f64, method: LambdaMethod, f: impl FnOnce(&Machine, &Converter, &[Joints])) {
        let m = Machine::bundled().unwrap();
        let p = Preset::open("example1_pick_and_place", None).unwrap();
        let joints = validate(&m, &PlanRequest::new(p.knots, payload_kg)).unwrap().joints;
        let chain = m.chain_with_payload(payload_kg);
        let hints = RefCell::new(scaling::LambdaHints::default());
        let conv = Converter {
            machine: &m,
            chain: &chain,
            joints: &joints,
            per_segment: 8,
            method,
            boxes: None,
            min_tip_margin: None,
            hints: &hints,
        };
        f(&m, &conv, &joints);
    }

    #[test]
    fn the_exact_lambda_makes_every_sample_feasible_and_no_smaller_one_does() {
        for payload_kg in [0.0, 5000.0] {
            with_converter(payload_kg, LambdaMethod::Exact, |m, conv, joints| {
                let h = v0_lower_bound(m, joints);
                let (lam, _) = conv.lambda(&h).unwrap();
                let at = |l: f64| {
                    let scaled: Vec<f64> = h.iter().map(|v| v * l).collect();
                    evaluate(m, &Trajectory::new(joints, &scaled), payload_kg, conv.per_segment)
                };
                let min_k =
                    |s: &[crate::planner::Sample]| s.iter().map(|s| s.hydraulics.k).fold(f64::INFINITY, f64::min);
                let feasible = at(lam);
                assert!(
                    min_k(&feasible) >= 1.0 - 1e-9,
                    "{payload_kg} kg: k = {}",
                    min_k(&feasible)
                );
                assert!(feasible.iter().all(|s| s.hydraulics.within_relief));
                // λ is the least: 1 % faster, some sample lacks flow.
                assert!(
                    min_k(&at(0.99 * lam)) < 1.0,
                    "{payload_kg} kg: λ = {lam} is not the least"
                );
            });
        }
    }

    #[test]
    fn the_objective_is_the_scaled_time_and_infeasible_intervals_are_infinite() {
        with_converter(0.0, LambdaMethod::Exact, |m, conv, joints| {
            let h = v0_lower_bound(m, joints);
            let (lam, _) = conv.lambda(&h).unwrap();
            let v = conv.vertex(&h, f64::INFINITY);
            // The vertex is the λ-scaled timing R = λR′ (the root finder's hints carried from the
            // first call may move λ in its last digits) and its value the motion time Σ λ h_i.
            assert_eq!(v.value, v.point.iter().sum::<f64>());
            for (p, x) in v.point.iter().zip(&h) {
                assert!((p / x - lam).abs() <= 1e-9 * lam, "{} vs {lam}", p / x);
            }
            let mut bad = h.clone();
            bad[0] = -1.0;
            assert_eq!(conv.vertex(&bad, f64::INFINITY).value, f64::INFINITY);
            assert_eq!(conv.lambda(&bad).err(), Some(Reject::Other));
        });
    }

    #[test]
    fn the_one_shot_lambda_is_never_below_the_exact_one() {
        // One over min k of the unscaled motion, k capped at 1: it slows where the exact λ may
        // also speed up, so it is never the smaller (Fig. 3.26).
        let exact = std::cell::Cell::new(0.0);
        with_converter(500.0, LambdaMethod::Exact, |m, conv, joints| {
            exact.set(conv.lambda(&v0_lower_bound(m, joints)).unwrap().0);
        });
        with_converter(500.0, LambdaMethod::OneShot, |m, conv, joints| {
            let one_shot = conv.lambda(&v0_lower_bound(m, joints)).unwrap().0;
            assert!(one_shot >= exact.get() * (1.0 - 1e-9), "{one_shot} < {}", exact.get());
        });
    }
}

//! Time scaling of a joint trajectory to the actuator limits (Sec. 3.2): the flow scaling
//! factors k1, k2, k(t), the thesis's one-shot time scaling factor λ = 1 / min k(t) (Fig. 3.26),
//! and — ours — the exact smallest λ for which the scaled motion is feasible at every sample.
//!
//! Why exact: pressures change when a motion is time-scaled (inertial torques go as 1/λ², flows
//! as 1/λ), so the one-shot λ computed at the unscaled motion does not make the scaled motion
//! exactly feasible; and it can only slow a motion down (k is capped at 1), never speed up one that
//! is slower than the pumps allow. Scaling h → λh turns θ̇ into θ'/λ and θ̈ into θ''/λ², so with
//! u = 1/λ the joint torque is exactly T(u) = u²·(M θ'' + C(θ, θ')) + G(θ): both parts are computed
//! once per sample and the search over u never re-runs the dynamics.

use crate::dynamics::{Chain, Wrench};
use crate::hydraulics::{CircuitDemand, Hydraulics, OverRelief};
use crate::kinematics::Joints;
use crate::numeric::brent_value;
use crate::spline::{JointState, Trajectory};

/// Everything about one sample of a trajectory that does not depend on the time scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedSample {
    /// Segment index.
    pub seg: usize,
    /// Local time in the segment, at unit scale (s).
    pub tau: f64,
    /// θ, θ', θ'' at unit scale.
    pub state: JointState,
    /// Inertial + Coriolis torques M θ'' + C(θ, θ') at unit scale (N m), eq. (2.1).
    pub t_dyn: Joints,
    /// Gravity torques G(θ) (N m), eq. (2.1).
    pub t_grav: Joints,
    /// J(θ) of the boom and stick cylinders, eq. (2.8).
    pub jacobians: [f64; 2],
    /// Wrench of the moving chain on the base, inertial part at unit scale and weights
    /// (`stability.rs`): u² · `base_dyn` + `base_stat`.
    pub base_dyn: Wrench,
    /// Weights' part of that wrench.
    pub base_stat: Wrench,
}

/// A trajectory's samples prepared for evaluating any time scale quickly.
#[derive(Debug, Clone, PartialEq)]
pub struct Prepared {
    /// The samples, in time order.
    pub samples: Vec<PreparedSample>,
}

/// Joint velocities and accelerations at speed factor u = 1/λ: θ̇ = u θ', θ̈ = u² θ'' (3.3, 3.4 with r = ut).
pub fn scaled_state(s: &JointState, u: f64) -> JointState {
    JointState {
        pos: s.pos,
        vel: s.vel.map(|v| v * u),
        acc: s.acc.map(|a| a * u * u),
    }
}

impl PreparedSample {
    /// Joint torques at speed factor u: u² (M θ'' + C) + G.
    #[inline]
    pub fn torque(&self, u: f64) -> Joints {
        std::array::from_fn(|j| u * u * self.t_dyn[j] + self.t_grav[j])
    }

    /// Sample `(seg, tau)` of `traj`: its state and one run of the dynamics.
    pub fn new(chain: &Chain, hyd: &Hydraulics, traj: &Trajectory, seg: usize, tau: f64) -> Self {
        let state = traj.at_segment(seg, tau);
        Self::of_state(chain, seg, tau, state, cylinder_jacobians(hyd, &state))
    }

    /// [`PreparedSample::new`] from the state and the cylinder Jacobians already evaluated there.
    pub fn of_state(chain: &Chain, seg: usize, tau: f64, state: JointState, jacobians: [f64; 2]) -> Self {
        let ((t_dyn, t_grav), (base_dyn, base_stat)) = chain.split_with_base(&state.pos, &state.vel, &state.acc);
        Self {
            seg,
            tau,
            state,
            t_dyn,
            t_grav,
            jacobians,
            base_dyn,
            base_stat,
        }
    }

    /// The first actuator whose holding pressure under gravity alone is above its relief
    /// ([`Hydraulics::hold_violation`] at rest, u = 0).
    pub fn hold_violation(&self, hyd: &Hydraulics) -> Option<OverRelief> {
        hyd.hold_violation(&self.demand(hyd, 0.0))
    }

    /// What the three actuators ask of the circuit at speed factor u (eqs. 2.3, 2.7, 2.18–2.25).
    #[inline]
    pub fn demand(&self, hyd: &Hydraulics, u: f64) -> CircuitDemand {
        let t = self.torque(u);
        let qd = self.state.vel.map(|v| v * u);
        hyd.demands_with_jacobians(self.jacobians, &qd, &t)
    }
}

/// An actuator that cannot even hold its load somewhere on the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldViolation {
    /// Index of the sample.
    pub sample: usize,
    /// 0 swing, 1 boom, 2 stick.
    pub actuator: usize,
    /// Holding pressure needed (Pa).
    pub pressure: f64,
    /// Relief setting (Pa).
    pub relief: f64,
}

/// J(θ) of the boom and stick cylinders at state `s`, eq. (2.8).
#[inline]
pub fn cylinder_jacobians(hyd: &Hydraulics, s: &JointState) -> [f64; 2] {
    [hyd.boom.jacobian(s.pos[1]), hyd.stick.jacobian(s.pos[2])]
}

/// The flow each pump must deliver at sample state `s` at unit speed, Q_need(1) of
/// [`Hydraulics::flow_needed_circuit`]: flows need no torques, so no dynamics either.
#[inline]
pub fn unit_flow_need(hyd: &Hydraulics, s: &JointState, jacobians: [f64; 2]) -> f64 {
    let q_in = [
        hyd.swing.inflow(s.vel[0]),
        hyd.boom.inflow_with_jacobian(jacobians[0], s.vel[1]),
        hyd.stick.inflow_with_jacobian(jacobians[1], s.vel[2]),
    ];
    hyd.flow_needed_circuit(&q_in.map(|q_in| crate::actuator::Demand {
        q_in,
        ..Default::default()
    }))
}

impl Prepared {
    /// Samples `traj` at the given points and runs the dynamics once per sample.
    pub fn new(chain: &Chain, hyd: &Hydraulics, traj: &Trajectory, points: &[(usize, f64)]) -> Self {
        Self {
            samples: points
                .iter()
                .map(|&(seg, tau)| PreparedSample::new(chain, hyd, traj, seg, tau))
                .collect(),
        }
    }

    /// The first sample at which gravity alone needs more than the relief pressure to hold the
    /// load (no time scaling can help there): the payload is too heavy for this path.
    pub fn hold_violation(&self, hyd: &Hydraulics) -> Option<HoldViolation> {
        self.samples.iter().enumerate().find_map(|(i, s)| {
            s.hold_violation(hyd).map(|v| HoldViolation {
                sample: i,
                actuator: v.actuator,
                pressure: v.pressure,
                relief: v.relief,
            })
        })
    }

    /// The thesis's one-shot factor (Fig. 3.26): c = min over t of k(t) at the unscaled motion,
    /// k capped at 1, and λ = 1/c.
    pub fn one_shot_lambda(&self, hyd: &Hydraulics) -> f64 {
        let c = self
            .samples
            .iter()
            .map(|s| hyd.k_factor(&s.demand(hyd, 1.0)))
            .fold(1.0f64, f64::min);
        if c > 0.0 { 1.0 / c } else { f64::INFINITY }
    }

    /// Ours: the smallest λ for which the motion scaled by λ is feasible at every sample
    /// (k = 1 and all pressures within relief), with the limit binding at at least one sample:
    /// [`exact_lambda_search`] over these samples, all prepared.
    ///
    /// λ < 1 speeds up a candidate slower than the pumps allow. Per sample the largest feasible
    /// speed u_s is a root of the feasibility margin; u* = min_s u_s is found by checking each
    /// sample at the current best u (most flow-hungry first) and root-finding only where it fails,
    /// then verified at every sample.
    pub fn exact_lambda_with(&self, hyd: &Hydraulics, opts: LambdaOptions<'_>) -> ExactLambda {
        exact_lambda_search(
            hyd,
            &self.unit_needs(hyd),
            |i| Some((self.samples[i], f64::INFINITY)),
            opts,
        )
    }

    /// Each sample's Q_need at unit speed ([`unit_flow_need`]), as [`exact_lambda_search`] takes them.
    pub fn unit_needs(&self, hyd: &Hydraulics) -> Vec<f64> {
        self.samples
            .iter()
            .map(|s| unit_flow_need(hyd, &s.state, s.jacobians))
            .collect()
    }
}

/// What one exact λ's search leaves for the next on the same sample points
/// ([`LambdaOptions::hints`]): each sample's last solved spool displacements (swing,
/// boom, stick), the guesses of its bound and the starts of its solves, and the sample whose
/// limit set λ. Hints change how much work a search costs, and its λ within the root finder's
/// tolerance (so a λ at a caller's floor may come out on either side of it); the λ returned is
/// always verified feasible at every sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LambdaHints {
    spools: Vec<[f64; 3]>,
    binding: Option<usize>,
}

/// How the exact λ's search is run ([`exact_lambda_search`], [`Prepared::exact_lambda_with`]).
#[derive(Debug)]
pub struct LambdaOptions<'h> {
    /// The speed factor is also held at or below this, a bound another constraint gives in
    /// closed form (the tip-over margin, `stability.rs`): λ ≥ 1/`u_cap`. ∞ for none.
    pub u_cap: f64,
    /// Only a λ of at most 1/`u_floor` is wanted: the speed factor u the search holds only ever
    /// falls, so once it is below `u_floor` the answer is [`ExactLambda::Above`] and the search
    /// stops there. 0 for none.
    pub u_floor: f64,
    /// Hints carried from one search to the next on the same sample points (a search evaluating
    /// nearby timings keeps one); `None` for a fresh search. The same λ to the root finder's
    /// tolerance, found faster: the sample that bound λ last time is looked at first, a sample
    /// is first checked with [`Hydraulics::margin_bound`] from its last solved spools (or a
    /// neighbour's) and only solved where that bound does not prove it feasible with room to
    /// spare, and the solves start from those spools. Wrong-length hints are reset.
    pub hints: Option<&'h mut LambdaHints>,
}

impl Default for LambdaOptions<'_> {
    /// No cap, no cutoff, a fresh search.
    fn default() -> Self {
        Self {
            u_cap: f64::INFINITY,
            u_floor: 0.0,
            hints: None,
        }
    }
}

/// Most passes over the samples of one exact λ's search before it gives up.
const PASSES: usize = 8;

/// Most halvings of the speed factor in search of a feasible lower end of a sample's root.
const HALVINGS: usize = 60;

/// The exact λ's search over samples handed over by `touch` the first time it looks at each:
/// `touch(i)` gives sample i and a speed factor it must stay at or below (another constraint's
/// closed-form cap, ∞ for none), or `None` when the sample is infeasible at any speed.
/// `unit_need[i]` is sample i's Q_need at unit speed ([`unit_flow_need`]), which orders and
/// starts the search without any dynamics.
///
/// So a caller may run each sample's dynamics only when it is first looked at: a search stopped
/// at `opts.u_floor` leaves the rest alone. With every cap ∞ and `opts.u_cap` the least of them,
/// the samples are looked at in the same order and the numbers are those of the eager search
/// ([`Prepared::exact_lambda_with`]); when a cap found on the way is below the starting speed the
/// search is run again from there (with every sample then known), as the eager search would have
/// started.
pub fn exact_lambda_search(
    hyd: &Hydraulics,
    unit_need: &[f64],
    mut touch: impl FnMut(usize) -> Option<(PreparedSample, f64)>,
    opts: LambdaOptions<'_>,
) -> ExactLambda {
    let LambdaOptions { u_cap, u_floor, hints } = opts;
    let mut fresh = LambdaHints::default();
    let hints = hints.unwrap_or(&mut fresh);
    let n = unit_need.len();
    if hints.spools.len() != n {
        hints.spools.clear();
        hints.spools.resize(n, [f64::NAN; 3]);
        hints.binding = None;
    }
    let q_max = hyd.pump.max_flow();
    // Flows are linear in u, so Q_need(u) = u · Q_need(1) ≤ Q_max bounds u from above.
    let u_flow = unit_need
        .iter()
        .filter(|q| **q > 0.0)
        .map(|q| q_max / q)
        .fold(f64::INFINITY, f64::min);
    if !u_flow.is_finite() {
        return ExactLambda::Infeasible; // nothing moves
    }
    // Most flow-hungry first, but the sample that bound λ last time before all: a nearby timing's
    // λ is most likely bound there too, so one root puts u on its final value (or, for a slower
    // candidate, below the floor) and every other sample is then only checked.
    let mut need = flow_order(unit_need);
    // The flow bound u_flow is the most flow-hungry sample's.
    let hungriest = need[0];
    if let Some(pos) = hints.binding.and_then(|b| need.iter().position(|&i| i == b)) {
        need[..=pos].rotate_right(1);
    }
    let LambdaHints { spools, binding } = hints;
    let mut samples: Vec<Option<PreparedSample>> = vec![None; n];
    // The least cap of the samples looked at, and whose it is: the start of a second search
    // where it is below the first's.
    let (mut least_cap, mut least_cap_at) = (f64::INFINITY, None);
    let spools = std::cell::RefCell::new(spools);
    // The exact margin, keeping the spools it solved as the sample's next guess.
    let margin = |i: usize, s: &PreparedSample, u: f64| {
        let guess = spools.borrow()[i];
        let m = hyd.solve_margin(&s.demand(hyd, u), Some(&guess));
        spools.borrow_mut()[i] = m.spools;
        m.value
    };
    // Whether sample i is feasible at u (`None`), else its margin there: proved by the bound
    // where it can be (a margin below −1e-9, far beyond the solves' rounding), else solved.
    let check = |i: usize, s: &PreparedSample, u: f64| -> Option<f64> {
        let d = s.demand(hyd, u);
        let guess = {
            let h = spools.borrow();
            let known = |j: usize| h.get(j).copied().filter(|s| s.iter().all(|x| x.is_finite()));
            known(i)
                .or_else(|| i.checked_sub(1).and_then(known))
                .or_else(|| known(i + 1))
        };
        if guess.is_some_and(|g| hyd.margin_bound(&d, &g) < -1e-9) {
            return None;
        }
        let m = hyd.solve_margin(&d, guess.as_ref());
        spools.borrow_mut()[i] = m.spools;
        if m.value <= 0.0 { None } else { Some(m.value) }
    };
    // Lowering u never breaks the cap's constraint, so the search below may start under it.
    let mut start = u_flow.min(u_cap);
    // Whose limit the start is: the flow bound's sample, a cap's, or unknown (the caller's cap).
    let mut start_by = if u_flow <= u_cap { Some(hungriest) } else { None };
    for _search in 0..2 {
        let mut u = start;
        // The sample whose limit (the start's, a root or a cap) last lowered u.
        let mut bound_by = start_by;
        if u < u_floor {
            return ExactLambda::Above;
        }
        // The speed at which each sample was last found feasible: a pass re-checks only samples
        // verified at another speed, so nothing is assumed about how the margin varies with u.
        let mut verified = vec![f64::NAN; n];
        let mut found = None;
        for _pass in 0..PASSES {
            let mut changed = false;
            for &i in &need {
                if verified[i] == u {
                    continue;
                }
                if samples[i].is_none() {
                    let Some((s, cap)) = touch(i) else {
                        return ExactLambda::Infeasible;
                    };
                    samples[i] = Some(s);
                    if cap < least_cap {
                        (least_cap, least_cap_at) = (cap, Some(i));
                    }
                    if cap < u {
                        u = cap;
                        bound_by = Some(i);
                        if u < u_floor {
                            return ExactLambda::Above;
                        }
                        changed = true;
                    }
                }
                let Some(s) = samples[i].as_ref() else {
                    return ExactLambda::Infeasible;
                };
                let Some(m_u) = check(i, s, u) else {
                    verified[i] = u;
                    continue;
                };
                // Find a feasible lower end, then the root between.
                let mut lo = u * 0.5;
                let mut m_lo = margin(i, s, lo);
                let mut tries = 0;
                while m_lo > 0.0 {
                    lo *= 0.5;
                    m_lo = margin(i, s, lo);
                    tries += 1;
                    if tries > HALVINGS {
                        tracing::debug!(
                            sample = i,
                            u,
                            "exact λ: no feasible speed after {HALVINGS} halvings, giving up as infeasible"
                        );
                        return ExactLambda::Infeasible;
                    }
                }
                // The largest feasible speed the root finder met: the root itself, or where it
                // ends on the infeasible side, its bracket's other end (within its tolerance).
                let mut feasible = lo;
                let (root, m_root) = brent_value(
                    lo,
                    m_lo,
                    u,
                    m_u,
                    |x| {
                        let m = margin(i, s, x);
                        if m <= 0.0 && x > feasible && x <= u {
                            feasible = x;
                        }
                        m
                    },
                    1e-10 * u,
                    0.0,
                )
                .unwrap_or_else(|| {
                    tracing::debug!(
                        sample = i,
                        lo,
                        u,
                        "exact λ: sample's root not bracketed, taking the feasible end"
                    );
                    (lo, m_lo)
                });
                u = if m_root <= 0.0 && root <= u { root } else { feasible };
                bound_by = Some(i);
                if u < u_floor {
                    return ExactLambda::Above;
                }
                verified[i] = u;
                changed = true;
            }
            if !changed {
                found = Some(u);
                break;
            }
        }
        // A cap met on the way that is below where this search started: the search from there.
        let from = u_flow.min(u_cap).min(least_cap);
        match found {
            _ if from < start => {
                start = from;
                start_by = if from == least_cap { least_cap_at } else { start_by };
            }
            Some(u) => {
                *binding = bound_by;
                return ExactLambda::Found(1.0 / u);
            }
            None => {
                tracing::debug!("exact λ: not settled in {PASSES} passes, giving up as infeasible");
                return ExactLambda::Infeasible;
            }
        }
    }
    tracing::debug!("exact λ: a cap met on the second search too, giving up as infeasible");
    ExactLambda::Infeasible
}

/// Sample indices, most flow-hungry first (ties in sample order): the order the exact λ's
/// search looks at them. Sorted as integers, each need's IEEE total-order key above its index,
/// which orders as `f64::total_cmp` does at a fraction of the cost of comparing pairs.
fn flow_order(unit_need: &[f64]) -> Vec<usize> {
    let key = |(i, q): (usize, &f64)| {
        let b = q.to_bits();
        // total_cmp's order as unsigned integers: negative values flipped whole, positive ones
        // above them; then descending, so the key is inverted.
        let ordered = if b >> 63 == 1 { !b } else { b | (1 << 63) };
        (u128::from(!ordered) << 64) | i as u128
    };
    let mut keys: Vec<u128> = unit_need.iter().enumerate().map(key).collect();
    keys.sort_unstable();
    keys.into_iter().map(|k| k as u64 as usize).collect()
}

/// What [`exact_lambda_search`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExactLambda {
    /// The exact λ.
    Found(f64),
    /// λ is above the caller's bound 1/`u_floor` (not computed further).
    Above,
    /// Some sample is infeasible at any speed, or the search gave up (it makes a bounded number
    /// of passes over the samples).
    Infeasible,
}

impl ExactLambda {
    /// The λ, where one was found.
    pub fn found(self) -> Option<f64> {
        match self {
            ExactLambda::Found(l) => Some(l),
            ExactLambda::Above | ExactLambda::Infeasible => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::machine::Machine;

    fn table_4_2() -> Vec<Joints> {
        crate::reference::table_4_2()
    }

    proptest::proptest! {
        /// The integer-key order is `total_cmp`'s, descending, ties in index order: signed
        /// zeros, negatives, repeats, infinities and NaNs of either sign included.
        #[test]
        fn flow_order_is_the_total_order_descending(v in proptest::collection::vec(proptest::prop_oneof![-3.0f64..3.0, proptest::strategy::Just(0.0), proptest::strategy::Just(-0.0), proptest::strategy::Just(1.5), proptest::strategy::Just(f64::INFINITY), proptest::strategy::Just(f64::NEG_INFINITY), proptest::strategy::Just(f64::NAN), proptest::strategy::Just(-f64::NAN)], 0..80)) {
            let mut expected: Vec<usize> = (0..v.len()).collect();
            expected.sort_by(|&a, &b| v[b].total_cmp(&v[a]).then(a.cmp(&b)));
            proptest::prop_assert_eq!(flow_order(&v), expected);
        }
    }

    #[test]
    fn exact_lambda_is_feasible_everywhere_and_binding_somewhere() {
        let m = Machine::bundled().unwrap();
        let hyd = &m.hydraulics;
        for payload in [0.0, 500.0, 5000.0] {
            let chain = m.chain_with_payload(payload);
            let tr = Trajectory::new(&table_4_2(), &crate::reference::V0_LOWER_BOUND_S);
            let pts = tr.sample_points(12);
            let lam = Prepared::new(&chain, hyd, &tr, &pts)
                .exact_lambda_with(hyd, LambdaOptions::default())
                .found()
                .unwrap();
            // Re-sample the scaled trajectory from scratch: feasible everywhere, binding once.
            let scaled = tr.scaled(lam);
            let p = Prepared::new(&chain, hyd, &scaled, &scaled.sample_points(12));
            let worst = p
                .samples
                .iter()
                .map(|s| hyd.solve_margin(&s.demand(hyd, 1.0), None).value)
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(worst <= 1e-9, "payload {payload}: worst margin {worst}");
            assert!(
                worst > -1e-6,
                "payload {payload}: limit never binds (worst margin {worst})"
            );
            // The scaled-by-λ motion is exactly as fast as allowed: 0.1 % faster is infeasible.
            let faster = tr.scaled(lam * 0.999);
            let pf = Prepared::new(&chain, hyd, &faster, &faster.sample_points(12));
            assert!(
                pf.samples
                    .iter()
                    .any(|s| hyd.solve_margin(&s.demand(hyd, 1.0), None).value > 0.0)
            );
        }
    }

    #[test]
    fn lazily_prepared_samples_give_the_eager_lambda_to_the_bit() {
        // Samples handed over one at a time with per-sample speed caps (as the tip-over limit
        // gives them): the λ of the eager search capped at their least, also when that cap is
        // met only late in the search; with a floor, `Above` exactly when λ is above it.
        let m = Machine::bundled().unwrap();
        let hyd = &m.hydraulics;
        for payload in [0.0, 2000.0] {
            let chain = m.chain_with_payload(payload);
            let tr = Trajectory::new(&table_4_2(), &crate::reference::V0_LOWER_BOUND_S);
            let p = Prepared::new(&chain, hyd, &tr, &tr.sample_points(8));
            let n = p.samples.len();
            let need = p.unit_needs(hyd);
            let free = p.exact_lambda_with(hyd, LambdaOptions::default()).found().unwrap();
            for (capped, factor) in [(None, 1.0), (Some(n - 3), 0.7), (Some(5), 0.95), (Some(n / 2), 1.5)] {
                let cap_of = |i: usize| {
                    if Some(i) == capped {
                        factor / free
                    } else {
                        f64::INFINITY
                    }
                };
                let u_cap = (0..n).map(cap_of).fold(f64::INFINITY, f64::min);
                let eager = p
                    .exact_lambda_with(
                        hyd,
                        LambdaOptions {
                            u_cap,
                            ..LambdaOptions::default()
                        },
                    )
                    .found()
                    .unwrap();
                let lazy = exact_lambda_search(
                    hyd,
                    &need,
                    |i| Some((p.samples[i], cap_of(i))),
                    LambdaOptions::default(),
                );
                assert_eq!(lazy, ExactLambda::Found(eager), "payload {payload}, cap at {capped:?}");
                for floor in [0.99, 1.01] {
                    let u_floor = floor / eager;
                    let r = exact_lambda_search(
                        hyd,
                        &need,
                        |i| Some((p.samples[i], cap_of(i))),
                        LambdaOptions {
                            u_floor,
                            ..LambdaOptions::default()
                        },
                    );
                    assert_eq!(
                        r,
                        if floor > 1.0 {
                            ExactLambda::Above
                        } else {
                            ExactLambda::Found(eager)
                        }
                    );
                }
            }
            // A sample infeasible at any speed makes the whole search so.
            assert_eq!(
                exact_lambda_search(
                    hyd,
                    &need,
                    |i| (i != 7).then(|| (p.samples[i], f64::INFINITY)),
                    LambdaOptions::default()
                ),
                ExactLambda::Infeasible
            );
        }
    }

    #[test]
    fn carried_hints_change_the_work_not_the_lambda() {
        // A search's sequence of nearby timings, one set of hints carried through: each λ is the
        // fresh search's to the root finder's tolerance, every sample is feasible at it, and
        // the sample recorded as binding is on its limit there.
        let m = Machine::bundled().unwrap();
        let hyd = &m.hydraulics;
        for payload in [0.0, 500.0, 5000.0] {
            let chain = m.chain_with_payload(payload);
            let mut hints = LambdaHints::default();
            for step in 0..12 {
                let wobble = |k: usize| 1.0 + 0.04 * ((step * 7 + k * 3) as f64).sin();
                let h: Vec<f64> = crate::reference::V0_LOWER_BOUND_S
                    .iter()
                    .enumerate()
                    .map(|(k, h)| h * wobble(k))
                    .collect();
                let tr = Trajectory::new(&table_4_2(), &h);
                let p = Prepared::new(&chain, hyd, &tr, &tr.sample_points(8));
                let fresh = p.exact_lambda_with(hyd, LambdaOptions::default()).found().unwrap();
                let carried = p
                    .exact_lambda_with(
                        hyd,
                        LambdaOptions {
                            hints: Some(&mut hints),
                            ..LambdaOptions::default()
                        },
                    )
                    .found()
                    .unwrap();
                assert!(
                    (carried / fresh - 1.0).abs() <= 1e-9,
                    "payload {payload}, step {step}: {carried} vs {fresh}"
                );
                let u = 1.0 / carried;
                let margins: Vec<f64> = p
                    .samples
                    .iter()
                    .map(|s| hyd.solve_margin(&s.demand(hyd, u), None).value)
                    .collect();
                // u = 1 / λ is the root's speed to an ulp, and a margin that is a pressure ratio
                // less 1 is exact to a few ulps of 1: feasible to that rounding.
                assert!(
                    margins.iter().all(|m| *m <= 4.0 * f64::EPSILON),
                    "payload {payload}, step {step}: infeasible at the carried λ: {:?}",
                    margins
                        .iter()
                        .enumerate()
                        .filter(|(_, m)| **m > 0.0)
                        .collect::<Vec<_>>()
                );
                let b = hints.binding.expect("a limit binds somewhere");
                assert!(
                    margins[b] > -1e-6,
                    "payload {payload}, step {step}: sample {b} is not on its limit ({})",
                    margins[b]
                );
            }
        }
    }

    #[test]
    fn the_binding_hint_names_the_limit_that_set_lambda() {
        // A closed-form cap on one sample (as the tip-over limit gives) set below the pumps' λ:
        // the hint names that sample, fresh or after an uncapped search left another there, and
        // the next search starts there and finds the same λ. Without the cap it names a sample
        // on its circuit limit.
        let m = Machine::bundled().unwrap();
        let hyd = &m.hydraulics;
        let chain = m.chain_with_payload(500.0);
        let tr = Trajectory::new(&table_4_2(), &crate::reference::V0_LOWER_BOUND_S);
        let p = Prepared::new(&chain, hyd, &tr, &tr.sample_points(8));
        let need = p.unit_needs(hyd);
        let free = p.exact_lambda_with(hyd, LambdaOptions::default()).found().unwrap();
        let mut hints = LambdaHints::default();
        assert_eq!(
            exact_lambda_search(
                hyd,
                &need,
                |i| Some((p.samples[i], f64::INFINITY)),
                LambdaOptions {
                    hints: Some(&mut hints),
                    ..LambdaOptions::default()
                }
            ),
            ExactLambda::Found(free)
        );
        let b = hints.binding.expect("the pumps bind somewhere");
        assert!(
            hyd.solve_margin(&p.samples[b].demand(hyd, 1.0 / free), None).value > -1e-6,
            "sample {b} is not on its limit"
        );
        let capped = (b + p.samples.len() / 2) % p.samples.len();
        let cap_of = |i: usize| if i == capped { 0.8 / free } else { f64::INFINITY };
        for mut h in [LambdaHints::default(), hints.clone()] {
            for _ in 0..2 {
                let r = exact_lambda_search(
                    hyd,
                    &need,
                    |i| Some((p.samples[i], cap_of(i))),
                    LambdaOptions {
                        hints: Some(&mut h),
                        ..LambdaOptions::default()
                    },
                );
                let ExactLambda::Found(l) = r else { panic!("{r:?}") };
                assert!(
                    (l * 0.8 / free - 1.0).abs() <= 1e-12,
                    "λ {l} against the cap's {}",
                    free / 0.8
                );
                assert_eq!(h.binding, Some(capped));
            }
        }
    }

    #[test]
    fn exact_lambda_speeds_up_a_slow_candidate() {
        let m = Machine::bundled().unwrap();
        let chain = m.chain_with_payload(0.0);
        let tr = Trajectory::new(&table_4_2(), &[10.0; 7]);
        let lam = Prepared::new(&chain, &m.hydraulics, &tr, &tr.sample_points(12))
            .exact_lambda_with(&m.hydraulics, LambdaOptions::default())
            .found()
            .unwrap();
        assert!(lam < 1.0, "a 70 s motion must be sped up, got λ = {lam}");
        // The one-shot λ of the thesis never speeds up (k is capped at 1).
        let one = Prepared::new(&chain, &m.hydraulics, &tr, &tr.sample_points(12)).one_shot_lambda(&m.hydraulics);
        assert_eq!(one, 1.0);
    }

    #[test]
    fn heavier_payload_needs_a_larger_lambda() {
        let m = Machine::bundled().unwrap();
        let tr = Trajectory::new(&table_4_2(), &[1.0; 7]);
        let lam = |kg: f64| {
            Prepared::new(&m.chain_with_payload(kg), &m.hydraulics, &tr, &tr.sample_points(12))
                .exact_lambda_with(&m.hydraulics, LambdaOptions::default())
                .found()
                .unwrap()
        };
        // Where only the flow limit binds a light payload changes nothing; heavier never helps.
        let (a, b, c) = (lam(0.0), lam(2000.0), lam(5000.0));
        assert!(a <= b && b <= c && a < c, "λ(0) = {a}, λ(2000) = {b}, λ(5000) = {c}");
    }
}

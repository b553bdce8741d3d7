//! The dynamic model's right-hand side (ours): the linkage dynamics of eq. (2.1) driven by the
//! chamber pressures of eq. (2.11), the valves' orifices of eq. (2.10) at the simulated spools
//! (each spool behind the first-order input stage τ ẋ_s + x_s = K u closing Sec. 3.2.1), the
//! open centres of Fig. 3.1 (and the cross-overs where enabled), the pumps' regulator as a
//! first-order lag on the pump curve (3.23), relief, load-check and make-up valves; and the
//! energy each element turns into heat, as quadrature states.

use nalgebra::{Matrix3, Vector3};

use super::orifice::{checked_orifice, orifice, relief};
use crate::dynamics::Chain;
use crate::hydraulics::Hydraulics;
use crate::kinematics::Joints;
use crate::spline::JointState;

/// Where each quantity sits in the state vector.
pub(super) mod ix {
    /// Joint angles θ (rad), 3.
    pub const THETA: usize = 0;
    /// Joint velocities θ̇ (rad/s), 3.
    pub const OMEGA: usize = 3;
    /// Main spools, signed (−1 … 1; positive moves the joint towards larger θ), 3.
    pub const SPOOL: usize = 6;
    /// Cross-over spools (0 … 1): boom cross-over, stick cross-over, 2.
    pub const CROSSOVER_SPOOL: usize = 9;
    /// Each pump's flow (L/s).
    pub const Q_PUMP: usize = 11;
    /// Node pressures (MPa): P1, P2, the stick valve's supply, past the boom valve, past the
    /// stick valve; then the chambers: swing A, swing B, boom cap, boom rod, stick cap, stick rod.
    pub const PRESSURE: usize = 12;
    /// Number of pressure nodes.
    pub const PRESSURES: usize = 11;
    /// Integral of each joint's angle error (rad s; the tracking controller's: in spool
    /// stroke), 3.
    pub const INTEGRAL: usize = 23;
    /// Energy quadratures (kJ), [`super::EnergyTerm`] order.
    pub const ENERGY: usize = 26;
    /// The tracking controller's progress s along the plan (s of planned time).
    pub const PROGRESS: usize = 33;
    /// The tracking controller's delay states (Padé), one per measured signal: angles (rad),
    /// velocities (rad/s), hydraulic torques (kN m), 9.
    pub const MEASURED: usize = 34;
    /// Number of states.
    pub const N: usize = 43;
    /// First of the states nothing else in the right-hand side reads when the tracking
    /// controller is off (the energy quadratures and the controller's own states).
    pub const UNREAD: usize = ENERGY;
}

/// Pressure node indices within [`ix::PRESSURE`].
const P1: usize = 0;
const P2: usize = 1;
const P_STICK: usize = 2;
const PAST_BOOM: usize = 3;
const PAST_STICK: usize = 4;
/// First chamber node: swing A, swing B, boom cap, boom rod, stick cap, stick rod.
const CHAMBER: usize = 5;

/// Scale of each state: SI value = state × scale (pressures in MPa, pump flow in L/s, energies
/// in kJ), so that the solver's tolerances mean the same in every component.
pub(super) fn scales() -> [f64; ix::N] {
    std::array::from_fn(|i| match i {
        ix::Q_PUMP => 1e-3,
        i if (ix::PRESSURE..ix::PRESSURE + ix::PRESSURES).contains(&i) => 1e6,
        i if (ix::ENERGY..ix::PROGRESS).contains(&i) => 1e3,
        i if i >= ix::MEASURED + 6 => 1e3,
        _ => 1.0,
    })
}

/// What drives the valves over time: the open-loop input voltages of the three main spools and
/// the two cross-over spools on a time grid, linearly interpolated.
#[derive(Debug, Clone)]
pub(super) struct Drive {
    /// Grid times (s), increasing.
    pub times: Vec<f64>,
    /// Voltages at each grid time: swing, boom, stick, boom cross-over, stick cross-over (V).
    pub volts: Vec<[f64; 5]>,
}

impl Drive {
    /// The voltages at time t (held at the ends).
    pub(super) fn at(&self, t: f64) -> [f64; 5] {
        let i = self.times.partition_point(|&x| x <= t);
        if i == 0 {
            return self.volts[0];
        }
        if i >= self.times.len() {
            return self.volts[self.volts.len() - 1];
        }
        let (a, b) = (self.times[i - 1], self.times[i]);
        let w = (t - a) / (b - a);
        std::array::from_fn(|j| self.volts[i - 1][j] + w * (self.volts[i][j] - self.volts[i - 1][j]))
    }
}

/// The angle reference of the PI correction: the planned joint state at a time.
pub(super) type Reference<'a> = &'a dyn Fn(f64) -> JointState;

/// Everything the right-hand side reads.
pub(super) struct Model<'a> {
    /// The circuit (the steady-state model's data, plus `dynamics` and `feedback`).
    pub hyd: &'a Hydraulics,
    /// The linkage with its payload.
    pub chain: &'a Chain,
    /// Open-loop valve voltages.
    pub drive: Drive,
    /// The planned motion, when the PI correction is on.
    pub reference: Option<Reference<'a>>,
    /// The tracking controller, when it drives the spools (instead of the PI correction).
    pub track: Option<&'a super::track::Tracker<'a>>,
    /// Compliance C = V / β of each pressure node (m³/Pa), eq. (2.11).
    pub compliance: [f64; ix::PRESSURES],
    /// Whether the cross-over valves are in the circuit.
    pub crossover: bool,
}

/// Flows and rates of one evaluation that the flight reports beside the state.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Aux {
    /// Flow of all relief valves together (m³/s).
    pub relief_flow: f64,
    /// Power the two pumps deliver, (P1 + P2) q (W).
    pub pump_power: f64,
    /// Flow of the make-up check valve that passes most (m³/s).
    pub makeup_max: f64,
    /// Flow of the port relief valve that passes most (m³/s).
    pub port_relief_max: f64,
}

/// The chamber that moves joint j towards larger θ when fed, and the other one: (plus, minus)
/// among the six chambers, from the sign of the cylinder's J(θ) (eq. 2.8).
fn chambers_of(j: usize, jac: f64) -> (usize, usize) {
    match (j, jac >= 0.0) {
        (0, _) => (0, 1),
        (_, true) => (2 * j, 2 * j + 1),
        (_, false) => (2 * j + 1, 2 * j),
    }
}

impl Model<'_> {
    /// The valve stage: each spool's rate from its voltage, τ ẋ_s + x_s = K u (the pilot
    /// saturating at full stroke), with the PI correction added to the open-loop voltage, or
    /// the spools' targets from the tracking controller.
    fn spool_rates(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let input = &self.hyd.valve_input;
        for i in ix::PROGRESS..ix::N {
            dy[i] = 0.0;
        }
        let (volts, targets) = if let Some(track) = self.track {
            track.spool_targets(y, &self.drive, dy)
        } else {
            let volts = self.drive.at(t);
            let mut u = [volts[0], volts[1], volts[2]];
            if let Some(reference) = self.reference {
                let planned = reference(t).pos;
                let g = &self.hyd.feedback;
                for j in 0..3 {
                    let e = planned[j] - y[ix::THETA + j];
                    u[j] += g.kp[j] * e + g.ki[j] * y[ix::INTEGRAL + j];
                    dy[ix::INTEGRAL + j] = e;
                }
            } else {
                for j in 0..3 {
                    dy[ix::INTEGRAL + j] = 0.0;
                }
            }
            (volts, u.map(|u| (input.gain_per_volt * u).clamp(-1.0, 1.0)))
        };
        for j in 0..3 {
            dy[ix::SPOOL + j] = (targets[j] - y[ix::SPOOL + j]) / input.time_constant_s;
        }
        for i in 0..2 {
            let target = if self.crossover {
                (input.gain_per_volt * volts[3 + i]).clamp(0.0, 1.0)
            } else {
                0.0
            };
            dy[ix::CROSSOVER_SPOOL + i] = (target - y[ix::CROSSOVER_SPOOL + i]) / input.time_constant_s;
        }
    }

    /// The right-hand side in SI units: `y` and `dy` scaled as [`scales`] says.
    pub(super) fn rhs(&self, t: f64, y_scaled: &[f64], dy: &mut [f64]) -> Aux {
        let sc = scales();
        let y: [f64; ix::N] = std::array::from_fn(|i| y_scaled[i] * sc[i]);
        let h = self.hyd;
        let d = &h.dynamics;
        let (k, pt, lam) = (h.k, h.p_tank, d.laminar_below);
        let p: [f64; ix::PRESSURES] = std::array::from_fn(|i| y[ix::PRESSURE + i]);
        let theta: Joints = [y[ix::THETA], y[ix::THETA + 1], y[ix::THETA + 2]];
        let omega: Joints = [y[ix::OMEGA], y[ix::OMEGA + 1], y[ix::OMEGA + 2]];
        let q = y[ix::Q_PUMP];

        self.spool_rates(t, &y, dy);
        dy[ix::Q_PUMP] = (h.pump.flow(p[P1] + p[P2]) - q) / d.pump_regulator_time_constant;

        // Node inflows (m³/s) and energy rates (W), filled element by element.
        let mut inflow = [0.0; ix::PRESSURES];
        let mut heat = [0.0; super::ENERGY_TERMS];
        let mut to_tank = 0.0;
        inflow[P1] += q;
        inflow[P2] += q;
        heat[super::EnergyTerm::PumpWork as usize] = (p[P1] + p[P2]) * q;
        // An element passing `flow` from node a to node b (None: tank) turns flow × drop into heat.
        let mut pass = |flow: f64, a: Option<usize>, b: Option<usize>, term: super::EnergyTerm| {
            let pa = a.map_or(pt, |i| p[i]);
            let pb = b.map_or(pt, |i| p[i]);
            match a {
                Some(i) => inflow[i] -= flow,
                None => to_tank -= flow,
            }
            match b {
                Some(i) => inflow[i] += flow,
                None => to_tank += flow,
            }
            heat[term as usize] += flow * (pa - pb);
        };

        // Main valves: supply node, and where the open centre goes.
        let (boom_centre, stick_centre) = if self.crossover {
            (Some(PAST_BOOM), Some(PAST_STICK))
        } else {
            (None, None)
        };
        let supply = [P2, P1, P_STICK];
        let centre_to = [Some(P_STICK), boom_centre, stick_centre];
        let jac = [1.0, h.boom.jacobian(theta[1]), h.stick.jacobian(theta[2])];
        for j in 0..3 {
            let s = y[ix::SPOOL + j];
            let x = s.abs().min(1.0);
            let v = &h.valves[j];
            let (plus, minus) = chambers_of(j, jac[j]);
            let (feed, drain) = if s >= 0.0 { (plus, minus) } else { (minus, plus) };
            let (ps, pf, pd) = (p[supply[j]], p[CHAMBER + feed], p[CHAMBER + drain]);
            let q_feed = checked_orifice(k * v.inlet.eval(x), ps - pf, lam);
            pass(
                q_feed,
                Some(supply[j]),
                Some(CHAMBER + feed),
                super::EnergyTerm::Metering,
            );
            let q_drain = orifice(k * v.outlet.eval(x), pd - pt, lam);
            pass(q_drain, Some(CHAMBER + drain), None, super::EnergyTerm::Metering);
            let down = centre_to[j].map_or(pt, |i| p[i]);
            let q_centre = orifice(k * v.bypass.eval(x), ps - down, lam);
            pass(q_centre, Some(supply[j]), centre_to[j], super::EnergyTerm::OpenCentres);
        }
        // Cross-overs: boom cross-over on pump 2's line past the stick valve, feeding P1; stick
        // cross-over on pump 1's line past the boom valve, feeding the stick valve's supply.
        if let (true, Some(xo)) = (self.crossover, h.crossover.as_ref()) {
            for (i, (from, into)) in [(PAST_STICK, P1), (PAST_BOOM, P_STICK)].into_iter().enumerate() {
                let x = y[ix::CROSSOVER_SPOOL + i].clamp(0.0, 1.0);
                let v = &xo.valves[i];
                let q_in = checked_orifice(k * v.inlet.eval(x), p[from] - p[into], lam);
                pass(q_in, Some(from), Some(into), super::EnergyTerm::Metering);
                let q_centre = orifice(k * v.bypass.eval(x), p[from] - pt, lam);
                pass(q_centre, Some(from), None, super::EnergyTerm::OpenCentres);
            }
        }
        // Relief valves: main relief on each pump line, a port relief on every chamber.
        let mut relief_flow = 0.0;
        let mut port_relief_max = 0.0_f64;
        let settings = relief_settings(h);
        let relieved = [P1, P2].into_iter().chain(CHAMBER..ix::PRESSURES);
        for (node, setting) in relieved.map(|n| (n, settings[n])) {
            let q_r = relief(p[node], setting, d.relief_override, d.relief_full_flow, lam);
            relief_flow += q_r;
            if node >= CHAMBER {
                port_relief_max = port_relief_max.max(q_r);
            }
            pass(q_r, Some(node), None, super::EnergyTerm::Relief);
        }
        // Make-up check valves from tank into every chamber.
        let mut makeup_max = 0.0_f64;
        for c in 0..6 {
            let q_m = checked_orifice(k * d.makeup_area, pt - p[CHAMBER + c], lam);
            makeup_max = makeup_max.max(q_m);
            pass(q_m, None, Some(CHAMBER + c), super::EnergyTerm::MakeUp);
        }
        heat[super::EnergyTerm::ReturnLine as usize] = pt * to_tank;

        // Actuators: piston (motor) displacement rates and the torques they put on the joints.
        let nd = h.swing.displacement * h.swing.gear_ratio;
        let x_dot = [omega[0], jac[1] * omega[1], jac[2] * omega[2]];
        inflow[CHAMBER] -= nd * omega[0];
        inflow[CHAMBER + 1] += nd * omega[0];
        let cyl = [&h.boom, &h.stick];
        for (c, cy) in cyl.iter().enumerate() {
            inflow[CHAMBER + 2 + 2 * c] -= cy.area_cap * x_dot[c + 1];
            inflow[CHAMBER + 3 + 2 * c] += cy.area_rod * x_dot[c + 1];
        }
        let swing_hydraulic = nd * (p[CHAMBER] - p[CHAMBER + 1]);
        let drive = actuator_torques(h, [jac[1], jac[2]], omega[0], &p[CHAMBER..]);
        // Less the viscous damping of eq. (2.15), at the cab and along each cylinder (eq. 2.3).
        let torque: Joints = std::array::from_fn(|j| {
            let arm = if j == 0 { 1.0 } else { jac[j] };
            drive[j] - arm * d.damping[j] * x_dot[j]
        });
        heat[super::EnergyTerm::Damping as usize] =
            (0..3).map(|j| d.damping[j] * x_dot[j] * x_dot[j]).sum::<f64>() + (swing_hydraulic - drive[0]) * omega[0];

        // Pressures, eq. (2.11): P' = (Q − X' A) / C; the passages past the boom and stick valves
        // only exist with the cross-overs.
        for i in 0..ix::PRESSURES {
            let used = self.crossover || !(i == PAST_BOOM || i == PAST_STICK);
            dy[ix::PRESSURE + i] = if used { inflow[i] / self.compliance[i] } else { 0.0 };
        }

        // Linkage, eq. (2.1): M(θ) θ̈ = T − C(θ, θ̇) − G(θ).
        let bias = self.chain.inverse_dynamics(&theta, &omega, &[0.0; 3], 1.0);
        let mm = self.chain.mass_matrix(&theta);
        let m = Matrix3::from_fn(|r, c| mm[r][c]);
        let rhs = Vector3::from_fn(|r, _| torque[r] - bias[r]);
        let acc = m.cholesky().map_or_else(Vector3::zeros, |ch| ch.solve(&rhs));
        for j in 0..3 {
            dy[ix::THETA + j] = omega[j];
            dy[ix::OMEGA + j] = acc[j];
        }
        for (i, w) in heat.iter().enumerate() {
            dy[ix::ENERGY + i] = *w;
        }
        for i in 0..ix::N {
            dy[i] /= sc[i];
        }
        Aux {
            relief_flow,
            pump_power: heat[super::EnergyTerm::PumpWork as usize],
            makeup_max,
            port_relief_max,
        }
    }

    /// Oil compression energy stored in every node, Σ C p² / 2 (J).
    pub(super) fn oil_energy(&self, y_scaled: &[f64]) -> f64 {
        (0..ix::PRESSURES)
            .filter(|&i| self.crossover || !(i == PAST_BOOM || i == PAST_STICK))
            .map(|i| {
                let p = y_scaled[ix::PRESSURE + i] * 1e6;
                0.5 * self.compliance[i] * p * p
            })
            .sum()
    }

    /// Kinetic energy ½ θ̇ᵀ M(θ) θ̇ and potential energy −Σ m g·c of the linkage and payload (J).
    pub(super) fn mechanical_energy(&self, y_scaled: &[f64]) -> (f64, f64) {
        let theta: Joints = [y_scaled[ix::THETA], y_scaled[ix::THETA + 1], y_scaled[ix::THETA + 2]];
        let w = Vector3::new(y_scaled[ix::OMEGA], y_scaled[ix::OMEGA + 1], y_scaled[ix::OMEGA + 2]);
        let mm = self.chain.mass_matrix(&theta);
        let m = Matrix3::from_fn(|r, c| mm[r][c]);
        let kinetic = 0.5 * w.dot(&(m * w));
        let potential = self
            .chain
            .world_from_moving(&theta)
            .iter()
            .zip(&self.chain.bodies)
            .map(|(pose, b)| -b.mass * self.chain.gravity.dot(&(pose * nalgebra::Point3::from(b.com)).coords))
            .sum();
        (kinetic, potential)
    }
}

/// The relief setting that bounds each pressure node (Pa): the main relief on the pump lines and
/// the passages they feed, the swing's on its ports, each cylinder's port relief on its ports (a
/// relief valve sits on the pump lines and on every port).
pub(super) fn relief_settings(h: &Hydraulics) -> [f64; ix::PRESSURES] {
    std::array::from_fn(|i| match i {
        i if i == CHAMBER || i == CHAMBER + 1 => h.swing.relief,
        i if i == CHAMBER + 2 || i == CHAMBER + 3 => h.boom.port_relief,
        i if i == CHAMBER + 4 || i == CHAMBER + 5 => h.stick.port_relief,
        _ => h.main_relief,
    })
}

/// The torque the actuators' port pressures put on each joint (N m): the swing drive's on the cab
/// from n D_m (p_A − p_B) (eq. 2.20 through [`swing_drive_torque`] at swing speed `omega_swing`),
/// each cylinder's J(θ) (p_cap A_cap − p_rod A_rod) (eqs. 2.3, 2.8) with the boom's and stick's
/// J in `jacobians`; `chambers` the six port pressures, swing A first.
pub(super) fn actuator_torques(h: &Hydraulics, jacobians: [f64; 2], omega_swing: f64, chambers: &[f64]) -> Joints {
    let nd = h.swing.displacement * h.swing.gear_ratio;
    let force = |c: usize, cy: &crate::actuator::Cylinder| {
        chambers[2 + 2 * c] * cy.area_cap - chambers[3 + 2 * c] * cy.area_rod
    };
    [
        swing_drive_torque(h, nd * (chambers[0] - chambers[1]), omega_swing),
        jacobians[0] * force(0, &h.boom),
        jacobians[1] * force(1, &h.stick),
    ]
}

/// The torque the swing drive puts on the cab from the motor's hydraulic torque n D_m ΔP at
/// swing speed ω: η n D_m ΔP driving, n D_m ΔP / η braking (the steady-state model's
/// [`SwingMotor::pressure_rise`](crate::actuator::SwingMotor::pressure_rise)), blended as
/// η^s with s = tanh(ω / ω_f) sign(ΔP) so that the torque stays smooth through rest (ω_f, the
/// file's `swing_loss_fade_deg_s`); the difference is the drive's mechanical loss.
pub(super) fn swing_drive_torque(h: &Hydraulics, hydraulic: f64, omega: f64) -> f64 {
    let s = (omega / h.dynamics.swing_loss_fade).tanh() * hydraulic.signum();
    hydraulic * h.swing.mechanical_efficiency.powf(s)
}

/// The stand-by drop of an open centre passing `q` through area `a`: the inverse of
/// [`orifice`], ΔP² = (r⁴ + √(r⁸ + 4 r⁴ δ²)) / 2 with r = q / (k a).
pub(super) fn drop_for(q: f64, k_a: f64, laminar: f64) -> f64 {
    let r = q / k_a;
    let r4 = r.powi(4);
    ((r4 + (r4 * r4 + 4.0 * r4 * laminar * laminar).sqrt()) / 2.0).sqrt()
}

/// The chambers' holding pressures for joint torques `hold` (N m) at rest: the side that holds
/// the load at p = (F + p_t A_other) / A, the other side at tank (swing A, B, boom cap, rod,
/// stick cap, rod; Pa).
pub(super) fn holding_pressures(h: &Hydraulics, theta: &Joints, hold: &Joints) -> [f64; 6] {
    let pt = h.p_tank;
    let nd = h.swing.displacement * h.swing.gear_ratio;
    let mut out = [pt; 6];
    if hold[0] >= 0.0 {
        out[0] += hold[0] / nd;
    } else {
        out[1] -= hold[0] / nd;
    }
    for (c, cy) in [&h.boom, &h.stick].into_iter().enumerate() {
        let force = hold[c + 1] / cy.jacobian(theta[c + 1]);
        if force >= 0.0 {
            out[2 + 2 * c] = (force + pt * cy.area_rod) / cy.area_cap;
        } else {
            out[3 + 2 * c] = (-force + pt * cy.area_cap) / cy.area_rod;
        }
    }
    out
}

//! Steady-state hydraulic model of Sec. 3.2.1: torque-limited pumps Q = f(P1 + P2) (3.23),
//! open-centre valves (3.12)–(3.22), boom on pump 1, swing then stick in series priority on
//! pump 2 (3.25)–(3.46).
//!
//! One concept per file: [`tables`] (the tables and the pump curve), [`valve`] (one valve and
//! its solve), [`circuit`] (the two lines at the planner's demand: operating point, margins,
//! k factors), [`crossover`] (the cross-over valves of Sec. 2.1, ours when
//! [`Crossover::enabled`], in that solve), [`forward`] (the flows given spool displacements,
//! for teleoperation), [`braking`] (an overrunning load held by the outlet, ours) and [`dynamic`] (the file's `[dynamics]`, `[feedback]` and `[tracking]`,
//! which only the dynamic twin reads).

pub mod braking;
pub mod circuit;
pub mod crossover;
pub mod dynamic;
pub mod forward;
pub mod tables;
pub mod valve;

pub use braking::{Braking, MakeUp};
pub use circuit::{Margin, OperatingPoint, scaling_factors};
pub use crossover::{Crossover, CrossoverState, scaling_factors_crossover};
pub use dynamic::{DynamicParams, FeedbackGains, TrackingGains};
pub use forward::ForwardState;
pub use tables::{PumpCurve, Table};
pub use valve::{Valve, ValveInput, ValveState};

use crate::actuator::{Cylinder, Demand, SwingMotor};
use crate::kinematics::Joints;

/// The whole circuit of Fig. 3.1: pumps, three valves, three actuators (SI units throughout).
#[derive(Debug, Clone, PartialEq)]
pub struct Hydraulics {
    /// Orifice coefficient k of eq. (2.10).
    pub k: f64,
    /// Tank pressure P_e (Pa).
    pub p_tank: f64,
    /// Pump flow limit curve, eq. (3.23).
    pub pump: PumpCurve,
    /// Main relief pressure (Pa): P1, P2 and cylinder lines.
    pub main_relief: f64,
    /// Swing motor and gear.
    pub swing: SwingMotor,
    /// Boom cylinder(s).
    pub boom: Cylinder,
    /// Stick cylinder.
    pub stick: Cylinder,
    /// Valves for swing, boom, stick.
    pub valves: [Valve; 3],
    /// Cross-over valves of Sec. 2.1, when the machine has them.
    pub crossover: Option<Crossover>,
    /// The valves' first-order input stage (the remark closing Sec. 3.2.1), the same for all three.
    pub valve_input: ValveInput,
    /// The dynamic twin's compliances, regulator, relief and make-up valves, damping (`[dynamics]`).
    pub dynamics: DynamicParams,
    /// The twin's PI gains on the joint angles (`[feedback]`).
    pub feedback: FeedbackGains,
    /// The twin's tracking controller's gains (`[tracking]`).
    pub tracking: TrackingGains,
    /// How an overrunning load is braked ([`Braking::Ports`] unless overridden at run time).
    pub braking: Braking,
    /// The make-up check valves that feed a braking actuator's inlet.
    pub makeup: MakeUp,
    /// The reserve r held back for the feedback (0 ≤ r < 0.5, ours): plans may use (1 − r) of
    /// the pump flow and of each relief's setting above tank pressure.
    pub reserve: f64,
}

/// What the three actuators ask at one instant (index 0 swing, 1 boom, 2 stick).
pub type CircuitDemand = [Demand; 3];

impl Hydraulics {
    /// Whether the cross-over valves are present and enabled.
    pub fn crossover_on(&self) -> bool {
        self.crossover.as_ref().is_some_and(|c| c.enabled)
    }

    /// The same circuit with the cross-overs switched on or off (a runtime override of the
    /// file's `[crossover] enabled`); a machine without cross-over valves stays without.
    pub fn with_crossover(&self, on: bool) -> Self {
        let mut h = self.clone();
        if let Some(c) = h.crossover.as_mut() {
            c.enabled = on;
        }
        h
    }

    /// The same circuit with overrunning loads braked as `braking` says (a runtime choice, not
    /// the file's).
    pub fn with_braking(&self, braking: Braking) -> Self {
        Self {
            braking,
            ..self.clone()
        }
    }

    /// A relief `setting` (Pa) less the reserve: P_tank + (1 − r) (setting − P_tank), the
    /// setting itself without a reserve.
    #[inline]
    pub fn usable(&self, setting: f64) -> f64 {
        if self.reserve == 0.0 {
            setting
        } else {
            self.p_tank + (1.0 - self.reserve) * (setting - self.p_tank)
        }
    }

    /// The pump flow plans may use at pressure sum `p_sum` (m³/s): (1 − r) f(P1 + P2) (3.23).
    #[inline]
    pub fn usable_flow(&self, p_sum: f64) -> f64 {
        if self.reserve == 0.0 {
            self.pump.flow(p_sum)
        } else {
            (1.0 - self.reserve) * self.pump.flow(p_sum)
        }
    }

    /// The make-up valves where overrunning loads are braked ([`Braking::Ports`]), else `None`.
    #[inline]
    pub fn ports(&self) -> Option<&MakeUp> {
        (self.braking == Braking::Ports).then_some(&self.makeup)
    }

    /// Valve `i` (0 swing, 1 boom, 2 stick) solved for demand `d` at supply `q_supply`
    /// discharging to `p_down`, braking as [`Hydraulics::braking`] says
    /// ([`Valve::solve_with`]); Newton started at `guess`.
    #[inline]
    pub fn valve_solve(&self, i: usize, d: &Demand, q_supply: f64, p_down: f64, guess: f64) -> ValveState {
        self.valves[i].solve_with(
            d,
            q_supply,
            p_down,
            self.k,
            self.p_tank,
            guess,
            self.braking,
            &self.makeup,
        )
    }

    /// What the three actuators ask of the circuit at joint angles θ, velocities θ̇ and torques
    /// T (eqs. 2.3, 2.7, 2.18–2.25; J(θ) from eq. 2.8).
    #[inline]
    pub fn demands(&self, pos: &Joints, vel: &Joints, torque: &Joints) -> CircuitDemand {
        self.demands_with_jacobians([self.boom.jacobian(pos[1]), self.stick.jacobian(pos[2])], vel, torque)
    }

    /// [`Hydraulics::demands`] with the boom's and the stick's J(θ) already known (eq. 2.8; they
    /// do not change with the time scale).
    #[inline]
    pub fn demands_with_jacobians(&self, jacobians: [f64; 2], vel: &Joints, torque: &Joints) -> CircuitDemand {
        [
            self.swing.demand(vel[0], torque[0], self.p_tank),
            self.boom
                .demand_with_jacobian(jacobians[0], vel[1], torque[1], self.p_tank),
            self.stick
                .demand_with_jacobian(jacobians[1], vel[2], torque[2], self.p_tank),
        ]
    }

    /// Relief settings of the swing, boom and stick actuator lines (Pa): the swing circuit's,
    /// then the cylinders' port reliefs; with [`Braking::Free`] the thesis's main relief on
    /// the cylinder lines.
    ///
    /// Each less the reserve ([`Hydraulics::usable`]).
    pub fn reliefs(&self) -> [f64; 3] {
        match self.braking {
            Braking::Ports => [self.swing.relief, self.boom.port_relief, self.stick.port_relief],
            Braking::Free => [self.swing.relief, self.main_relief, self.main_relief],
        }
        .map(|r| self.usable(r))
    }

    /// Whether the load can be held still and moved: the first actuator (0 swing, 1 boom, 2
    /// stick) whose holding pressure p_hold in `d` (eqs. 2.3, 2.20) is above its relief setting,
    /// or `None`. No time scaling helps such an actuator: holding takes that pressure at any
    /// speed, and moving it takes at least that from the pump, so a cylinder's port relief
    /// counts only up to the main relief (both less the reserve).
    pub fn hold_violation(&self, d: &CircuitDemand) -> Option<OverRelief> {
        let main = self.usable(self.main_relief);
        let lines = self.reliefs();
        let reliefs = [lines[0], lines[1].min(main), lines[2].min(main)];
        (0..3).find(|&a| d[a].p_hold > reliefs[a]).map(|a| OverRelief {
            actuator: a,
            pressure: d[a].p_hold,
            relief: reliefs[a],
        })
    }
}

/// An actuator that needs more than its relief pressure to hold its load ([`Hydraulics::hold_violation`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OverRelief {
    /// 0 swing, 1 boom, 2 stick.
    pub actuator: usize,
    /// Holding pressure needed (Pa).
    pub pressure: f64,
    /// Relief setting (Pa).
    pub relief: f64,
}

/// The bundled machine with its cross-overs switched on (the unit tests' circuit with them).
#[cfg(test)]
fn with_crossover() -> crate::machine::Machine {
    crate::machine::Machine::bundled().unwrap().with_crossover(true)
}

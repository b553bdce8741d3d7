//! The dynamic twin (ours): a simulation of the machine with its fluid dynamics that flies a
//! plan and says how far the grapple strays and what the motion costs in pump energy.
//!
//! The thesis plans on the steady-state response (Sec. 3.2.1): eq. (2.11)'s fluid dynamics are
//! left out, and it says the open-loop spool "should drive the manipulator along the desired
//! path if the dynamic model is accurate", which it is not, so it must be applied with feedback.
//! Here eq. (2.11), P' = (Q − Ẋ A) / C with C = V / β, is put back at every pressure node: the
//! pump lines, the passages between valves in series, each actuator port (hose plus the
//! cylinder's chamber at mid-stroke, C held constant over a stroke). The linkage dynamics of eq.
//! (2.1) are the planner's, with the cylinders' viscous damping d of eq. (2.15) (its Coulomb
//! part F_c left out); the valves are eq. (2.10)'s orifices at the simulated spools, behind the
//! first-order input stage that closes Sec. 3.2.1; the pumps follow their curve (3.23) through
//! a first-order lag; relief valves open with a linear override; load-check and make-up check
//! valves keep oil from flowing back. Orifices are laminar below a small drop and check valves
//! open over a small width ([`orifice`]), so the implicit solver's Newton steps converge.
//! Every parameter is in the hydraulics file's `[dynamics]`, `[feedback]` and `[tracking]` sections
//! ([`DynamicParams`](crate::hydraulics::DynamicParams), [`FeedbackGains`](crate::hydraulics::FeedbackGains),
//! [`TrackingGains`](crate::hydraulics::TrackingGains)). What a flight reports is in [`metrics`]; the
//! tracking controller is in `track.rs` ([`Feedback::Track`]); a flight in words a trainer reads, in
//! `words.rs` ([`Flight::summary`]).
//!
//! Still left out: leakage, the chambers' volume change over a stroke in C, hose and line
//! pressure drops, the engine's speed droop, the cylinders' end cushions, the valves' flow
//! forces. The stiff system (the oil columns' springs against the links' inertia, beside the
//! laminar orifices' fast poles) is integrated by diffsol's BDF with a dense nalgebra LU, its
//! Jacobian by forward differences of the right-hand side.

mod flight;
pub mod metrics;
mod model;
pub mod orifice;
mod reserve;
#[cfg(test)]
mod tests;
mod track;
mod words;

pub use flight::{Feedback, Flight, FlightSample, fly};
pub use reserve::{ReserveRow, study_reserve};

/// Number of [`EnergyTerm`]s.
pub const ENERGY_TERMS: usize = 7;

/// Where the pumps' work goes, integrated as quadrature states of the solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnergyTerm {
    /// Work the two pumps deliver, ∫ (P1 + P2) Q dt.
    PumpWork = 0,
    /// Heat in the valves' metering orifices (inlets, outlets, cross-over inlets), ∫ Q ΔP dt.
    Metering = 1,
    /// Heat in the open centres, ∫ Q_e ΔP dt.
    OpenCentres = 2,
    /// Heat in the relief valves, main and port.
    Relief = 3,
    /// Heat in the make-up check valves.
    MakeUp = 4,
    /// Work against the tank (return line) pressure, ∫ P_e Q_return dt.
    ReturnLine = 5,
    /// Heat in the actuators' viscous damping, ∫ d Ẋ² dt (eq. 2.15), and in the swing drive's
    /// mechanical losses, ∫ (n D_m ΔP − T_drive) ω dt.
    Damping = 6,
}

/// The energy account of a flight (J): where the pumps' work went.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct EnergyBudget {
    /// Work of both pumps, ∫ (P1 + P2) Q dt.
    pub pump_work_j: f64,
    /// Heat in the metering orifices.
    pub metering_j: f64,
    /// Heat in the open centres.
    pub open_centres_j: f64,
    /// Heat in the relief valves.
    pub relief_j: f64,
    /// Heat in the make-up check valves.
    pub make_up_j: f64,
    /// Work against the return line's pressure.
    pub return_line_j: f64,
    /// Heat in the viscous damping and the swing drive's mechanical losses.
    pub damping_j: f64,
    /// Change of the oil's compression energy Σ C p² / 2.
    pub oil_stored_j: f64,
    /// Change of the linkage's and payload's kinetic energy.
    pub kinetic_j: f64,
    /// Change of their potential energy.
    pub potential_j: f64,
}

impl EnergyBudget {
    /// Pump work less every loss and stored change: zero for an exact integration of the model.
    pub fn residual_j(&self) -> f64 {
        self.pump_work_j
            - self.metering_j
            - self.open_centres_j
            - self.relief_j
            - self.make_up_j
            - self.return_line_j
            - self.damping_j
            - self.oil_stored_j
            - self.kinetic_j
            - self.potential_j
    }
}

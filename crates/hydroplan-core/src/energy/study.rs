//! The time–fuel study (ours): for each stretch σ of a plan's motion time T_min, the pumps' energy
//! and the engine's fuel of (a) the optimal law uniformly stretched, θ(s(t/σ)) (eq. 3.6 with
//! c = 1/σ), and (b) the least-pump-energy timing of the same path for T = σ T_min
//! ([`crate::topp::least_energy`]), both evaluated as plans are (the samples of
//! [`evaluate_state`] at evenly spaced times and every knot's), energy and fuel by `energy.rs`.
//! A computation on plans, so above the planner.

use std::sync::atomic::AtomicBool;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::machine::Machine;
use crate::planner::{Plan, Sample, evaluate_state};
use crate::topp::{self, EnergyGraph, Limits, TimeLaw};

use super::{PlanEnergy, samples_energy};
use crate::planner::timing::reported_times;

/// The stretches σ of the study when none are given.
pub const STUDY_STRETCHES: [f64; 4] = [1.0, 1.1, 1.25, 1.5];
/// Speed ratios of the least-energy graph's levels besides every 1/σ: r = k / RATIO_STEPS for
/// k = 1 … RATIO_LEVELS, from a twentieth of the reference speed to 1.2 times it, and
/// 1 − k / FINE_STEPS for k = 1 … FINE_LEVELS just below the reference: where the reference law
/// itself leaves the graph's limits (its jerk-bounded s̈ is not constant on an interval), the
/// quickest path of the graph steps down to the nearest level below it there.
pub const RATIO_STEPS: usize = 20;
/// See [`RATIO_STEPS`].
pub const RATIO_LEVELS: usize = 24;
/// See [`RATIO_STEPS`].
pub const FINE_STEPS: usize = 400;
/// See [`RATIO_STEPS`].
pub const FINE_LEVELS: usize = 19;
/// Time buckets of the least-energy search over the longest duration asked for
/// ([`EnergyGraph::for_durations`]): each duration is hit to within 1/1000 of the longest.
pub const TIME_BUCKETS: usize = 1000;

/// One stretch of the time–fuel study (times in s, energies in kJ, fuel in g).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EnergyStudyRow {
    /// σ: the duration asked for is σ T_min.
    pub stretch: f64,
    /// Motion time of the least-energy timing (s): σ T_min to within its time bucket.
    pub motion_time_s: f64,
    /// Its pump energy ∫ (P1 + P2) Q dt (kJ).
    pub energy_kj: f64,
    /// Its fuel (g).
    pub fuel_g: f64,
    /// Its share of the pump energy lost through the open centres.
    pub share_open_centre: f64,
    /// Its energy into the actuators (kJ).
    pub actuators_kj: f64,
    /// Motion time of the uniform stretch, σ T_min (s).
    pub baseline_motion_time_s: f64,
    /// The uniform stretch's pump energy (kJ).
    pub baseline_energy_kj: f64,
    /// The uniform stretch's fuel (g).
    pub baseline_fuel_g: f64,
    /// The uniform stretch's share of the pump energy lost through the open centres.
    pub baseline_share_open_centre: f64,
    /// The least-energy timing's energy on its own graph (kJ): the grid's trapezoid it minimizes.
    pub graph_energy_kj: f64,
}

/// The study: the rows, T_min and the graph's size.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnergyStudy {
    /// One row per stretch, in the order asked.
    pub rows: Vec<EnergyStudyRow>,
    /// The plan's motion time T_min (s).
    pub minimum_time_s: f64,
    /// Grid points of the least-energy graph.
    pub grid_points: usize,
    /// Its admissible edges.
    pub edges: usize,
}

/// The least-energy graph of a plan's path ([`EnergyGraph`]): on the grid of its optimal law
/// (a uniform grid of `plan.grid` intervals, refined at the ends, where it was timed by the
/// constant scaling), the levels r times that law's speeds for r = k / [`RATIO_STEPS`] and every
/// 1/σ of `stretches`, under the limits the plan was made under.
pub fn energy_graph(machine: &Machine, plan: &Plan, stretches: &[f64], cancel: &AtomicBool) -> Result<EnergyGraph> {
    if plan.options.box_limits.is_some() {
        return Err(Error::BadOption {
            name: "box_limits",
            value: f64::NAN,
            reason: "the energy study needs the hydraulic model (plain boxes have no pump power)",
        });
    }
    let machine = &*plan.circuit_machine(machine);
    let chain = machine.chain_with_payload(plan.payload_kg);
    let limits = Limits::Hydraulic {
        hyd: &machine.hydraulics,
        chain: &chain,
        tip: plan.options.min_tip_margin.map(|m| (&machine.stability, m)),
    };
    let law = plan.timing_law();
    let (grid, x) = if law.grid().len() > 2 {
        (law.grid().to_vec(), law.speeds_squared().to_vec())
    } else {
        let g = topp::refined_grid(plan.trajectory.duration(), plan.grid);
        let x = vec![law.speeds_squared()[0]; g.len()];
        (g, x)
    };
    let mut ratios: Vec<f64> = (1..=RATIO_LEVELS).map(|k| k as f64 / RATIO_STEPS as f64).collect();
    ratios.extend((1..=FINE_LEVELS).map(|k| 1.0 - k as f64 / FINE_STEPS as f64));
    ratios.extend(stretches.iter().map(|s| 1.0 / s));
    EnergyGraph::new(&plan.trajectory, &limits, &grid, &x, &ratios, cancel)
}

/// The time–fuel study of a plan's motion at each stretch σ ≥ 1 of `stretches` ([`STUDY_STRETCHES`]
/// where empty): the rows of [`EnergyStudyRow`], `on_row` called as each is done.
pub fn study_energy(
    machine: &Machine,
    plan: &Plan,
    stretches: &[f64],
    cancel: &AtomicBool,
    on_row: &dyn Fn(&EnergyStudyRow),
) -> Result<EnergyStudy> {
    let stretches = if stretches.is_empty() {
        &STUDY_STRETCHES[..]
    } else {
        stretches
    };
    if let Some(s) = stretches.iter().find(|s| !(**s >= 1.0 && s.is_finite())) {
        return Err(Error::BadOption {
            name: "stretch",
            value: *s,
            reason: "every stretch must be a finite number of at least 1 (the plan's motion is the fastest)",
        });
    }
    let graph = energy_graph(machine, plan, stretches, cancel)?;
    // The plan's circuit once for every row (each law's energy then borrows it).
    let machine = &*plan.circuit_machine(machine);
    let t_min = plan.duration();
    let durations: Vec<f64> = stretches.iter().map(|s| s * t_min).collect();
    let laws = graph.for_durations(&durations, TIME_BUCKETS, cancel)?;
    let mut rows = Vec::with_capacity(stretches.len());
    for (&sigma, found) in stretches.iter().zip(laws) {
        let baseline = law_energy(machine, plan, &plan.timing_law().scaled(sigma), Some(sigma));
        let least = law_energy(machine, plan, &found.law, None);
        let row = EnergyStudyRow {
            stretch: sigma,
            motion_time_s: found.duration(),
            energy_kj: least.energy_kj,
            fuel_g: least.fuel_g,
            share_open_centre: least.share_open_centre(),
            actuators_kj: least.actuators_kj,
            baseline_motion_time_s: sigma * t_min,
            baseline_energy_kj: baseline.energy_kj,
            baseline_fuel_g: baseline.fuel_g,
            baseline_share_open_centre: baseline.share_open_centre(),
            graph_energy_kj: found.energy_j / 1e3,
        };
        on_row(&row);
        rows.push(row);
    }
    Ok(EnergyStudy {
        rows,
        minimum_time_s: t_min,
        grid_points: graph.grid_points(),
        edges: graph.edge_count(),
    })
}

/// The energy of `law` along the plan's path, evaluated as plans are: with `stretch` σ at the
/// plan's own sample times × σ (the uniform stretch of its law), else at as many evenly spaced
/// times as the plan has samples, and every knot's time; on the circuit the plan was made on
/// ([`Plan::circuit_machine`]).
pub fn law_energy(machine: &Machine, plan: &Plan, law: &TimeLaw, stretch: Option<f64>) -> PlanEnergy {
    let machine = &*plan.circuit_machine(machine);
    let times: Vec<f64> = match stretch {
        Some(s) => plan.samples().iter().map(|x| x.t * s).collect(),
        None => reported_times(&plan.trajectory, law, plan.samples().len().max(2)),
    };
    let chain = machine.chain_with_payload(plan.payload_kg);
    let samples: Vec<Sample> = times
        .iter()
        .map(|&t| evaluate_state(machine, &chain, t, topp::state_at(&plan.trajectory, law, t)))
        .collect();
    samples_energy(machine, &samples)
}

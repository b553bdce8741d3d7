//! Gauge values at the playback time, straight from the plan's samples (or the what-if's):
//! per pump the available flow against its line's demand (line 1 boom on pump 1, line 2 swing +
//! stick on pump 2, Sec. 3.2.1), P1, P2 and the operating point on the P1 + P2 limit curve, the
//! scaling factors k1, k2, k (eqs. 3.8–3.11) and λ (Sec. 3.2.2), and the spool displacements.

use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use hydroplan_core::planner::evaluate_state;
use hydroplan_core::teleop::TeleopStep;
use hydroplan_core::{JointState, Machine, Sample};

use super::controller::ControlMode;
use super::evaluation::CrossoverMachine;
use super::knots::TaughtPath;
use super::planning::{ActivePlan, Planner, WhatIf};
use super::playback::Playback;
use super::teleop::Teleop;
use super::{AppSystems, MachineRes};

/// The gauges' values at the playback time; `None` without a plan.
#[derive(Resource, Debug, Default, Clone, PartialEq)]
pub struct Gauges {
    /// The current reading.
    pub reading: Option<GaugeReading>,
}

/// Everything the gauges show at one instant (SI units; the panel converts).
#[derive(Debug, Clone, PartialEq)]
pub struct GaugeReading {
    /// Playback time (s).
    pub t: f64,
    /// Payload the values are for (kg).
    pub payload_kg: f64,
    /// Whether these are what-if values (the plan's timing with another payload).
    pub what_if: bool,
    /// Whether these are live teleop values: desired flows are what each lever would take on
    /// its own, and λ has no meaning.
    pub live: bool,
    /// The sample at or just before t (the core's `Plan::sample_at`).
    pub sample: Sample,
    /// Flow demanded of pump 1 by line 1 (boom) and of pump 2 by line 2 (swing + stick) (m³/s).
    pub line_demand: [f64; 2],
    /// P1 + P2, the abscissa of the pump limit curve (Pa).
    pub p_sum: f64,
    /// λ = 1 / min k(t) over the whole motion, the core's one-shot rule (Fig. 3.26): 1 for a
    /// feasible plan, above 1 where a what-if payload makes the timing too fast for the pumps.
    pub lambda: f64,
}

impl GaugeReading {
    /// The reading for a sample.
    pub fn of(t: f64, payload_kg: f64, what_if: bool, sample: &Sample, lambda: f64) -> Self {
        let q = &sample.q_desired;
        Self {
            t,
            payload_kg,
            what_if,
            live: false,
            sample: *sample,
            line_demand: [q[1], q[0] + q[2]],
            p_sum: sample.hydraulics.p1 + sample.hydraulics.p2,
            lambda,
        }
    }
}

/// The sample a teleop step amounts to, through the core's [`evaluate_state`]: the arm as it
/// moves (the state the valves deliver, quasi-steady: no acceleration, as the step's loads), and
/// the circuit's steady operating point for what the operator asks (each lever's velocity on its
/// own, [`TeleopStep::alone`]): its desired flows, pressures and k1, k2, k (eqs. 3.8–3.11), with
/// the swing relief and the cross-overs as the planner sees them. `machine` carries the circuit
/// teleop drives (the planning options' cross-over setting).
pub fn teleop_sample(machine: &Machine, t: f64, step: &TeleopStep, payload_kg: f64) -> Sample {
    let chain = machine.chain_with_payload(payload_kg);
    let moving = JointState {
        pos: step.state.q,
        vel: step.state.qd,
        acc: [0.0; 3],
    };
    let asked = evaluate_state(
        machine,
        &chain,
        t,
        JointState {
            vel: step.alone,
            ..moving
        },
    );
    Sample {
        q_desired: asked.q_desired,
        hydraulics: asked.hydraulics,
        // Teleop checks no work cell: no clearance to report.
        clearance_m: f64::NAN,
        ..evaluate_state(machine, &chain, t, moving)
    }
}

pub(super) fn plugin(app: &mut App) {
    app.init_resource::<Gauges>()
        .add_systems(Update, update_gauges.in_set(AppSystems::Gauges));
}

/// Where the gauges' values come from: the plan and its what-if at the playback time, or teleop's
/// last step (the mode and teleop are absent in tests that leave the controller out), and the
/// planning options (the cross-over setting teleop drives with).
#[derive(SystemParam)]
struct GaugeSources<'w> {
    active: Res<'w, ActivePlan>,
    what_if: Res<'w, WhatIf>,
    playback: Res<'w, Playback>,
    mode: Option<Res<'w, ControlMode>>,
    teleop: Option<Res<'w, Teleop>>,
    planner: Res<'w, Planner>,
}

fn update_gauges(
    sources: GaugeSources,
    machine: Res<MachineRes>,
    path: Res<TaughtPath>,
    mut driven: Local<CrossoverMachine>,
    mut gauges: ResMut<Gauges>,
) {
    let GaugeSources {
        active,
        what_if,
        playback,
        mode,
        teleop,
        planner,
    } = sources;
    let live = mode.is_some_and(|m| *m == ControlMode::Teleop);
    let reading = match (&active.plan, &what_if.current) {
        _ if live => teleop
            .as_ref()
            .and_then(|tp| tp.last.as_ref().map(|step| (tp.t, step)))
            .map(|(t, step)| {
                let s = teleop_sample(
                    driven.get(&machine.0, planner.options.crossover),
                    t,
                    step,
                    path.payload_kg,
                );
                GaugeReading {
                    live: true,
                    ..GaugeReading::of(t, path.payload_kg, false, &s, f64::NAN)
                }
            }),
        // The what-if's samples are the plan's, re-evaluated at the same times
        // (`Plan::evaluate_with_payload`): the plan's `sample_at` picks the index.
        (Some(plan), Some(w)) => {
            let at = plan.sample_at(playback.t);
            plan.samples()
                .iter()
                .position(|s| std::ptr::eq(s, at))
                .and_then(|i| w.samples.get(i))
                .map(|s| GaugeReading::of(playback.t, w.payload_kg, true, s, w.lambda))
        }
        (Some(plan), None) => Some(GaugeReading::of(
            playback.t,
            plan.payload_kg,
            false,
            plan.sample_at(playback.t),
            active.lambda,
        )),
        _ => None,
    };
    if gauges.reading != reading {
        gauges.reading = reading;
    }
}

//! The thesis's demonstrations of the steady-state actuator model (Sec. 3.2.1, Figs. 3.7–3.25):
//! one-link (boom), two-link with priority (swing and stick) and three-link motions along the
//! trigonometric series of eq. (3.24), at payloads 0, 500 and 1000 kg, evaluated sample by
//! sample through the same hydraulics as every plan ([`planner::evaluate_state`]).
//!
//! What the text leaves open, and our choice:
//! - the coefficients a_n of eq. (3.24) (k = 4 terms): the series already meets θ(0) = θ_i,
//!   θ(T) = θ_f and θ̈(0) = θ̈(T) = 0; rest at both ends (θ̇ = 0) leaves two free coefficients,
//!   chosen to minimise ∫θ̈² dt = Σ a_n² / (2T): a_1 = a_3 = 0, a_2 = −8πΔ/(5T),
//!   a_4 = −4πΔ/(5T), Δ = θ_f − θ_i; the peak velocity is then 1.6 Δ/T, at t = T/2;
//! - the motion time T: one joint peaks at the "slow motion of 10 deg/s" the text names, so
//!   T = 1.6 Δ / 10°/s for that joint's Δ: in the two-link demonstration the stick, whose valve
//!   the sentence is about ("even for providing the flow required to realize a slow motion of
//!   10 deg/s, the stick valve has to be fully opened", Fig. 3.17), the swing then peaking at
//!   20°/s; in the others the joint that moves farthest;
//! - the joints a demonstration does not name: held at the three-link start pose
//!   (swing 0°, boom −27°, stick −85°), so every demonstration starts from the same pose.
//!
//! [`planner::evaluate_state`]: crate::planner::evaluate_state

use std::f64::consts::PI;
use std::io::Write;

use crate::kinematics::Joints;
use crate::machine::Machine;
use crate::planner::{Sample, evaluate_state};
use crate::spline::{JointState, Trajectory};

/// Number of terms k of the series (3.24), as the thesis chose.
pub const TERMS: usize = 4;
/// Payloads of the thesis's three-link tests (Figs. 3.24, 3.25) (kg).
pub const PAYLOADS_KG: [f64; 3] = [0.0, 500.0, 1000.0];
/// Peak speed of the joint that paces a demonstration, the "slow motion of 10 deg/s" of
/// Sec. 3.2.1 (deg/s).
pub const PEAK_SPEED_DEG_S: f64 = 10.0;

/// One joint's trajectory θ(t) = θ_i + Δ t/T + Σ a_n T/(n²π²) sin(nπt/T), eq. (3.24).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrigSeries {
    /// Start θ_i (rad).
    pub start: f64,
    /// Goal θ_f (rad).
    pub goal: f64,
    /// Motion time T (s).
    pub duration: f64,
    /// Coefficients a_1 … a_k (rad/s).
    pub a: [f64; TERMS],
}

impl TrigSeries {
    /// Rest-to-rest series of least ∫θ̈² (module header): a_2 = −8πΔ/(5T), a_4 = −4πΔ/(5T).
    pub fn rest_to_rest(start: f64, goal: f64, duration: f64) -> Self {
        let d = goal - start;
        Self {
            start,
            goal,
            duration,
            a: [
                0.0,
                -8.0 * PI * d / (5.0 * duration),
                0.0,
                -4.0 * PI * d / (5.0 * duration),
            ],
        }
    }

    /// θ, θ̇, θ̈ at time t, eq. (3.24) and its derivatives (t clamped to [0, T]).
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let big_t = self.duration;
        let t = t.clamp(0.0, big_t);
        let (mut p, mut v, mut a) = (
            self.start + (self.goal - self.start) * t / big_t,
            (self.goal - self.start) / big_t,
            0.0,
        );
        for (i, an) in self.a.iter().enumerate() {
            let n = (i + 1) as f64;
            let w = n * PI / big_t;
            p += an * big_t / (n * n * PI * PI) * (w * t).sin();
            v += an / (n * PI) * (w * t).cos();
            a -= an / big_t * (w * t).sin();
        }
        (p, v, a)
    }
}

/// One demonstration: a start and a goal pose joined by the series (3.24), and its time.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    /// Short name (`one-link`, `two-link`, `three-link`).
    pub name: &'static str,
    /// What it shows, with the thesis's figures.
    pub description: &'static str,
    /// Start pose [swing, boom, stick] (rad).
    pub start: Joints,
    /// Goal pose (rad).
    pub goal: Joints,
    /// Motion time T (s).
    pub duration_s: f64,
}

/// The three demonstrations of Sec. 3.2.1 with the joint ranges the text gives.
pub fn demos() -> [Demo; 3] {
    let deg = |q: [f64; 3]| q.map(f64::to_radians);
    let start = deg([0.0, -27.0, -85.0]);
    // `paced`: the joint that peaks at 10°/s; None for the one that moves farthest.
    let make = |name, description, goal: Joints, paced: Option<usize>| {
        let widest = (0..3).map(|j| (goal[j] - start[j]).abs()).fold(0.0, f64::max);
        let delta = paced.map_or(widest, |j| (goal[j] - start[j]).abs());
        Demo {
            name,
            description,
            start,
            goal,
            duration_s: 1.6 * delta / PEAK_SPEED_DEG_S.to_radians(),
        }
    };
    [
        make(
            "one-link",
            "Sec. 3.2.1 a), Figs. 3.7-3.11: the boom alone from -27 to 45 deg",
            deg([0.0, 45.0, -85.0]),
            None,
        ),
        make(
            "two-link",
            "Sec. 3.2.1 b), Figs. 3.14-3.19: swing 0 to 120 deg and stick -85 to -25 deg, swing before stick",
            deg([120.0, -27.0, -25.0]),
            Some(2),
        ),
        make(
            "three-link",
            "Sec. 3.2.1 c), Figs. 3.20-3.25: swing 0 to 120, boom -27 to 45, stick -85 to -25 deg",
            deg([120.0, 45.0, -25.0]),
            None,
        ),
    ]
}

impl Demo {
    /// The series of each joint (a still joint has Δ = 0, so it stays put).
    pub fn series(&self) -> [TrigSeries; 3] {
        std::array::from_fn(|j| TrigSeries::rest_to_rest(self.start[j], self.goal[j], self.duration_s))
    }

    /// θ, θ̇, θ̈ of all joints at time t, eq. (3.24).
    pub fn at(&self, t: f64) -> JointState {
        // The ends exactly as the rest-to-rest series gives them analytically, not as rounding
        // leaves Δ/T + Σ a_n/(nπ): a 1e-15 rad/s "motion" would open a valve.
        if t <= 0.0 || t >= self.duration_s {
            return JointState {
                pos: if t <= 0.0 { self.start } else { self.goal },
                ..JointState::default()
            };
        }
        let mut s = JointState::default();
        for (j, series) in self.series().iter().enumerate() {
            (s.pos[j], s.vel[j], s.acc[j]) = series.eval(t);
        }
        s
    }

    /// `samples` + 1 evenly spaced samples of the motion through the steady-state hydraulics at
    /// `payload_kg`: pressures, spools, available and desired flows, k (and the tip margin).
    pub fn evaluate(&self, machine: &Machine, payload_kg: f64, samples: usize) -> Vec<Sample> {
        let chain = machine.chain_with_payload(payload_kg.max(0.0));
        let n = samples.max(1);
        (0..=n)
            .map(|i| {
                let t = self.duration_s * i as f64 / n as f64;
                evaluate_state(machine, &chain, t, self.at(t))
            })
            .collect()
    }

    /// The demonstration as the planner's joint trajectory, for the app to play: the series
    /// sampled at `knots` equal times and joined by the 4-3-…-3-4 spline (App. B) over the same
    /// intervals. Both rest with zero acceleration at the ends; with 17 knots the spline stays
    /// within 0.01° of the series.
    pub fn trajectory(&self, knots: usize) -> Trajectory {
        let n = knots.max(3);
        let h = vec![self.duration_s / (n - 1) as f64; n - 1];
        let qs: Vec<Joints> = (0..n)
            .map(|i| self.at(self.duration_s * i as f64 / (n - 1) as f64).pos)
            .collect();
        Trajectory::new(&qs, &h)
    }
}

/// A demonstration ready for the app: a name, its payload, and the trajectory to play.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoPreset {
    /// `"<demo> <payload> kg"`, e.g. `three-link 500 kg`.
    pub name: String,
    /// The demonstration's description.
    pub description: String,
    /// Payload (kg).
    pub payload_kg: f64,
    /// The motion at the thesis's timing (not re-planned).
    pub trajectory: Trajectory,
}

/// Knots of each demonstration's spline in [`presets`]: close enough to the series to play it.
pub const PRESET_KNOTS: usize = 17;

/// Every demonstration at every payload of the thesis (3 × 3), as presets the app can play.
pub fn presets() -> Vec<DemoPreset> {
    demos()
        .iter()
        .flat_map(|d| {
            PAYLOADS_KG.iter().map(move |kg| DemoPreset {
                name: format!("{} {kg} kg", d.name),
                description: d.description.to_string(),
                payload_kg: *kg,
                trajectory: d.trajectory(PRESET_KNOTS),
            })
        })
        .collect()
}

/// Column names of [`write_csv`].
pub const CSV_COLUMNS: [&str; 33] = [
    "demo",
    "payload_kg",
    "t_s",
    "swing_deg",
    "boom_deg",
    "stick_deg",
    "swing_vel_deg_s",
    "boom_vel_deg_s",
    "stick_vel_deg_s",
    "swing_torque_nm",
    "boom_torque_nm",
    "stick_torque_nm",
    "p1_mpa",
    "p2_mpa",
    "p_stick_supply_mpa",
    "p_in_swing_mpa",
    "p_out_swing_mpa",
    "p_in_boom_mpa",
    "p_out_boom_mpa",
    "p_in_stick_mpa",
    "p_out_stick_mpa",
    "spool_swing",
    "spool_boom",
    "spool_stick",
    "q_swing_lpm",
    "q_boom_lpm",
    "q_stick_lpm",
    "q_need_lpm",
    "q_available_lpm",
    "q_pump_lpm",
    "k1",
    "k2",
    "k",
];

const LPM: f64 = 60_000.0;

/// One demonstration run: which demo, which payload, its samples.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoRun {
    /// The demonstration's name.
    pub demo: &'static str,
    /// Payload (kg).
    pub payload_kg: f64,
    /// Its samples.
    pub samples: Vec<Sample>,
}

/// Every demonstration at every payload, `samples` + 1 samples each (Figs. 3.7–3.25).
pub fn run_all(machine: &Machine, samples: usize) -> Vec<DemoRun> {
    demos()
        .iter()
        .flat_map(|d| {
            PAYLOADS_KG.iter().map(move |kg| DemoRun {
                demo: d.name,
                payload_kg: *kg,
                samples: d.evaluate(machine, *kg, samples),
            })
        })
        .collect()
}

/// Writes runs as CSV ([`CSV_COLUMNS`]; degrees, MPa, L/min as the names say).
pub fn write_csv(runs: &[DemoRun], mut w: impl Write) -> std::io::Result<()> {
    writeln!(w, "{}", CSV_COLUMNS.join(","))?;
    for r in runs {
        for s in &r.samples {
            let h = &s.hydraulics;
            let v = &h.valves;
            let d = |x: f64| x.to_degrees();
            let nums = [
                s.t,
                d(s.state.pos[0]),
                d(s.state.pos[1]),
                d(s.state.pos[2]),
                d(s.state.vel[0]),
                d(s.state.vel[1]),
                d(s.state.vel[2]),
                s.torque[0],
                s.torque[1],
                s.torque[2],
                h.p1 / 1e6,
                h.p2 / 1e6,
                h.p_stick_supply / 1e6,
                v[0].p_in / 1e6,
                v[0].p_out / 1e6,
                v[1].p_in / 1e6,
                v[1].p_out / 1e6,
                v[2].p_in / 1e6,
                v[2].p_out / 1e6,
                v[0].spool,
                v[1].spool,
                v[2].spool,
                s.q_desired[0] * LPM,
                s.q_desired[1] * LPM,
                s.q_desired[2] * LPM,
                h.q_need * LPM,
                h.q_available * LPM,
                h.q_pump * LPM,
                h.k1,
                h.k2,
                h.k,
            ];
            let cells: Vec<String> = nums.iter().map(|x| format!("{x:.9}")).collect();
            writeln!(w, "{},{},{}", r.demo, r.payload_kg, cells.join(","))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn series_is_eq_3_24_with_its_derivatives() {
        let s = TrigSeries {
            start: 0.3,
            goal: 1.2,
            duration: 7.0,
            a: [0.05, -0.2, 0.07, -0.1],
        };
        for t in [0.0, 1.3, 3.5, 6.1, 7.0] {
            // Eq. (3.24) written out term by term.
            let mut want = 0.3 + 0.9 * t / 7.0;
            for (i, an) in s.a.iter().enumerate() {
                let n = (i + 1) as f64;
                want += an * 7.0 / (n * n * PI * PI) * (n * PI * t / 7.0).sin();
            }
            let (p, v, a) = s.eval(t);
            assert_relative_eq!(p, want, epsilon = 1e-14);
            // Derivatives by central differences (one-sided at the ends).
            let h = 1e-5;
            let (lo, hi) = ((t - h).max(0.0), (t + h).min(7.0));
            let fd_v = (s.eval(hi).0 - s.eval(lo).0) / (hi - lo);
            let fd_a = (s.eval(hi).1 - s.eval(lo).1) / (hi - lo);
            assert_relative_eq!(v, fd_v, epsilon = 1e-8);
            assert_relative_eq!(a, fd_a, epsilon = 1e-6);
        }
    }

    #[test]
    fn demos_rest_at_both_ends_and_peak_at_ten_degrees_per_second() {
        for d in demos() {
            let (a, b) = (d.at(0.0), d.at(d.duration_s));
            for j in 0..3 {
                assert_relative_eq!(a.pos[j], d.start[j], epsilon = 1e-12);
                assert_relative_eq!(b.pos[j], d.goal[j], epsilon = 1e-12);
                for s in [a, b] {
                    assert!(
                        s.vel[j].abs() < 1e-12 && s.acc[j].abs() < 1e-12,
                        "{}: joint {j} not at rest",
                        d.name
                    );
                }
            }
            // The pacing joint (the stick in the two-link demonstration, else the fastest):
            // 1.6 Δ / T at mid-motion = 10 deg/s; no sample of it is faster.
            let paced = if d.name == "two-link" {
                2
            } else {
                (0..3)
                    .max_by(|&i, &j| {
                        (d.goal[i] - d.start[i])
                            .abs()
                            .total_cmp(&(d.goal[j] - d.start[j]).abs())
                    })
                    .unwrap()
            };
            let peak = d.at(d.duration_s / 2.0).vel[paced].abs();
            assert_relative_eq!(peak.to_degrees(), PEAK_SPEED_DEG_S, max_relative = 1e-12);
            let fastest = (0..=400)
                .map(|i| d.at(d.duration_s * i as f64 / 400.0).vel[paced].abs())
                .fold(0.0, f64::max);
            assert!(fastest <= peak * (1.0 + 1e-12));
        }
        // The ranges the text gives, in degrees.
        let [one, two, three] = demos();
        assert_eq!(one.goal.map(|v| v.to_degrees().round()), [0.0, 45.0, -85.0]);
        assert_eq!(two.goal.map(|v| v.to_degrees().round()), [120.0, -27.0, -25.0]);
        assert_eq!(three.start.map(|v| v.to_degrees().round()), [0.0, -27.0, -85.0]);
        assert_eq!(three.goal.map(|v| v.to_degrees().round()), [120.0, 45.0, -25.0]);
    }

    #[test]
    fn reported_flows_satisfy_the_circuits_flow_balance() {
        let m = Machine::bundled().unwrap();
        let runs = run_all(&m, 60);
        assert_eq!(runs.len(), 9);
        let lpm = |q: f64| q * LPM;
        let mut checked = 0;
        for r in &runs {
            for s in &r.samples {
                let h = &s.hydraulics;
                let [sw, bo, st] = h.valves;
                // Desired flows are the actuators' eq. (2.25) / (3.27).
                assert!(s.q_desired.iter().all(|q| *q >= 0.0));
                assert_relative_eq!(
                    h.q_need,
                    s.q_desired[1].max(s.q_desired[0] + s.q_desired[2]),
                    max_relative = 1e-12
                );
                if h.k < 1.0 {
                    continue; // saturated: the demand is not met, the balance is of scaled flows
                }
                checked += 1;
                let tol = 1e-6 * lpm(h.q_pump).max(1.0);
                // Pump 1: Q = Q_i + Q_e through the boom valve, eq. (3.12).
                assert!(
                    (lpm(h.q_pump) - lpm(s.q_desired[1] - bo.q_makeup + bo.q_bypass)).abs() < tol,
                    "{} {} kg t={}: boom line",
                    r.demo,
                    r.payload_kg,
                    s.t
                );
                // Pump 2: Q = Q_i1 + Q_e1 (3.25) at the swing valve, Q_e1 = Q_i2 + Q_e2 (3.31).
                assert!(
                    (lpm(h.q_pump) - lpm(s.q_desired[0] - sw.q_makeup + sw.q_bypass)).abs() < tol,
                    "{} t={}: swing {} vs {} + {}",
                    r.demo,
                    s.t,
                    lpm(h.q_pump),
                    lpm(s.q_desired[0] - sw.q_makeup),
                    lpm(sw.q_bypass)
                );
                assert!(
                    (lpm(sw.q_bypass) - lpm(s.q_desired[2] - st.q_makeup + st.q_bypass)).abs() < tol,
                    "{} t={}: stick",
                    r.demo,
                    s.t
                );
                // The pumps deliver what the summing pressure allows, eq. (3.23).
                assert_relative_eq!(h.q_pump, m.hydraulics.pump.flow(h.p1 + h.p2), max_relative = 1e-9);
                assert_relative_eq!(h.q_available, h.q_pump, max_relative = 1e-12);
            }
        }
        assert!(checked > 400, "only {checked} samples with the demand met");
        // Payload raises the summing pressure of the three-link motion (Fig. 3.25a).
        let sum = |r: &DemoRun| {
            r.samples
                .iter()
                .map(|s| s.hydraulics.p1 + s.hydraulics.p2)
                .fold(0.0, f64::max)
        };
        let three: Vec<&DemoRun> = runs.iter().filter(|r| r.demo == "three-link").collect();
        assert!(sum(three[0]) < sum(three[1]) && sum(three[1]) < sum(three[2]));
    }

    /// Largest stick spool of the two-link demonstration, and whether at that sample the flow
    /// the swing leaves, Q − Q_sw, is within 0.5 % of what the stick asks.
    fn two_link_stick_spool(m: &Machine) -> (f64, f64, f64) {
        let samples = demos()[1].evaluate(m, 0.0, 400);
        let w = samples
            .iter()
            .max_by(|a, b| a.hydraulics.valves[2].spool.total_cmp(&b.hydraulics.valves[2].spool))
            .unwrap();
        let left = w.hydraulics.q_pump - w.q_desired[0];
        (w.hydraulics.valves[2].spool, left, w.q_desired[2])
    }

    #[test]
    fn the_stick_valve_opens_fully_exactly_when_the_swing_leaves_it_no_more_than_it_asks() {
        // Fig. 3.17's claim, tested on the two-link demonstration (swing before stick, the stick
        // at 10 deg/s). By eqs. (3.31)-(3.34) the stick valve's open centre passes
        // Q_e2 = Q_e1 − Q_i2 with Q_e1 = Q − Q_sw, and its area is zero only at full stroke, so
        // the spool saturates where, and only where, Q − Q_sw ≤ Q_st: "the swing actuator draws
        // a greater fraction of the total flow and only the rest of it is delivered to the
        // stick".
        let bundled = Machine::bundled().unwrap();
        // The swing's n D_m as the thesis's V0' implies it (v_max = 40 deg/s at Q_max, eqs.
        // 3.48-3.50) instead of the published swing torque's.
        let mut slow_swing = bundled.clone();
        let sw = &mut slow_swing.hydraulics.swing;
        sw.displacement = bundled.hydraulics.pump.max_flow() / 40f64.to_radians() / sw.gear_ratio;
        for m in [&bundled, &slow_swing] {
            for s in demos()[1].evaluate(m, 0.0, 400) {
                let h = &s.hydraulics;
                if s.q_desired[2] <= 0.0 || h.k < 1.0 - 1e-9 {
                    continue;
                }
                let saturated = h.valves[2].spool >= 1.0 - 1e-9;
                let left = h.q_pump - s.q_desired[0];
                assert_eq!(
                    saturated,
                    left <= s.q_desired[2] * (1.0 + 1e-6),
                    "t = {}: spool {}, Q - Q_sw {} vs Q_st {} L/min",
                    s.t,
                    h.valves[2].spool,
                    left * LPM,
                    s.q_desired[2] * LPM
                );
            }
        }
        // With the thesis's slow swing the stick valve opens fully at 10 deg/s, as Fig. 3.17
        // shows; with the published swing torque (a faster swing, less flow for the same speed)
        // the swing leaves the stick more than it asks and the spool stays short of full stroke.
        let (spool, left, asks) = two_link_stick_spool(&slow_swing);
        assert!(spool >= 1.0 - 1e-9 && left <= asks * 1.005, "slow swing: spool {spool}");
        let (spool, left, asks) = two_link_stick_spool(&bundled);
        assert!(
            spool < 0.9 && left > 1.2 * asks,
            "bundled: spool {spool}, {left} vs {asks}"
        );
    }

    #[test]
    fn presets_play_the_series() {
        let p = presets();
        assert_eq!(p.len(), 9);
        for (preset, demo) in p
            .iter()
            .zip(demos().iter().flat_map(|d| std::iter::repeat_n(d.clone(), 3)))
        {
            assert_relative_eq!(preset.trajectory.duration(), demo.duration_s, max_relative = 1e-12);
            for i in 0..=200 {
                let t = demo.duration_s * i as f64 / 200.0;
                let (a, b) = (preset.trajectory.at(t), demo.at(t));
                for j in 0..3 {
                    assert!(
                        (a.pos[j] - b.pos[j]).abs().to_degrees() < 0.01,
                        "{}: joint {j} at t = {t}",
                        preset.name
                    );
                }
            }
        }
    }

    #[test]
    fn csv_has_a_row_per_sample_and_every_column() {
        let m = Machine::bundled().unwrap();
        let runs = vec![DemoRun {
            demo: "one-link",
            payload_kg: 500.0,
            samples: demos()[0].evaluate(&m, 500.0, 10),
        }];
        let mut out = Vec::new();
        write_csv(&runs, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 12);
        assert_eq!(lines[0].split(',').count(), CSV_COLUMNS.len());
        assert!(
            lines[1..]
                .iter()
                .all(|l| l.split(',').count() == CSV_COLUMNS.len() && l.starts_with("one-link,500,"))
        );
    }
}

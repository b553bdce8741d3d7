//! The score card of an operator's run (ours, not the thesis's): a recorded teleop run set
//! beside the planned optimum of the same path and payload (Ch. 4) — its time and the time of
//! each segment, how far the grapple strayed from the planned grapple path, and how the operator
//! used the circuit: the pumps short of the demand (k < 1, eqs. 3.8–3.11), relief valves open,
//! the tip-over margin (Sec. 5.2's constraint), lever reversals.
//!
//! [`RecordedRun`] + [`Optimum`] (from a [`Plan`]) + [`ScoreOptions`] → [`score`] → [`ScoreCard`].
//! Every figure is taken over the run's samples in time order, each sample's values held until
//! the next (sample and hold), with T = t_last − t_first:
//! - a knot is *passed* the first time, after the previous knot was passed, that the grapple is
//!   within `knot_tolerance_m` of it; the first knot at the run's start; the last knot at the
//!   run's end, if the run ends within the tolerance of it (the app ends a run there, at rest),
//!   so the segment times add up to T. A knot never passed leaves its two segments without a
//!   time, and the next knot is looked for after the last knot that was passed;
//! - the deviation of a sample is the grapple's distance to the nearest point of the planned
//!   grapple path (the polyline through the plan's samples), not to the planned point at the same
//!   time: the operator is judged on where the grapple went, the clock judges the rest. Its mean
//!   is over time (trapezoids), its largest over the samples;
//! - the saturated share is the time with the pumps saturated over T;
//! - relief events, tip-margin breaches and tip-overs count *entries*: a sample in that state
//!   whose predecessor was not (a run that starts in it counts one);
//! - a lever reversal is a lever pushed beyond the deadband on the other side from where it was
//!   last beyond it (trembling inside the deadband counts nothing);
//! - the optimum's time, the one T is set against (`optimal_time_s`, `ratio`), is the flown
//!   plan's arrival at the last knot where the optimum carries it ([`Optimum::flown_arrival_s`]:
//!   the plan flown through the dynamic twin, a time the machine reaches), else the plan's motion
//!   time; the card keeps both beside it (`optimum_flown_s`, `optimum_planned_s`). The segments
//!   are set against the plan's knot times, which the twin does not time on the way.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::hydraulics::Hydraulics;
use crate::kinematics::Joints;
use crate::path::{distance, distance_to_polyline};
use crate::planner::{Plan, PlanOptions};
use crate::teleop::TeleopStep;

/// One instant of a recorded operator run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RunSample {
    /// Run clock (s).
    pub t: f64,
    /// θ (rad).
    pub joints: Joints,
    /// The operator's lever commands, swing, boom, stick (−1 … 1).
    pub levers: [f64; 3],
    /// Grapple (end-effector) position (m), eq. (A.2).
    pub xyz: [f64; 3],
    /// Whether the pumps fall short of the levers' demand (k < 1, eqs. 3.8–3.11).
    pub pump_saturated: bool,
    /// Whether a relief valve is open (a pressure at its relief setting).
    pub relief_open: bool,
    /// Tip-over margin (`stability.rs`): 1 fully stable, 0 on a tipping line, negative tips.
    pub tip_margin: f64,
    /// Hydraulic power the pumps deliver, P1 Q + P2 Q (W), where the app knows it.
    pub pump_power_w: Option<f64>,
}

impl RunSample {
    /// A sample from one teleop step ([`crate::teleop::teleop_step`]) at run time `t`: saturated
    /// where the operator's desired flows exceed the pump flow (k < 1 of
    /// [`TeleopStep::k_factors`]), relief open where a pump pressure reaches the main relief
    /// setting, pump power (P1 + P2) Q from the forward solve.
    pub fn from_teleop(
        t: f64,
        step: &TeleopStep,
        levers: [f64; 3],
        xyz: [f64; 3],
        tip_margin: f64,
        hyd: &Hydraulics,
    ) -> Self {
        let c = &step.circuit;
        RunSample {
            t,
            joints: step.state.q,
            levers,
            xyz,
            pump_saturated: step.k_factors().2 < 1.0,
            relief_open: c.p1.max(c.p2) >= hyd.main_relief,
            tip_margin,
            pump_power_w: Some((c.p1 + c.p2) * c.q_pump),
        }
    }
}

/// An operator's run as the app records it: the samples, and what the fence code counted.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RecordedRun {
    /// The samples, in time order.
    pub samples: Vec<RunSample>,
    /// Times the grapple or a link crossed a virtual fence during the run.
    pub fence_breaches: usize,
}

/// The optimum a run is set against: the taught knots, when the plan passes each, and the
/// plan's grapple path.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Optimum {
    /// The knots the operator flies through (m): the taught ones.
    pub knots_xyz: Vec<[f64; 3]>,
    /// Time the plan passes each knot (s), from 0 to its duration.
    pub knot_times: Vec<f64>,
    /// The plan's grapple path (m), in time order.
    pub grapple_path: Vec<[f64; 3]>,
    /// When the plan, flown through the dynamic twin, arrives at the last knot (s; the twin's
    /// `Flight::arrival_time_s`); `None` where it was not flown or never arrives, and the plan's
    /// motion time stands.
    #[serde(default)]
    pub flown_arrival_s: Option<f64>,
}

impl Optimum {
    /// The optimum of a plan: its taught knots, [`Plan::knot_times`], its samples' grapple path.
    pub fn of_plan(plan: &Plan) -> Self {
        Optimum {
            knots_xyz: plan.taught_knots_xyz.clone(),
            knot_times: plan.knot_times().to_vec(),
            grapple_path: plan.samples().iter().map(|s| s.xyz).collect(),
            flown_arrival_s: None,
        }
    }

    /// This optimum with the flown plan's arrival at the last knot (s), or without one (`None`).
    pub fn with_flown_arrival(self, arrival_s: Option<f64>) -> Self {
        Optimum {
            flown_arrival_s: arrival_s,
            ..self
        }
    }

    /// Motion time of the optimum's plan (s): the time it passes the last knot.
    pub fn duration(&self) -> f64 {
        self.knot_times.last().copied().unwrap_or(0.0)
    }

    /// The time a run is set against (s): the flown arrival where known, else [`Self::duration`].
    pub fn target_time_s(&self) -> f64 {
        self.flown_arrival_s.unwrap_or_else(|| self.duration())
    }
}

/// How a run is judged; the defaults are the app's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScoreOptions {
    /// A knot is passed within this distance of it (m): about a grapple's opening, the app's
    /// arrival tolerance.
    pub knot_tolerance_m: f64,
    /// Tip-over margin below which a sample breaches (the planner's default least margin).
    pub min_tip_margin: f64,
    /// Lever stroke (fraction of full, 0 … 1) within which a lever counts as neutral for
    /// reversals.
    pub lever_deadband: f64,
}

impl Default for ScoreOptions {
    fn default() -> Self {
        ScoreOptions {
            knot_tolerance_m: 0.25,
            min_tip_margin: PlanOptions::default().min_tip_margin.unwrap_or(0.0),
            lever_deadband: 0.1,
        }
    }
}

/// One segment of the run, knot to knot, beside the plan's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SegmentScore {
    /// Knot the segment starts at (from 0).
    pub from_knot: usize,
    /// Knot it ends at: `from_knot + 1`.
    pub to_knot: usize,
    /// The operator's time between passing the two knots (s); `None` where either was not passed.
    pub time_s: Option<f64>,
    /// The plan's time between the two knots (s).
    pub optimal_time_s: f64,
    /// `time_s / optimal_time_s`.
    pub ratio: Option<f64>,
}

/// The score card of one run against the optimum (definitions in the module's header).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScoreCard {
    /// The run's time T (s).
    pub time_s: f64,
    /// The optimum's time (s): the flown plan's arrival where known, else the plan's motion time
    /// ([`Optimum::target_time_s`]).
    pub optimal_time_s: f64,
    /// T over the optimum's time: 1 is optimal, 1.5 half as long again.
    pub ratio: f64,
    /// The plan's motion time (s), beside the optimum's time; `None` in cards scored before it
    /// was kept, whose `optimal_time_s` is the plan's.
    #[serde(default)]
    pub optimum_planned_s: Option<f64>,
    /// The flown plan's arrival at the last knot (s), where the optimum carries it; then it is
    /// `optimal_time_s`.
    #[serde(default)]
    pub optimum_flown_s: Option<f64>,
    /// Whether the run ended within the knot tolerance of the last knot.
    pub arrived: bool,
    /// Time each knot was passed (s from the run's start); `None` where it was not.
    pub knot_pass_s: Vec<Option<f64>>,
    /// Each segment's time beside the plan's.
    pub segments: Vec<SegmentScore>,
    /// Mean distance of the grapple from the planned grapple path over time (m).
    pub mean_deviation_m: f64,
    /// Largest distance of the grapple from the planned grapple path (m).
    pub max_deviation_m: f64,
    /// Share of T the pumps were saturated (0 … 1).
    pub saturated_share: f64,
    /// Times a relief valve opened.
    pub relief_events: usize,
    /// Times the tip-over margin fell below `options.min_tip_margin`.
    pub tip_margin_breaches: usize,
    /// Times it fell below 0 (the machine would tip).
    pub tip_overs: usize,
    /// Least tip-over margin of the run.
    pub least_tip_margin: f64,
    /// Fence breaches, as the fence code counted them.
    pub fence_breaches: usize,
    /// Reversals of each lever, swing, boom, stick.
    pub lever_reversals: [usize; 3],
    /// Hydraulic energy the pumps delivered, ∫ power dt (J, trapezoids); `None` unless every
    /// sample has its power.
    pub energy_j: Option<f64>,
    /// The options the run was judged with.
    pub options: ScoreOptions,
}

/// The CSV columns of [`ScoreCard::to_csv`], one row per segment then one of totals:
/// `row` (`segment` or `total`), `from_knot`, `to_knot`, `time_s` (empty for a segment not
/// flown), `optimal_time_s`, `ratio` (time over optimal time), then on the total row only:
/// `mean_deviation_m`, `max_deviation_m`, `saturated_share` (0 … 1), `relief_events`,
/// `tip_margin_breaches`, `tip_overs`, `fence_breaches`, `lever_reversals` (all three levers),
/// `energy_j` (empty where unknown), `optimum_planned_s` (the plan's motion time),
/// `optimum_flown_s` (the flown plan's arrival, empty where unknown). A segment's
/// `optimal_time_s` is the plan's; the total's is the optimum's time, the flown arrival where
/// known.
pub const CSV_COLUMNS: &str = "row,from_knot,to_knot,time_s,optimal_time_s,ratio,mean_deviation_m,max_deviation_m,saturated_share,relief_events,tip_margin_breaches,tip_overs,fence_breaches,lever_reversals,energy_j,optimum_planned_s,optimum_flown_s";

impl ScoreCard {
    /// The card as pretty JSON (the serde field names are the keys).
    pub fn to_json(&self) -> String {
        // A card holds numbers, options and vectors only: serializing it cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// The card as CSV with the header [`CSV_COLUMNS`].
    pub fn to_csv(&self) -> String {
        let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
        let mut out = format!("{CSV_COLUMNS}\n");
        for s in &self.segments {
            out += &format!(
                "segment,{},{},{},{},{},,,,,,,,,,,\n",
                s.from_knot,
                s.to_knot,
                opt(s.time_s),
                s.optimal_time_s,
                opt(s.ratio)
            );
        }
        out += &format!(
            "total,0,{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            self.knot_pass_s.len().saturating_sub(1),
            self.time_s,
            self.optimal_time_s,
            self.ratio,
            self.mean_deviation_m,
            self.max_deviation_m,
            self.saturated_share,
            self.relief_events,
            self.tip_margin_breaches,
            self.tip_overs,
            self.fence_breaches,
            self.lever_reversals.iter().sum::<usize>(),
            opt(self.energy_j),
            opt(self.optimum_planned_s),
            opt(self.optimum_flown_s)
        );
        out
    }
}

fn bad(reason: String) -> Error {
    Error::BadRun { reason }
}

/// Checks the run and the optimum are scorable: two samples or more, finite, time never running
/// backwards and not standing still overall; an optimum with a time for each of two knots or more.
fn check(run: &RecordedRun, optimum: &Optimum) -> Result<()> {
    if run.samples.len() < 2 {
        return Err(bad(format!("it has {} sample(s), two are needed", run.samples.len())));
    }
    for (i, s) in run.samples.iter().enumerate() {
        let numbers = [s.t, s.tip_margin]
            .into_iter()
            .chain(s.xyz)
            .chain(s.joints)
            .chain(s.levers);
        if numbers.chain(s.pump_power_w).any(|v| !v.is_finite()) {
            return Err(bad(format!("sample {i} has a number that is not finite")));
        }
        if i > 0 && s.t < run.samples[i - 1].t {
            return Err(bad(format!(
                "sample {i} at {} s comes before sample {} at {} s",
                s.t,
                i - 1,
                run.samples[i - 1].t
            )));
        }
    }
    let (first, last) = (run.samples[0].t, run.samples[run.samples.len() - 1].t);
    if !(last > first) {
        return Err(bad(format!("it lasts no time (from {first} s to {last} s)")));
    }
    let n = optimum.knots_xyz.len();
    if n < 2 || optimum.knot_times.len() != n {
        return Err(bad(format!(
            "the optimum has {n} knot(s) and {} knot time(s); it needs two or more, a time for each",
            optimum.knot_times.len()
        )));
    }
    let points = optimum.knots_xyz.iter().chain(&optimum.grapple_path).flatten();
    if points.chain(&optimum.knot_times).any(|v| !v.is_finite()) {
        return Err(bad("the optimum has a number that is not finite".to_string()));
    }
    if let Some(k) = (1..n).find(|&k| optimum.knot_times[k] < optimum.knot_times[k - 1]) {
        return Err(bad(format!("the optimum passes knot {k} before knot {}", k - 1)));
    }
    if optimum.grapple_path.is_empty() || !(optimum.duration() > 0.0) {
        return Err(bad("the optimum has no grapple path or no motion time".to_string()));
    }
    if let Some(t) = optimum.flown_arrival_s
        && !(t.is_finite() && t > 0.0)
    {
        return Err(bad(format!(
            "the optimum's flown arrival is {t} s; it needs a positive time, or none where the plan was not flown"
        )));
    }
    Ok(())
}

/// Entries into a state along the samples: those in it whose predecessor was not.
fn entries(samples: &[RunSample], into: impl Fn(&RunSample) -> bool) -> usize {
    let mut before = false;
    let mut count = 0;
    for s in samples {
        let now = into(s);
        if now && !before {
            count += 1;
        }
        before = now;
    }
    count
}

/// The score card of `run` against `optimum` (definitions in the module's header).
pub fn score(run: &RecordedRun, optimum: &Optimum, options: &ScoreOptions) -> Result<ScoreCard> {
    check(run, optimum)?;
    let s = &run.samples;
    let t0 = s[0].t;
    let time_s = s[s.len() - 1].t - t0;
    let n = optimum.knots_xyz.len();
    let tol = options.knot_tolerance_m;

    // Knot passing, in order.
    let mut pass: Vec<Option<f64>> = vec![None; n];
    pass[0] = Some(0.0);
    let mut from = 0;
    for (k, knot) in optimum.knots_xyz.iter().enumerate().take(n - 1).skip(1) {
        if let Some(i) = (from..s.len()).find(|&i| distance(&s[i].xyz, knot) <= tol) {
            pass[k] = Some(s[i].t - t0);
            from = i;
        }
    }
    let arrived = distance(&s[s.len() - 1].xyz, &optimum.knots_xyz[n - 1]) <= tol;
    if arrived {
        pass[n - 1] = Some(time_s);
    }
    let segments = (0..n - 1)
        .map(|k| {
            let optimal_time_s = optimum.knot_times[k + 1] - optimum.knot_times[k];
            let time_s = pass[k].zip(pass[k + 1]).map(|(a, b)| b - a);
            SegmentScore {
                from_knot: k,
                to_knot: k + 1,
                time_s,
                optimal_time_s,
                ratio: time_s.filter(|_| optimal_time_s > 0.0).map(|t| t / optimal_time_s),
            }
        })
        .collect();

    // Deviation from the planned grapple path, and the time-weighted shares.
    let dev: Vec<f64> = s
        .iter()
        .map(|x| distance_to_polyline(&x.xyz, &optimum.grapple_path))
        .collect();
    let max_deviation_m = dev.iter().copied().fold(0.0, f64::max);
    let mut mean = 0.0;
    let mut saturated = 0.0;
    for i in 0..s.len() - 1 {
        let dt = s[i + 1].t - s[i].t;
        mean += 0.5 * (dev[i] + dev[i + 1]) * dt;
        if s[i].pump_saturated {
            saturated += dt;
        }
    }
    let energy_j = s
        .windows(2)
        .map(|w| Some(0.5 * (w[0].pump_power_w? + w[1].pump_power_w?) * (w[1].t - w[0].t)))
        .sum::<Option<f64>>();

    // Lever reversals beyond the deadband.
    let mut lever_reversals = [0; 3];
    for j in 0..3 {
        let mut side = 0.0;
        for x in s {
            let v = x.levers[j];
            if v.abs() > options.lever_deadband {
                if side != 0.0 && v.signum() != side {
                    lever_reversals[j] += 1;
                }
                side = v.signum();
            }
        }
    }

    let optimal_time_s = optimum.target_time_s();
    Ok(ScoreCard {
        time_s,
        optimal_time_s,
        ratio: time_s / optimal_time_s,
        optimum_planned_s: Some(optimum.duration()),
        optimum_flown_s: optimum.flown_arrival_s,
        arrived,
        knot_pass_s: pass,
        segments,
        mean_deviation_m: mean / time_s,
        max_deviation_m,
        saturated_share: saturated / time_s,
        relief_events: entries(s, |x| x.relief_open),
        tip_margin_breaches: entries(s, |x| x.tip_margin < options.min_tip_margin),
        tip_overs: entries(s, |x| x.tip_margin < 0.0),
        least_tip_margin: s.iter().map(|x| x.tip_margin).fold(f64::INFINITY, f64::min),
        fence_breaches: run.fence_breaches,
        lever_reversals,
        energy_j,
        options: *options,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// An L-shaped optimum: (0,0,0) → (2,0,0) at 2 s → (2,2,0) at 5 s, its grapple path the two legs.
    fn l_optimum() -> Optimum {
        let knots = vec![[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 2.0, 0.0]];
        Optimum {
            knot_times: vec![0.0, 2.0, 5.0],
            grapple_path: knots.clone(),
            knots_xyz: knots,
            flown_arrival_s: None,
        }
    }

    /// A scripted run along the L whose figures are worked out by hand in the test below.
    fn scripted_run() -> RecordedRun {
        // t, grapple, saturated, relief, tip margin, levers, pump power (W).
        type Row = (f64, [f64; 3], bool, bool, f64, [f64; 3], f64);
        let rows: [Row; 6] = [
            (0.0, [0.0, 0.0, 0.0], false, false, 0.5, [0.0, 0.2, -1.0], 0.0),
            (1.0, [1.0, 0.1, 0.0], true, true, 0.05, [0.5, 0.2, 1.0], 100.0),
            (2.0, [2.1, 0.0, 0.0], true, false, 0.2, [0.05, 0.2, -1.0], 100.0),
            (3.0, [2.0, 1.0, 0.3], false, true, -0.1, [-0.05, 0.2, 0.0], 200.0),
            (4.0, [2.0, 2.0, 0.0], false, true, 0.08, [-0.5, 0.2, 0.0], 0.0),
            (6.0, [2.0, 2.1, 0.0], true, false, 0.5, [0.3, 0.2, 0.0], 0.0),
        ];
        RecordedRun {
            samples: rows
                .iter()
                .map(|&(t, xyz, sat, relief, tip, levers, power)| RunSample {
                    t,
                    joints: [0.0; 3],
                    levers,
                    xyz,
                    pump_saturated: sat,
                    relief_open: relief,
                    tip_margin: tip,
                    pump_power_w: Some(power),
                })
                .collect(),
            fence_breaches: 3,
        }
    }

    #[test]
    fn a_scripted_runs_card_matches_the_hand_computed_figures() {
        let opts = ScoreOptions {
            knot_tolerance_m: 0.25,
            min_tip_margin: 0.1,
            lever_deadband: 0.1,
        };
        let c = score(&scripted_run(), &l_optimum(), &opts).unwrap();
        // T = 6 s against 5 s.
        assert_relative_eq!(c.time_s, 6.0, epsilon = 1e-12);
        assert_relative_eq!(c.optimal_time_s, 5.0, epsilon = 1e-12);
        assert_relative_eq!(c.ratio, 1.2, epsilon = 1e-12);
        // Knot 1 is first within 0.25 m at t = 2 (0.1 m off; at t = 1 it is 1.005 m off); the
        // run ends 0.1 m from knot 2: arrived, passed at T.
        assert!(c.arrived);
        assert_eq!(c.knot_pass_s, vec![Some(0.0), Some(2.0), Some(6.0)]);
        assert_relative_eq!(c.segments[0].time_s.unwrap(), 2.0, epsilon = 1e-12);
        assert_relative_eq!(c.segments[0].ratio.unwrap(), 1.0, epsilon = 1e-12);
        assert_relative_eq!(c.segments[1].time_s.unwrap(), 4.0, epsilon = 1e-12);
        assert_relative_eq!(c.segments[1].optimal_time_s, 3.0, epsilon = 1e-12);
        assert_relative_eq!(c.segments[1].ratio.unwrap(), 4.0 / 3.0, epsilon = 1e-12);
        // Deviations 0, 0.1, 0.1, 0.3, 0, 0.1 m; over time (trapezoids)
        // 0.05 + 0.1 + 0.2 + 0.15 + 0.1 = 0.6 m s over 6 s.
        assert_relative_eq!(c.max_deviation_m, 0.3, epsilon = 1e-12);
        assert_relative_eq!(c.mean_deviation_m, 0.1, epsilon = 1e-12);
        // Saturated from 1 s to 3 s (the last sample's flag holds for no time): 2 s of 6.
        assert_relative_eq!(c.saturated_share, 1.0 / 3.0, epsilon = 1e-12);
        // Relief opens at 1 s and again at 3 s (held through 4 s): two events.
        assert_eq!(c.relief_events, 2);
        // Below 0.1 at 1 s, and from 3 s through 4 s: two breaches; below 0 once; least −0.1.
        assert_eq!(c.tip_margin_breaches, 2);
        assert_eq!(c.tip_overs, 1);
        assert_relative_eq!(c.least_tip_margin, -0.1, epsilon = 1e-12);
        assert_eq!(c.fence_breaches, 3);
        // Swing + (0.5), inside the deadband twice, − (−0.5), + (0.3): two reversals; boom held;
        // stick −, +, −: two.
        assert_eq!(c.lever_reversals, [2, 0, 2]);
        // ∫ power: 50 + 100 + 150 + 100 + 0 = 400 J.
        assert_relative_eq!(c.energy_j.unwrap(), 400.0, epsilon = 1e-9);
    }

    #[test]
    fn a_knot_never_reached_leaves_its_segments_untimed_and_energy_needs_every_power() {
        let mut run = scripted_run();
        // The grapple never comes within 0.25 m of knot 1.
        run.samples[2].xyz = [2.0, 0.5, 0.0];
        run.samples[3].pump_power_w = None;
        let c = score(&run, &l_optimum(), &ScoreOptions::default()).unwrap();
        assert_eq!(c.knot_pass_s, vec![Some(0.0), None, Some(6.0)]);
        assert!(c.segments.iter().all(|s| s.time_s.is_none() && s.ratio.is_none()));
        assert_eq!(c.energy_j, None);
        // Stopped short of the last knot: not arrived, the last segment untimed.
        let mut short = scripted_run();
        short.samples.pop();
        short.samples.pop();
        short.samples.push(RunSample {
            t: 5.0,
            xyz: [2.0, 1.5, 0.0],
            ..short.samples[3]
        });
        let c = score(&short, &l_optimum(), &ScoreOptions::default()).unwrap();
        assert!(!c.arrived);
        assert_eq!(c.knot_pass_s[2], None);
        assert!(c.segments[1].time_s.is_none());
        assert_relative_eq!(c.time_s, 5.0, epsilon = 1e-12);
    }

    #[test]
    fn the_card_round_trips_through_json_and_its_csv_has_a_row_per_segment_and_totals() {
        let c = score(&scripted_run(), &l_optimum(), &ScoreOptions::default()).unwrap();
        let back: ScoreCard = serde_json::from_str(&c.to_json()).unwrap();
        assert_eq!(back, c);
        let csv = c.to_csv();
        let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
        let width = CSV_COLUMNS.split(',').count();
        assert_eq!(rows[0].join(","), CSV_COLUMNS);
        assert_eq!(rows.len(), 1 + c.segments.len() + 1);
        assert!(rows.iter().all(|r| r.len() == width));
        let total = &rows[rows.len() - 1];
        assert_eq!(total[0], "total");
        let col = |name: &str| CSV_COLUMNS.split(',').position(|c| c == name).unwrap();
        assert_relative_eq!(total[col("ratio")].parse::<f64>().unwrap(), c.ratio);
        assert_relative_eq!(total[col("max_deviation_m")].parse::<f64>().unwrap(), c.max_deviation_m);
        assert_eq!(total[col("lever_reversals")], "4");
        assert_relative_eq!(rows[2][col("time_s")].parse::<f64>().unwrap(), 4.0);
    }

    #[test]
    fn runs_that_cannot_be_scored_are_refused_naming_the_problem() {
        let o = l_optimum();
        let one = RecordedRun {
            samples: vec![RunSample::default()],
            fence_breaches: 0,
        };
        let mut back = scripted_run();
        back.samples[4].t = 2.5;
        let mut nan = scripted_run();
        nan.samples[1].xyz[0] = f64::NAN;
        for (run, needle) in [
            (one, "1 sample"),
            (back, "sample 4 at 2.5 s comes before sample 3"),
            (nan, "sample 1"),
        ] {
            let e = score(&run, &o, &ScoreOptions::default()).unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
        }
        let no_times = Optimum {
            knot_times: vec![0.0],
            ..l_optimum()
        };
        let backwards = Optimum {
            knot_times: vec![0.0, 3.0, 2.0],
            ..l_optimum()
        };
        let mut nan_path = l_optimum();
        nan_path.grapple_path[1][2] = f64::NAN;
        for o in [no_times, backwards, nan_path] {
            assert!(matches!(
                score(&scripted_run(), &o, &ScoreOptions::default()),
                Err(Error::BadRun { .. })
            ));
        }
    }

    #[test]
    fn a_flown_arrival_later_than_the_plan_is_the_cards_optimum_with_the_plans_time_beside_it() {
        let run = scripted_run();
        let planned = score(&run, &l_optimum(), &ScoreOptions::default()).unwrap();
        // Not flown: the plan's 5 s is the optimum.
        assert_relative_eq!(planned.optimal_time_s, 5.0, epsilon = 1e-12);
        assert_relative_eq!(planned.ratio, 6.0 / 5.0, epsilon = 1e-12);
        assert_eq!(planned.optimum_planned_s, Some(5.0));
        assert_eq!(planned.optimum_flown_s, None);
        // Flown, the machine arrives at 6 s: the 6 s run is then as fast as the machine.
        let flown_optimum = l_optimum().with_flown_arrival(Some(6.0));
        assert_relative_eq!(flown_optimum.target_time_s(), 6.0, epsilon = 1e-12);
        assert_relative_eq!(flown_optimum.duration(), 5.0, epsilon = 1e-12);
        let flown = score(&run, &flown_optimum, &ScoreOptions::default()).unwrap();
        assert_relative_eq!(flown.optimal_time_s, 6.0, epsilon = 1e-12);
        assert_relative_eq!(flown.ratio, 1.0, epsilon = 1e-12);
        assert_eq!(flown.optimum_planned_s, Some(5.0));
        assert_eq!(flown.optimum_flown_s, Some(6.0));
        // The segments keep the plan's knot times; every other figure is the run's own.
        assert_eq!(flown.segments, planned.segments);
        assert_eq!(flown.knot_pass_s, planned.knot_pass_s);
        assert_relative_eq!(flown.mean_deviation_m, planned.mean_deviation_m, epsilon = 1e-12);
        // The CSV's total row carries the optimum's time and both beside it.
        let csv = flown.to_csv();
        let total: Vec<&str> = csv.lines().last().unwrap().split(',').collect();
        let col = |name: &str| CSV_COLUMNS.split(',').position(|c| c == name).unwrap();
        assert_eq!(total[col("optimal_time_s")], "6");
        assert_eq!(total[col("ratio")], "1");
        assert_eq!(total[col("optimum_planned_s")], "5");
        assert_eq!(total[col("optimum_flown_s")], "6");
        let unflown_total = planned.to_csv().lines().last().unwrap().to_string();
        assert!(unflown_total.ends_with(",5,"), "{unflown_total}");
    }

    #[test]
    fn a_flown_arrival_that_is_no_time_is_refused_and_an_older_card_reads_without_one() {
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let o = l_optimum().with_flown_arrival(Some(t));
            let e = score(&scripted_run(), &o, &ScoreOptions::default()).unwrap_err();
            assert!(e.to_string().contains("flown arrival"), "{e}");
        }
        // A card stored before the flown arrival was kept: its keys absent, read as none.
        let c = score(&scripted_run(), &l_optimum(), &ScoreOptions::default()).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&c.to_json()).unwrap();
        let map = v.as_object_mut().unwrap();
        map.remove("optimum_planned_s");
        map.remove("optimum_flown_s");
        let old: ScoreCard = serde_json::from_value(v).unwrap();
        assert_eq!((old.optimum_planned_s, old.optimum_flown_s), (None, None));
        assert_relative_eq!(old.optimal_time_s, 5.0, epsilon = 1e-12);
        let mut o = serde_json::to_value(l_optimum()).unwrap();
        o.as_object_mut().unwrap().remove("flown_arrival_s");
        assert_eq!(serde_json::from_value::<Optimum>(o).unwrap().flown_arrival_s, None);
    }

    #[test]
    fn the_plans_own_motion_flown_as_a_run_scores_as_the_optimum() {
        use crate::{Knots, Machine, PlanRequest, Progress, plan};
        let m = Machine::bundled().unwrap();
        let req = PlanRequest::new(
            Knots::Joint(vec![[0.0, -0.3, -1.9], [0.5, 0.0, -1.5], [1.0, 0.3, -1.0]]),
            0.0,
        );
        let p = plan(&m, &req, &Progress::none()).unwrap();
        let o = Optimum::of_plan(&p);
        assert_relative_eq!(o.duration(), p.duration(), max_relative = 1e-9);
        let run = RecordedRun {
            samples: p
                .samples()
                .iter()
                .map(|s| RunSample {
                    t: s.t,
                    joints: s.state.pos,
                    xyz: s.xyz,
                    pump_saturated: s.hydraulics.k < 1.0,
                    tip_margin: s.tip_margin,
                    ..RunSample::default()
                })
                .collect(),
            fence_breaches: 0,
        };
        // The plan's samples hold every knot time, so a tight tolerance passes each knot there.
        let opts = ScoreOptions {
            knot_tolerance_m: 1e-6,
            ..ScoreOptions::default()
        };
        let c = score(&run, &o, &opts).unwrap();
        assert_relative_eq!(c.ratio, 1.0, max_relative = 1e-9);
        assert!(c.arrived);
        for s in &c.segments {
            assert_relative_eq!(s.ratio.unwrap(), 1.0, max_relative = 1e-6);
        }
        assert!(c.max_deviation_m < 1e-9, "{}", c.max_deviation_m);
        assert_eq!(c.tip_margin_breaches, 0);
    }

    #[test]
    fn a_teleop_step_at_full_swing_and_stick_is_a_saturated_sample_with_pump_power() {
        use crate::Machine;
        use crate::teleop::{TeleopState, teleop_step};
        let m = Machine::bundled().unwrap();
        let st = TeleopState {
            q: [0.0, 0.2, -1.3],
            qd: [0.0; 3],
        };
        let levers = [1.0, 0.0, 1.0];
        let step = teleop_step(&m.hydraulics, &m.kinematics, &m.chain, &st, levers, 0.05);
        let s = RunSample::from_teleop(1.5, &step, levers, m.forward(&step.state.q), 0.4, &m.hydraulics);
        assert!(s.pump_saturated);
        assert_eq!(s.levers, levers);
        assert!(s.pump_power_w.unwrap() > 0.0);
        let still = teleop_step(&m.hydraulics, &m.kinematics, &m.chain, &st, [0.0; 3], 0.05);
        let s = RunSample::from_teleop(0.0, &still, [0.0; 3], m.forward(&st.q), 0.4, &m.hydraulics);
        assert!(!s.pump_saturated && !s.relief_open);
    }
}

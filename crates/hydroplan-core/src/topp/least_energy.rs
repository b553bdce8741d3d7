//! The least-pump-energy timing of a path for a given duration (ours): a fixed-duration
//! parameterization s(t) on the grid of (T3), under the same limits as the time-optimal law
//! (the oracle of (T4) at both ends and the midpoint of every grid interval), minimizing the
//! pumps' hydraulic energy ∫ (P1 + P2) Q dt of the steady-state circuit (Sec. 3.2.1).
//!
//! **The graph.** At each grid point s_i the path speed takes one of a few levels,
//! ṡ_i = r ṡ_ref,i for r in a list of ratios, ṡ_ref the speeds of a reference law on the same
//! grid (the planner's optimal law; at r = 1/σ a level is that law uniformly stretched σ times,
//! so the stretched law is a path of the graph). An edge joins level a at s_i to level b at
//! s_{i+1} with s̈ = (x_b − x_a) / (2 Δ_i) constant on the interval (T3); it exists when that
//! s̈ is admissible at s_i, at the midpoint and at s_{i+1} ([`Limits::admits`]); it takes the time
//! τ = 2 Δ_i / (ṡ_a + ṡ_b) of (T7) and the energy τ (P_h,i + P_h,i+1) / 2, the pump power
//! (P1 + P2) Q at each end's operating point (a trapezoid in time).
//!
//! **Why time is a state.** The duration couples every interval, so the least energy at a fixed
//! T is not a shortest path on the graph. A Lagrange multiplier on time (minimize E + μ T, a
//! shortest path for each μ, μ bisected until T(μ) = T) reaches only the points of the lower
//! convex hull of the graph's (T, E) front, and on this circuit the front is not convex (the
//! open centres pass the flow the actuators do not take at about the load pressure, so energy
//! grows with time, unevenly; docs/method.md). So the time spent so far is the third coordinate
//! of the state, in buckets of width Δ: a cell (s_i, level, bucket) keeps the least energy of the
//! paths that reach it with their exact time, and one pass over the edges gives the least energy
//! of every duration up to the horizon at once. A path kept in a bucket in place of another of the same
//! bucket ends within Δ of where the other would have; the law returned for T is the cheapest
//! that ends in T's bucket ([`LeastEnergyLaw::duration`] says exactly when), so it hits T within
//! Δ (to the drift of those replacements, a few Δ at the worst).

use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Error, Result};
use crate::spline::Trajectory;

use super::law::TimeLaw;
use super::oracle::{Limits, PathPoint, SpoolHint, no_hint};

/// The buckets either side of a duration's own that [`EnergyGraph::for_durations`] looks in
/// when its own holds no path.
pub const BUCKET_REACH: usize = 3;

/// One edge of the graph: level `from` at s_i to level `to` at s_{i+1}, its time (s) and pump
/// energy (J).
#[derive(Debug, Clone, Copy)]
struct Edge {
    from: usize,
    to: usize,
    time: f64,
    energy: f64,
}

/// The speed levels of every grid point and the admissible edges between neighbours, with their
/// times and energies: built once, searched for every duration.
#[derive(Debug, Clone)]
pub struct EnergyGraph {
    s: Vec<f64>,
    /// ṡ² of each level at each grid point.
    levels: Vec<Vec<f64>>,
    /// The edges of each grid interval.
    edges: Vec<Vec<Edge>>,
    /// The speed ratios r of the levels, increasing (a moving point's level k is r_k ṡ_ref).
    ratios: Vec<f64>,
}

/// A path through the graph as a timing law, with its energy on the graph (J).
#[derive(Debug, Clone, PartialEq)]
pub struct LeastEnergyLaw {
    /// The law s(t), second order (T3).
    pub law: TimeLaw,
    /// The graph's energy of the law, Σ τ (P_h,i + P_h,i+1) / 2 (J).
    pub energy_j: f64,
}

impl LeastEnergyLaw {
    /// Its motion time T (s).
    pub fn duration(&self) -> f64 {
        self.law.duration()
    }
}

impl EnergyGraph {
    /// The graph on `grid` (at least one interval), the levels ṡ = r ṡ_ref for every ratio r > 0
    /// of `ratios`, ṡ_ref² = `reference_x` (one per grid point; where it is 0, as at a
    /// rest-to-rest law's ends, the one level 0), the edges' admissibility by `limits` (hydraulic:
    /// the energy is the circuit's).
    pub fn new(
        tr: &Trajectory,
        limits: &Limits,
        grid: &[f64],
        reference_x: &[f64],
        ratios: &[f64],
        cancel: &AtomicBool,
    ) -> Result<Self> {
        let Limits::Hydraulic { hyd, .. } = limits else {
            return Err(Error::BadOption {
                name: "box_limits",
                value: f64::NAN,
                reason: "the least-energy timing needs the hydraulic model (plain boxes have no pump power)",
            });
        };
        let n = grid.len().saturating_sub(1);
        if n < 1 || reference_x.len() != grid.len() {
            return Err(Error::BadOption {
                name: "grid",
                value: n as f64,
                reason: "needs at least one interval and one reference speed per grid point",
            });
        }
        if let Some(x) = reference_x.iter().find(|x| !(**x >= 0.0 && x.is_finite())) {
            return Err(Error::BadOption {
                name: "reference_x",
                value: *x,
                reason: "the reference speeds ṡ² must be finite and not negative",
            });
        }
        let mut r: Vec<f64> = ratios.iter().copied().filter(|r| *r > 0.0 && r.is_finite()).collect();
        r.sort_by(f64::total_cmp);
        r.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * *b);
        if r.is_empty() {
            return Err(Error::BadOption {
                name: "ratios",
                value: f64::NAN,
                reason: "needs at least one positive speed ratio",
            });
        }
        let levels: Vec<Vec<f64>> = reference_x
            .iter()
            .map(|&x| {
                if x > 0.0 {
                    r.iter().map(|r| x * r * r).collect()
                } else {
                    vec![0.0]
                }
            })
            .collect();
        let points: Vec<PathPoint> = grid.iter().map(|&s| limits.point(tr, s)).collect();
        let mids: Vec<PathPoint> = grid.windows(2).map(|w| limits.point(tr, 0.5 * (w[0] + w[1]))).collect();
        let hints: Vec<SpoolHint> = (0..2 * n + 1).map(|_| no_hint()).collect();
        let power = |p: &PathPoint, x: f64, u: f64| {
            let (d, _) = limits.hydraulic_demand(p, x, u);
            let op = hyd.operating_point(&d);
            (op.p1 + op.p2) * op.q_pump
        };
        let mut edges = Vec::with_capacity(n);
        for i in 0..n {
            if cancel.load(Ordering::Relaxed) {
                return Err(Error::Cancelled);
            }
            let (p, m, q) = (&points[i], &mids[i], &points[i + 1]);
            let ds = grid[i + 1] - grid[i];
            let mut out = Vec::new();
            for (a, &xa) in levels[i].iter().enumerate() {
                for (b, &xb) in levels[i + 1].iter().enumerate() {
                    let v = xa.sqrt() + xb.sqrt();
                    if !(v > 0.0) {
                        continue;
                    }
                    let u = (xb - xa) / (2.0 * ds);
                    let ok = limits.admits(p, xa, u, &hints[i])
                        && limits.admits(q, xb, u, &hints[i + 1])
                        && limits.admits(m, (xa + ds * u).max(0.0), u, &hints[n + 1 + i]);
                    if !ok {
                        continue;
                    }
                    let time = 2.0 * ds / v;
                    let energy = 0.5 * time * (power(p, xa, u) + power(q, xb, u));
                    out.push(Edge {
                        from: a,
                        to: b,
                        time,
                        energy,
                    });
                }
            }
            edges.push(out);
        }
        Ok(Self {
            s: grid.to_vec(),
            levels,
            edges,
            ratios: r,
        })
    }

    /// The time (s) and graph energy (J) of the path at ratio r at every point, the reference law
    /// run 1/r times slower on the graph's edges; `None` where r is not a level's ratio or one of
    /// its edges is inadmissible.
    pub fn uniform(&self, ratio: f64) -> Option<(f64, f64)> {
        let k = self.ratios.iter().position(|r| (r - ratio).abs() <= 1e-12 * ratio)?;
        let level = |i: usize| if self.levels[i].len() == 1 { 0 } else { k };
        let (mut time, mut energy) = (0.0, 0.0);
        for (i, edges) in self.edges.iter().enumerate() {
            let e = edges.iter().find(|e| e.from == level(i) && e.to == level(i + 1))?;
            time += e.time;
            energy += e.energy;
        }
        Some((time, energy))
    }

    /// How many grid points the graph has.
    pub fn grid_points(&self) -> usize {
        self.s.len()
    }

    /// How many edges the graph has.
    pub fn edge_count(&self) -> usize {
        self.edges.iter().map(Vec::len).sum()
    }

    /// The quickest path of the graph (the time-optimal law on its levels), `None` where none
    /// joins the ends.
    pub fn fastest(&self) -> Option<LeastEnergyLaw> {
        let n = self.edges.len();
        let mut time: Vec<Vec<f64>> = self.levels.iter().map(|l| vec![f64::INFINITY; l.len()]).collect();
        let mut back: Vec<Vec<usize>> = self.levels.iter().map(|l| vec![usize::MAX; l.len()]).collect();
        time[0].iter_mut().for_each(|c| *c = 0.0);
        for i in 0..n {
            for e in &self.edges[i] {
                let t = time[i][e.from] + e.time;
                if t < time[i + 1][e.to] {
                    time[i + 1][e.to] = t;
                    back[i + 1][e.to] = e.from;
                }
            }
        }
        let end = (0..time[n].len())
            .filter(|&b| time[n][b].is_finite())
            .min_by(|&a, &b| time[n][a].total_cmp(&time[n][b]))?;
        let mut levels = vec![0; n + 1];
        levels[n] = end;
        for i in (1..=n).rev() {
            levels[i - 1] = back[i][levels[i]];
        }
        self.law_of(&levels)
    }

    /// The law through the given level of every grid point, with its graph energy; `None` where
    /// an edge of it is missing.
    fn law_of(&self, levels: &[usize]) -> Option<LeastEnergyLaw> {
        let mut energy = 0.0;
        for (i, edges) in self.edges.iter().enumerate() {
            energy += edges
                .iter()
                .find(|e| e.from == levels[i] && e.to == levels[i + 1])?
                .energy;
        }
        let x: Vec<f64> = levels.iter().enumerate().map(|(i, &l)| self.levels[i][l]).collect();
        Some(LeastEnergyLaw {
            law: TimeLaw::from_grid(self.s.clone(), x)?,
            energy_j: energy,
        })
    }

    /// The least-energy law of each duration of `durations` (s), on time buckets of width
    /// max(durations) (1 + 1/`buckets`) / `buckets` (see the module header): the cheapest path that
    /// ends in the duration's bucket, or in the nearest within [`BUCKET_REACH`] buckets of it; the
    /// graph's quickest path for a duration at or below its time. An error where no path ends
    /// near a duration (beyond the slowest level).
    pub fn for_durations(&self, durations: &[f64], buckets: usize, cancel: &AtomicBool) -> Result<Vec<LeastEnergyLaw>> {
        let horizon = durations.iter().copied().fold(0.0, f64::max);
        let k_count = buckets.max(1);
        if !(horizon > 0.0 && horizon.is_finite()) || durations.iter().any(|d| !(*d > 0.0)) {
            return Err(Error::BadOption {
                name: "duration",
                value: horizon,
                reason: "every duration must be a positive number of seconds",
            });
        }
        let width = horizon * (1.0 + 1.0 / k_count as f64) / k_count as f64;
        let n = self.edges.len();
        let cells = |i: usize| self.levels[i].len() * k_count;
        // Exact time and least energy of each cell of the current layer; back pointers of all.
        let mut energy = vec![f64::INFINITY; cells(0)];
        let mut time = vec![0.0; cells(0)];
        for l in 0..self.levels[0].len() {
            energy[l * k_count] = 0.0;
        }
        let mut back: Vec<Vec<u32>> = Vec::with_capacity(n);
        for i in 0..n {
            if cancel.load(Ordering::Relaxed) {
                return Err(Error::Cancelled);
            }
            let mut e_next = vec![f64::INFINITY; cells(i + 1)];
            let mut t_next = vec![0.0; cells(i + 1)];
            let mut b_next = vec![u32::MAX; cells(i + 1)];
            for e in &self.edges[i] {
                for k in 0..k_count {
                    let from = e.from * k_count + k;
                    let c = energy[from];
                    if !c.is_finite() {
                        continue;
                    }
                    let t = time[from] + e.time;
                    let kb = (t / width) as usize;
                    if kb >= k_count {
                        continue;
                    }
                    let to = e.to * k_count + kb;
                    let c = c + e.energy;
                    if c < e_next[to] {
                        e_next[to] = c;
                        t_next[to] = t;
                        b_next[to] = from as u32;
                    }
                }
            }
            energy = e_next;
            time = t_next;
            back.push(b_next);
        }
        let fastest = self.fastest().ok_or_else(|| Error::Infeasible {
            reason: "no admissible path through the speed levels of the least-energy timing".into(),
        })?;
        durations
            .iter()
            .map(|&d| {
                if d <= fastest.duration() {
                    tracing::info!(
                        duration_s = d,
                        quickest_s = fastest.duration(),
                        "least-energy timing: the duration is quicker than the graph's quickest timing, which is taken"
                    );
                    return Ok(fastest.clone());
                }
                let own = (d / width) as usize;
                let end = (0..=BUCKET_REACH)
                    .flat_map(|r| [own.checked_sub(r), Some(own + r)])
                    .flatten()
                    .filter(|&k| k < k_count)
                    .find_map(|k| {
                        (0..self.levels[n].len())
                            .map(|l| l * k_count + k)
                            .filter(|&c| energy[c].is_finite())
                            .min_by(|&a, &b| energy[a].total_cmp(&energy[b]))
                    })
                    .ok_or(Error::BadOption {
                        name: "duration",
                        value: d,
                        reason: "no timing of the least-energy graph ends near it (beyond its slowest speed ratio?)",
                    })?;
                let mut levels = vec![0; n + 1];
                let mut cell = end;
                for i in (0..n).rev() {
                    levels[i + 1] = cell / k_count;
                    cell = back[i][cell] as usize;
                }
                levels[0] = cell / k_count;
                self.law_of(&levels).ok_or_else(|| Error::Infeasible {
                    reason: "the least-energy path stops inside the path".into(),
                })
            })
            .collect()
    }
}

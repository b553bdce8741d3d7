//! Route search (ours, after the thesis's Sec. 5.2, its first proposal for future work: generate
//! the possible paths between the start and the goal, test each with the planner, keep the
//! fastest): the fastest motion from a pick to a place through the work cell, not only the
//! fastest timing of a taught path.
//!
//! [`RouteRequest`] → [`route()`] → [`Route`]. The parts: [`roadmap`] (a joint-space lattice of
//! clear poses and clear straight segments), [`bound`] (the least time a path through given knots
//! can take, which orders the candidates and proves when to stop) and [`search`] (Yen's k
//! shortest simple paths, each candidate fully planned by [`crate::plan()`]). The best candidate
//! is then polished by the knot-tolerance search of [`crate::planner::tolerance`].
//!
//! What is proved: with [`Route::proved_best_on_roadmap`], no path of the roadmap at its
//! resolution, planned through its nodes, is faster than the route before the polish (each
//! candidate not planned has a bound at or above the best planned time). Not proved: that no
//! path off the roadmap (finer lattice, knots between nodes) is faster, nor that the planner's
//! own search over h_i found each candidate's global optimum.

pub mod bound;
pub mod roadmap;
pub mod search;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::collision::Cell;
use crate::error::{Error, Result};
use crate::fences::Fences;
use crate::kinematics::{JOINT_NAMES, Joints};
use crate::machine::Machine;
use crate::path::Knots;
use crate::planner::{Intervals, Plan, PlanRequest, Progress, plan, validate};

pub use bound::{edge_bound, joint_speed_bound, path_bound};
pub use roadmap::{Clearances, Lattice, Roadmap, SWING_PAD_DEG, knots_of};
pub use search::{RouteEvent, Searched, search_roadmap};

/// What to route: the start and the goal (the first and the last knot of `plan.knots`), the cell,
/// payload and options of `plan`, the lattice spacing, the search's time budget, and how far the
/// polish may move each inner knot of the route.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RouteRequest {
    /// The path whose ends are routed between, with the cell, payload and options every
    /// candidate is planned with (its intervals and knot tolerance are not used).
    pub plan: PlanRequest,
    /// Whether `plan.knots` is a taught path to plan first as a candidate (false for a bare
    /// start and goal).
    pub taught: bool,
    /// Lattice spacing R of every joint (deg).
    pub resolution_deg: f64,
    /// Time the search may take before it reports its best and the gap (s); the polish comes after.
    pub time_budget_s: f64,
    /// How far the polish may move each inner knot of the best route (m); 0 skips it.
    pub polish_tolerance_m: f64,
}

impl RouteRequest {
    /// A request to route between the ends of `plan`'s knots with the default resolution
    /// (15°), time budget (4 s) and polish (0.1 m), planning the knots first when `taught`.
    pub fn new(plan: PlanRequest, taught: bool) -> Self {
        Self {
            plan,
            taught,
            resolution_deg: 15.0,
            time_budget_s: 4.0,
            polish_tolerance_m: 0.1,
        }
    }
}

/// The fastest route found: its plan (after the polish), the route's knots before the polish, and
/// what the search knows of the rest.
#[derive(Debug, Clone)]
pub struct Route {
    /// The reported motion, after the polish; its `taught_knots_xyz` are the request's knots.
    pub plan: Plan,
    /// The best candidate's knots before the polish (m).
    pub route_knots_xyz: Vec<[f64; 3]>,
    /// Its joint knots (rad).
    pub route_knots_joint: Vec<Joints>,
    /// Its motion time before the polish (s).
    pub route_time_s: f64,
    /// The taught path's planned time (s): `None` where it is infeasible or none was given.
    pub taught_time_s: Option<f64>,
    /// The least time any roadmap candidate can have (s); equal to `route_time_s` when proved.
    pub lower_bound_s: f64,
    /// Candidates planned, the taught path included.
    pub candidates_planned: usize,
    /// Whether no roadmap candidate can beat the route before the polish.
    pub proved_best_on_roadmap: bool,
    /// Wall time of the whole route search, polish included (s).
    pub search_time_s: f64,
    /// Roadmap nodes (start and goal included) and edges.
    pub roadmap_size: (usize, usize),
}

/// Where route progress goes and how cancellation comes in, as [`Progress`] for a plan.
pub struct RouteProgress<'a> {
    /// Set to stop between two candidates (and inside a candidate's plan).
    pub cancel: &'a AtomicBool,
    /// Called after every candidate.
    pub on_event: &'a (dyn Fn(&RouteEvent) + Sync),
}

static NEVER: AtomicBool = AtomicBool::new(false);

impl RouteProgress<'static> {
    /// No reporting, no cancellation.
    pub fn none() -> Self {
        RouteProgress {
            cancel: &NEVER,
            on_event: &|_| {},
        }
    }
}

/// The lattice of [`roadmap`] for a route from `start` to `goal` at spacing `r` (rad): the
/// boom's and the stick's whole ranges, the swing between the two plus [`SWING_PAD_DEG`] each
/// side (within its limits, where it has them, and within a fence's swing `sector` [min, max]),
/// every joint's lattice anchored at the start.
pub fn lattice_for(machine: &Machine, start: &Joints, goal: &Joints, r: f64, sector: Option<[f64; 2]>) -> Lattice {
    let mut lo = [0.0; 3];
    let mut hi = [0.0; 3];
    for j in 0..3 {
        let range = machine.kinematics.range(j);
        let (a, b) = if j == 0 {
            let pad = SWING_PAD_DEG.to_radians();
            let (a, b) = (start[0].min(goal[0]) - pad, start[0].max(goal[0]) + pad);
            let (a, b) = match machine.kinematics.limits[0] {
                Some(l) => (a.max(l.min), b.min(l.max)),
                None => (a, b),
            };
            match sector {
                Some([lo, hi]) => (a.max(lo), b.min(hi)),
                None => (a, b),
            }
        } else {
            (range.min, range.max)
        };
        // Anchored at the start: the lattice holds the start's own angle on each joint.
        let below = ((start[j] - a) / r).floor().max(0.0);
        lo[j] = start[j] - below * r;
        hi[j] = b;
    }
    Lattice { lo, hi, step: [r; 3] }
}

/// Routes from the first to the last knot of `req.plan` through its cell (see the module
/// header): plans the taught path first where `req.taught`, then the roadmap's candidates in the
/// order of their bound, and polishes the best. [`Error::NoRoute`] names why there is none.
pub fn route(machine: &Machine, req: &RouteRequest, progress: &RouteProgress) -> Result<Route> {
    let started = Instant::now();
    if !(req.resolution_deg > 0.0 && req.resolution_deg.is_finite()) {
        return Err(Error::BadOption {
            name: "resolution_deg",
            value: req.resolution_deg,
            reason: "give a lattice spacing above 0 degrees",
        });
    }
    if !(req.time_budget_s >= 0.0) {
        return Err(Error::BadOption {
            name: "time_budget_s",
            value: req.time_budget_s,
            reason: "give 0 s or more",
        });
    }
    let machine = &*req.plan.options.circuit(machine);
    let base = PlanRequest {
        intervals: Intervals::Search,
        knot_tolerance_m: Vec::new(),
        ..req.plan.clone()
    };
    let taught = validate(machine, &base)?;
    let (start, goal) = (taught.joints[0], taught.joints[taught.joints.len() - 1]);
    let cell = Cell::new(&base.scene)?;
    let fences = Fences::new(machine, &base.scene)?;
    let clear = Clearances {
        geometry: &machine.geometry,
        chain: &machine.chain,
        cell: &cell,
        margin_m: base.options.clearance_margin_m,
        fences: (!fences.is_empty()).then_some(&fences),
    };
    for (what, q) in [("start", &start), ("goal", &goal)] {
        if let Some(c) = machine.geometry.clearance(&machine.chain, &cell, q)
            && c.distance_m < clear.margin_m
        {
            return Err(Error::NoRoute {
                reason: format!(
                    "the {what} pose itself is blocked: the {} is {:.3} m from '{}', within the {:.2} m margin; move the {what}",
                    c.link, c.distance_m, c.obstacle, clear.margin_m
                ),
            });
        }
    }
    for (what, q) in [("start", &start), ("goal", &goal)] {
        if let Some(d) = fences.breached(machine, q).first() {
            return Err(Error::NoRoute {
                reason: format!(
                    "the {what} pose itself is beyond the fence '{}': the {} is {:.3} m past it; move the {what} or the fence",
                    d.name, d.link, -d.distance_m
                ),
            });
        }
    }
    let inner = Progress {
        cancel: progress.cancel,
        on_event: &|_| {},
    };
    let plan_knots = |knots: &[Joints]| {
        let r = PlanRequest {
            knots: Knots::Joint(knots.to_vec()),
            ..base.clone()
        };
        plan(machine, &r, &inner)
    };
    let v = joint_speed_bound(machine);
    let mut taught_error = None;
    let first = if req.taught {
        match plan(machine, &base, &inner) {
            Ok(p) => Some((p, taught.joints.clone())),
            Err(Error::Cancelled) => return Err(Error::Cancelled),
            Err(e) => {
                taught_error = Some(e);
                None
            }
        }
    } else {
        None
    };
    let taught_time_s = first.as_ref().map(|(p, _)| p.duration());
    if first.is_some() {
        (progress.on_event)(&RouteEvent {
            candidates_planned: 1,
            best_time_s: taught_time_s.unwrap_or(f64::INFINITY),
            bound_s: path_bound(&v, &taught.joints),
            knots: taught.joints.clone(),
            time_s: taught_time_s,
        });
    }
    let lattice = lattice_for(
        machine,
        &start,
        &goal,
        req.resolution_deg.to_radians(),
        fences.swing_sector(),
    );
    let roadmap = Roadmap::build(&clear, &lattice, &start, &goal);
    let budget = (req.time_budget_s - started.elapsed().as_secs_f64()).max(0.0);
    let found = search_roadmap(&roadmap, &v, first, plan_knots, budget, progress.on_event)?;
    if progress.cancel.load(Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    let Some((best, knots)) = found.best else {
        let counts = lattice.counts();
        let reason = if roadmap.edges[0].is_empty() || roadmap.edges[1].is_empty() || found.candidates_planned == 0 {
            format!(
                "the roadmap at {} deg ({}×{}×{} lattice over {}, {}, {}) has no collision-free way from the start to the goal: the cell{} closes the way, or try a finer --resolution",
                req.resolution_deg,
                counts[0],
                counts[1],
                counts[2],
                JOINT_NAMES[0],
                JOINT_NAMES[1],
                JOINT_NAMES[2],
                fence_names(&fences, machine, &start)
            )
        } else {
            let last = found
                .last_error
                .or(taught_error)
                .map_or(String::new(), |e| format!(" (the last: {e})"));
            format!(
                "none of the {} candidates planned in {:.1} s is feasible{last}",
                found.candidates_planned,
                started.elapsed().as_secs_f64()
            )
        };
        return Err(Error::NoRoute { reason });
    };
    let route_time_s = best.duration();
    let route_knots_xyz: Vec<[f64; 3]> = best.knots_xyz.clone();
    let polished = polish(machine, &base, &best, &knots, req.polish_tolerance_m, &inner)?;
    let mut plan = match polished {
        Some(p) if p.duration() < route_time_s => p,
        _ => best,
    };
    plan.taught_knots_xyz = taught.xyz;
    Ok(Route {
        plan,
        route_knots_xyz,
        route_knots_joint: knots,
        route_time_s,
        taught_time_s,
        lower_bound_s: found.lower_bound_s,
        candidates_planned: found.candidates_planned,
        proved_best_on_roadmap: found.proved,
        search_time_s: started.elapsed().as_secs_f64(),
        roadmap_size: (roadmap.nodes.len(), roadmap.edge_count()),
    })
}

/// " with the fences 'a', 'b'" naming the preset's fences (as [`Fences::distances`] lists them),
/// or nothing where there are none.
fn fence_names(fences: &Fences, machine: &Machine, q: &Joints) -> String {
    let names: Vec<String> = fences
        .distances(machine, q)
        .into_iter()
        .map(|d| format!("'{}'", d.name))
        .collect();
    if names.is_empty() {
        String::new()
    } else {
        format!(" with the fences {}", names.join(", "))
    }
}

/// The knot-tolerance search on the route's knots, its inner knots free within `tolerance_m`:
/// `None` where there is nothing to move, or where the knots' inverse kinematics would not give
/// back the route's joint knots (the tolerance search moves Cartesian knots), or it fails.
fn polish(
    machine: &Machine,
    base: &PlanRequest,
    best: &Plan,
    knots: &[Joints],
    tolerance_m: f64,
    progress: &Progress,
) -> Result<Option<Plan>> {
    if !(tolerance_m > 0.0) || knots.len() < 3 {
        return Ok(None);
    }
    let xyz = best.knots_xyz.clone();
    let same = xyz.iter().zip(knots).enumerate().all(|(k, (p, q))| {
        machine
            .solve_knot(p, k)
            .is_ok_and(|s| (0..3).all(|j| (crate::kinematics::unwrap_near(s[j], q[j]) - q[j]).abs() < 1e-9))
    });
    if !same {
        return Ok(None);
    }
    let n = xyz.len();
    let r = PlanRequest {
        knots: Knots::Cartesian(xyz),
        knot_tolerance_m: (0..n)
            .map(|k| if k == 0 || k + 1 == n { 0.0 } else { tolerance_m })
            .collect(),
        ..base.clone()
    };
    match plan(machine, &r, progress) {
        Ok(p) => Ok(Some(p)),
        Err(Error::Cancelled) => Err(Error::Cancelled),
        Err(e) => {
            tracing::info!(error = %e, "the polish of the route failed: the route is reported as found");
            Ok(None)
        }
    }
}

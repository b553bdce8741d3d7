//! The roadmap (ours, after the thesis's Sec. 5.2 "discretizing the workspace"): a lattice over
//! joint space whose nodes are clear poses and whose edges are clear straight joint segments.
//!
//! Why a joint-space lattice: the planner's spline lives in joint space, the bound of
//! [`super::bound`] is a joint-space quantity, every node is a valid pose by construction (no
//! inverse kinematics to fail, no elbow choice), and the joint limits are the lattice's box. A
//! workspace grid would need inverse kinematics at every node and its straight edges would be
//! curves in joint space whose collision check and bound are harder to state. The lattice covers
//! the boom's and the stick's whole ranges and the swing between start and goal plus
//! [`SWING_PAD_DEG`] on either side: a route that swings farther away than that and back is
//! slower than one that does not, unless the cell forces it, and the pad is then what to widen.
//!
//! A node is kept when the arm there keeps the clearance margin from the cell and stays inside
//! the preset's fences (`fences/`: a fence's distance d counts as a clearance of d + margin, so
//! one sweep bound serves both; the swing sector is the lattice's own box). An edge joins
//! lattice neighbours (the 26 of a cube) when the straight joint segment between them keeps the
//! margin at every point: between two poses a and b of the segment no arm point moves farther
//! than Σ_j R_j |b_j − a_j| (R_j the sweep bound of [`crate::collision::ArmGeometry::reach`]),
//! and every point of the span lies within half of that of one end, so the span is clear when
//! min(c_a, c_b) − ½ Σ_j R_j |Δθ_j| ≥ margin; otherwise it is halved and each half checked, down
//! to [`MAX_HALVINGS`] deep, past which the edge is dropped (never kept unproved).

use crate::collision::{ArmGeometry, Cell};
use crate::dynamics::Chain;
use crate::fences::Fences;
use crate::kinematics::Joints;

/// Swing beyond the start's and the goal's on either side that the lattice covers (deg).
pub const SWING_PAD_DEG: f64 = 30.0;
/// Deepest halving of an edge in its collision check: 2⁻¹⁰ of the edge.
pub const MAX_HALVINGS: usize = 10;

/// A roadmap over joint space: node 0 is the start, node 1 the goal, the rest the lattice's
/// clear nodes; `edges[n]` lists the nodes joined to node n by a clear straight segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Roadmap {
    /// Joint angles of every node (rad).
    pub nodes: Vec<Joints>,
    /// Neighbours of each node (both directions listed).
    pub edges: Vec<Vec<usize>>,
}

/// The box and spacing of a lattice: joint j takes `lo[j] + i·step[j]` for i = 0, 1, … up to
/// `hi[j]` (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lattice {
    /// Lowest angle of each joint (rad).
    pub lo: Joints,
    /// Highest angle of each joint (rad).
    pub hi: Joints,
    /// Spacing of each joint (rad).
    pub step: Joints,
}

impl Lattice {
    /// Nodes per joint.
    pub fn counts(&self) -> [usize; 3] {
        std::array::from_fn(|j| ((self.hi[j] - self.lo[j]) / self.step[j] + 1e-9).floor().max(0.0) as usize + 1)
    }
}

/// What a roadmap is checked against: the arm, its chain, the cell, the margin (m) and the
/// preset's fences.
#[derive(Clone, Copy)]
pub struct Clearances<'a> {
    /// The arm's collision geometry.
    pub geometry: &'a ArmGeometry,
    /// The kinematic chain the geometry rides on.
    pub chain: &'a Chain,
    /// The work cell.
    pub cell: &'a Cell,
    /// The least distance to keep (m).
    pub margin_m: f64,
    /// The preset's fences, whose walls the arm keeps out of (at distance 0, not the margin).
    pub fences: Option<&'a Fences>,
}

impl Clearances<'_> {
    /// Clearance at a pose (m), a fence's distance counted as that plus the margin; infinite
    /// where the cell and the fences hold nothing the arm can reach.
    pub fn at(&self, q: &Joints) -> f64 {
        let cell = self
            .geometry
            .clearance(self.chain, self.cell, q)
            .map_or(f64::INFINITY, |c| c.distance_m);
        let fence = self
            .fences
            .and_then(|f| f.nearest_wall(self.geometry, self.chain, q))
            .map_or(f64::INFINITY, |d| d.distance_m + self.margin_m);
        cell.min(fence)
    }

    /// Whether the straight joint segment a → b keeps the margin everywhere (see the module
    /// header), given the clearances at its ends.
    pub fn segment_clear(&self, a: &Joints, b: &Joints, ca: f64, cb: f64) -> bool {
        self.span_clear(a, b, ca, cb, 0)
    }

    fn span_clear(&self, a: &Joints, b: &Joints, ca: f64, cb: f64, depth: usize) -> bool {
        let r = self.geometry.reach();
        let sweep: f64 = (0..3).map(|j| r[j] * (b[j] - a[j]).abs()).sum();
        if ca.min(cb) - 0.5 * sweep >= self.margin_m {
            return true;
        }
        if depth >= MAX_HALVINGS {
            return false;
        }
        let m: Joints = std::array::from_fn(|j| 0.5 * (a[j] + b[j]));
        let cm = self.at(&m);
        cm >= self.margin_m && self.span_clear(a, &m, ca, cm, depth + 1) && self.span_clear(&m, b, cm, cb, depth + 1)
    }
}

impl Roadmap {
    /// Builds the roadmap of `lattice` in the cell, with `start` and `goal` joined to every clear
    /// lattice node within one step of them on every joint (and to each other, when their
    /// segment is clear). The start and the goal must themselves be clear (the caller checks).
    pub fn build(c: &Clearances, lattice: &Lattice, start: &Joints, goal: &Joints) -> Self {
        let n = lattice.counts();
        let index = |i: [usize; 3]| (i[0] * n[1] + i[1]) * n[2] + i[2];
        let total = n[0] * n[1] * n[2];
        // Lattice index → roadmap node, for the clear ones.
        let mut node_of: Vec<Option<usize>> = vec![None; total];
        let mut nodes = vec![*start, *goal];
        let mut clear = vec![c.at(start), c.at(goal)];
        for i0 in 0..n[0] {
            for i1 in 0..n[1] {
                for i2 in 0..n[2] {
                    let i = [i0, i1, i2];
                    let q: Joints = std::array::from_fn(|j| lattice.lo[j] + i[j] as f64 * lattice.step[j]);
                    let cq = c.at(&q);
                    if cq >= c.margin_m {
                        node_of[index(i)] = Some(nodes.len());
                        nodes.push(q);
                        clear.push(cq);
                    }
                }
            }
        }
        let mut edges = vec![Vec::new(); nodes.len()];
        let join = |a: usize, b: usize, edges: &mut Vec<Vec<usize>>| {
            if c.segment_clear(&nodes[a], &nodes[b], clear[a], clear[b]) {
                edges[a].push(b);
                edges[b].push(a);
            }
        };
        // Each lattice edge once: toward the 13 neighbours that come later in index order.
        for i0 in 0..n[0] {
            for i1 in 0..n[1] {
                for i2 in 0..n[2] {
                    let i = [i0, i1, i2];
                    let Some(a) = node_of[index(i)] else { continue };
                    for d in neighbour_steps() {
                        let k: [i64; 3] = std::array::from_fn(|j| i[j] as i64 + d[j]);
                        if (0..3).any(|j| k[j] < 0 || k[j] >= n[j] as i64) {
                            continue;
                        }
                        if let Some(b) = node_of[index(k.map(|v| v as usize))] {
                            join(a, b, &mut edges);
                        }
                    }
                }
            }
        }
        // The start and the goal: to the lattice nodes of the cell around them, and to each other.
        for end in [0, 1] {
            for b in 2..nodes.len() {
                if (0..3).all(|j| (nodes[b][j] - nodes[end][j]).abs() <= lattice.step[j] * (1.0 + 1e-9)) {
                    join(end, b, &mut edges);
                }
            }
        }
        join(0, 1, &mut edges);
        Self { nodes, edges }
    }

    /// Number of edges (each counted once).
    pub fn edge_count(&self) -> usize {
        self.edges.iter().map(Vec::len).sum::<usize>() / 2
    }
}

/// The 13 lattice steps (of the 26 to a cube's neighbours) that come later in index order.
fn neighbour_steps() -> impl Iterator<Item = [i64; 3]> {
    (-1..=1i64)
        .flat_map(|a| (-1..=1i64).flat_map(move |b| (-1..=1i64).map(move |c| [a, b, c])))
        .filter(|d| (d[0], d[1], d[2]) > (0, 0, 0))
}

/// The knots a roadmap path is planned through: its nodes, less those that lie on the straight
/// segment of their neighbours going the same way (the bound of [`super::bound`] is additive
/// along such a segment, so dropping them keeps the candidate's bound equal to the path's cost).
pub fn knots_of(nodes: &[Joints]) -> Vec<Joints> {
    let mut out: Vec<Joints> = Vec::with_capacity(nodes.len());
    for q in nodes {
        if out.len() >= 2 {
            let a = out[out.len() - 2];
            let b = out[out.len() - 1];
            let u: Joints = std::array::from_fn(|j| b[j] - a[j]);
            let w: Joints = std::array::from_fn(|j| q[j] - b[j]);
            let (nu, nw) = (norm(&u), norm(&w));
            let dot: f64 = (0..3).map(|j| u[j] * w[j]).sum();
            if nu > 0.0 && nw > 0.0 && dot >= nu * nw * (1.0 - 1e-12) {
                out.pop();
            }
        }
        out.push(*q);
    }
    out
}

fn norm(v: &Joints) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn collinear_nodes_going_the_same_way_are_dropped_and_corners_kept() {
        let k = knots_of(&[
            [0.0; 3],
            [1.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ]);
        assert_eq!(k, vec![[0.0; 3], [2.0, 0.0, 0.0], [2.0, 1.0, 0.0], [1.0, 1.0, 0.0]]);
    }

    #[test]
    fn thirteen_steps_one_of_each_opposite_pair() {
        let s: Vec<[i64; 3]> = neighbour_steps().collect();
        assert_eq!(s.len(), 13);
        assert!(s.iter().all(|d| !s.contains(&d.map(|v| -v))));
    }
}

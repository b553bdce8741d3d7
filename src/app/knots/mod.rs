//! The taught path: Cartesian knots edited through [`PathEdit`] messages (the mouse drag, the
//! panel's buttons and the tests all send the same ones), every position checked by the core's
//! inverse kinematics and joint limits; undo/redo; autosave; the live path preview. The work
//! cell's obstacle edits share the path's undo history (a preset holds both) and live in
//! its `obstacles` module.

use std::path::PathBuf;

use bevy::prelude::*;
use hydroplan_core::path::distance;
use hydroplan_core::planner::v0_lower_bound;
use hydroplan_core::preset::KnotTolerance;
use hydroplan_core::{
    Joints, Knots, Machine, Obstacle, PlanOptions, PlanRequest, Preset, Scene, Trajectory, resample_knots, validate,
};

use super::{AppSystems, MachineRes, Notices};

mod obstacles;

/// Fewest and most knots the re-sampler offers.
pub const RESAMPLE_RANGE: std::ops::RangeInclusive<usize> = 2..=30;

/// A captured knot must lie at least this far from its neighbours (m): closer knots make
/// segments so short that the spline swings wildly between them, and a double press of the
/// capture button would otherwise add a duplicate.
pub const MIN_CAPTURE_SPACING_M: f64 = 0.10;

/// One change to the taught path. Indices are 0-based, as in the core's messages.
#[derive(Message, Debug, Clone, PartialEq)]
pub enum PathEdit {
    /// Move a knot to a point (m, base frame). `drag`: part of a mouse drag, so consecutive
    /// moves of the same knot are one undo step until [`PathEdit::EndDrag`].
    Move { knot: usize, to: [f64; 3], drag: bool },
    /// The drag gesture ended.
    EndDrag,
    /// Select a knot (or none).
    Select(Option<usize>),
    /// Insert a knot after this one (midway to the next, or beyond the last).
    InsertAfter(usize),
    /// Add a knot beyond the last one.
    Append,
    /// Delete a knot (a path keeps at least 2).
    Delete(usize),
    /// Undo the last change.
    Undo,
    /// Redo the last undone change.
    Redo,
    /// Payload at the grapple (kg); consecutive changes are one undo step.
    SetPayload(f64),
    /// Re-sample the path to this many knots at equal arc length.
    Resample(usize),
    /// Replace the path with a preset's (undoable; the path now matches that file).
    Load(Preset),
    /// The path as it is now was saved to a file.
    Saved,
    /// A knot captured at the jogged end-effector position (m): appended after the last knot,
    /// or replacing knot `replace` (re-capture). Refused within [`MIN_CAPTURE_SPACING_M`] of a
    /// neighbour.
    Capture { at: [f64; 3], replace: Option<usize> },
    /// Replace obstacle `index` of the work cell (moved by a drag or resized in the panel);
    /// `drag`: consecutive changes of the same obstacle are one undo step until
    /// [`PathEdit::EndDrag`]. Refused when its shape is not valid (sizes must be positive).
    SetObstacle {
        index: usize,
        obstacle: Obstacle,
        drag: bool,
    },
    /// Add an obstacle to the work cell.
    AddObstacle(Obstacle),
    /// Remove obstacle `index` from the work cell.
    DeleteObstacle(usize),
    /// Replace every knot (m, base frame), as one undo step: a route accepted in place of the
    /// taught path. Refused, the path kept, when a knot does not solve.
    ReplaceKnots(Vec<[f64; 3]>),
}

/// Why an edit was refused; the path is left as it was.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal {
    /// The knot concerned, if any.
    pub knot: Option<usize>,
    /// The position that was asked for, if any (m).
    pub attempted: Option<[f64; 3]>,
    /// The core's sentence saying what is wrong and what to change.
    pub reason: String,
}

/// The outcome of the latest edit: the last refusal stays until an edit succeeds.
#[derive(Resource, Debug, Default)]
pub struct EditOutcome {
    /// Why the latest refused edit was refused.
    pub refusal: Option<Refusal>,
}

#[derive(Debug, Clone, PartialEq)]
struct Snapshot {
    knots: Vec<[f64; 3]>,
    payload_kg: f64,
    name: Option<String>,
    description: Option<String>,
    /// The work cell and the knot tolerance of the preset, kept so saving loses neither.
    scene: Scene,
    knot_tolerance_m: Option<KnotTolerance>,
}

/// Which run of similar edits is being merged into one undo step.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Merge {
    Drag(usize),
    Payload,
    Obstacle(usize),
}

/// The path being taught: knots, their joint angles, payload, selection and history.
#[derive(Resource, Debug)]
pub struct TaughtPath {
    /// Short name (from the preset).
    pub name: Option<String>,
    /// Description (from the preset).
    pub description: Option<String>,
    /// End-effector knots (m, base frame of Appendix A, z up).
    pub knots: Vec<[f64; 3]>,
    /// Each knot's joint angles by inverse kinematics, or why it has none (a loaded file can
    /// hold bad knots; edits never make one).
    pub joints: Vec<Result<Joints, String>>,
    /// Payload at the grapple (kg).
    pub payload_kg: f64,
    /// The work cell the path was taught in (obstacles, ground), from the preset.
    pub scene: Scene,
    /// How far the planner may move each knot (m), from the preset.
    pub knot_tolerance_m: Option<KnotTolerance>,
    /// The selected knot.
    pub selected: Option<usize>,
    /// Bumped on every change of knots, payload or work cell (planning and autosave watch it).
    pub revision: u64,
    /// The revision last opened from or saved to a file by the user (the autosave does not
    /// count): anything newer would be lost by opening another preset.
    pub file_revision: u64,
    undo: Vec<Snapshot>,
    redo: Vec<Snapshot>,
    merge: Option<Merge>,
}

impl TaughtPath {
    /// A path from a preset (joint knots are mapped to positions through eq. A.2).
    pub fn from_preset(machine: &Machine, preset: &Preset) -> Self {
        let mut p = Self {
            name: None,
            description: None,
            knots: Vec::new(),
            joints: Vec::new(),
            payload_kg: 0.0,
            scene: Scene::default(),
            knot_tolerance_m: None,
            selected: None,
            revision: 0,
            file_revision: 0,
            undo: Vec::new(),
            redo: Vec::new(),
            merge: None,
        };
        p.restore(machine, snapshot_of(machine, preset));
        p
    }

    /// The path as a preset (Cartesian knots), for saving.
    pub fn preset(&self) -> Preset {
        Preset {
            name: self.name.clone(),
            description: self.description.clone(),
            payload_kg: self.payload_kg,
            knots: Knots::Cartesian(self.knots.clone()),
            scene: self.scene.clone(),
            knot_tolerance_m: self.knot_tolerance_m.clone(),
        }
    }

    /// The knot a drag gesture is moving now, if any (until [`PathEdit::EndDrag`]).
    pub fn dragging(&self) -> Option<usize> {
        match self.merge {
            Some(Merge::Drag(k)) => Some(k),
            _ => None,
        }
    }

    /// How far the planner may move each knot (m): `uniform_m` for the inner knots when it is
    /// above 0 (the planning panel's value), else the preset's tolerance, else 0.
    pub fn tolerances_m(&self, uniform_m: f64) -> Vec<f64> {
        let n = self.knots.len();
        match &self.knot_tolerance_m {
            _ if uniform_m > 0.0 => KnotTolerance::Inner(uniform_m).per_knot(n),
            Some(t) => t.per_knot(n),
            None => vec![0.0; n],
        }
    }

    /// Whether a drag gesture (of a knot or of an obstacle) is going on.
    pub fn is_dragging(&self) -> bool {
        matches!(self.merge, Some(Merge::Drag(_) | Merge::Obstacle(_)))
    }

    /// Whether the path has edits since it was last opened from or saved to a file.
    pub fn has_unsaved_edits(&self) -> bool {
        self.revision != self.file_revision
    }

    /// Whether there is something to undo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Whether there is something to redo.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot {
            knots: self.knots.clone(),
            payload_kg: self.payload_kg,
            name: self.name.clone(),
            description: self.description.clone(),
            scene: self.scene.clone(),
            knot_tolerance_m: self.knot_tolerance_m.clone(),
        }
    }

    fn restore(&mut self, machine: &Machine, s: Snapshot) {
        self.joints = s
            .knots
            .iter()
            .enumerate()
            .map(|(i, p)| machine.solve_knot(p, i).map_err(|e| e.to_string()))
            .collect();
        self.knots = s.knots;
        self.payload_kg = s.payload_kg;
        self.name = s.name;
        self.description = s.description;
        self.scene = s.scene;
        self.knot_tolerance_m = s.knot_tolerance_m;
        self.selected = self.selected.filter(|&i| i < self.knots.len());
    }

    /// Records the state before a change (unless it continues the same gesture).
    fn checkpoint(&mut self, merge: Option<Merge>) {
        if merge.is_none() || merge != self.merge {
            self.undo.push(self.snapshot());
            self.redo.clear();
        }
        self.merge = merge;
    }

    fn changed(&mut self) {
        self.revision += 1;
    }

    /// Applies one edit. `Ok(true)`: knots or payload changed; `Ok(false)`: only the
    /// selection or nothing; `Err`: refused, path unchanged.
    pub fn apply(&mut self, machine: &Machine, edit: &PathEdit) -> Result<bool, Refusal> {
        let n = self.knots.len();
        let no_knot = |knot: usize| Refusal {
            knot: Some(knot),
            attempted: None,
            reason: format!(
                "there is no knot {knot}; the path has {n} knots (0 to {})",
                n.saturating_sub(1)
            ),
        };
        match edit {
            PathEdit::Move { knot, to, drag } => {
                let k = *knot;
                if k >= n {
                    return Err(no_knot(k));
                }
                let q = machine.solve_knot(to, k).map_err(|e| Refusal {
                    knot: Some(k),
                    attempted: Some(*to),
                    reason: e.to_string(),
                })?;
                self.checkpoint(drag.then_some(Merge::Drag(k)));
                self.knots[k] = *to;
                self.joints[k] = Ok(q);
                self.selected = Some(k);
                self.changed();
                Ok(true)
            }
            PathEdit::EndDrag => {
                self.merge = None;
                Ok(false)
            }
            PathEdit::Select(s) => {
                if let Some(k) = s.filter(|&k| k >= n) {
                    return Err(no_knot(k));
                }
                self.selected = *s;
                Ok(false)
            }
            PathEdit::InsertAfter(k) => self.insert_after(machine, *k),
            PathEdit::Append => self.insert_after(machine, n.saturating_sub(1)),
            PathEdit::Delete(k) => {
                if *k >= n {
                    return Err(no_knot(*k));
                }
                if n <= 2 {
                    return Err(Refusal {
                        knot: Some(*k),
                        attempted: None,
                        reason: "a path needs at least 2 knots; add one before deleting".into(),
                    });
                }
                self.checkpoint(None);
                let mut s = self.snapshot();
                s.knots.remove(*k);
                self.restore(machine, s);
                self.selected = Some((*k).min(n - 2));
                self.changed();
                Ok(true)
            }
            PathEdit::Undo => self.travel(machine, true),
            PathEdit::Redo => self.travel(machine, false),
            PathEdit::SetPayload(kg) => {
                if !kg.is_finite() || *kg < 0.0 {
                    return Err(Refusal {
                        knot: None,
                        attempted: None,
                        reason: format!("payload {kg} kg is not possible; give 0 kg or more"),
                    });
                }
                if *kg == self.payload_kg {
                    return Ok(false);
                }
                self.checkpoint(Some(Merge::Payload));
                self.payload_kg = *kg;
                self.changed();
                Ok(true)
            }
            PathEdit::Resample(count) => {
                if !RESAMPLE_RANGE.contains(count) {
                    return Err(Refusal {
                        knot: None,
                        attempted: None,
                        reason: format!(
                            "{count} knots is outside {}..={}",
                            RESAMPLE_RANGE.start(),
                            RESAMPLE_RANGE.end()
                        ),
                    });
                }
                let Knots::Cartesian(new) = resample_knots(machine, &Knots::Cartesian(self.knots.clone()), *count)
                else {
                    return Err(Refusal {
                        knot: None,
                        attempted: None,
                        reason: "re-sampling gave joint knots".into(),
                    });
                };
                self.replace_knots(machine, new, "re-sampled")
            }
            PathEdit::Capture { at, replace } => self.capture(machine, *at, *replace),
            PathEdit::ReplaceKnots(new) => {
                if new.len() < 2 {
                    return Err(Refusal {
                        knot: None,
                        attempted: None,
                        reason: format!("a path needs at least 2 knots, not {}", new.len()),
                    });
                }
                self.replace_knots(machine, new.clone(), "the route's")?;
                self.selected = None;
                Ok(true)
            }
            PathEdit::SetObstacle { index, obstacle, drag } => self.set_obstacle(*index, obstacle, *drag),
            PathEdit::AddObstacle(obstacle) => self.add_obstacle(obstacle),
            PathEdit::DeleteObstacle(index) => self.delete_obstacle(*index),
            PathEdit::Load(preset) => {
                self.checkpoint(None);
                self.selected = None;
                self.restore(machine, snapshot_of(machine, preset));
                self.changed();
                self.file_revision = self.revision;
                Ok(true)
            }
            PathEdit::Saved => {
                self.file_revision = self.revision;
                Ok(false)
            }
        }
    }

    /// Every knot replaced by `new`, as one undo step, when each solves; else refused naming the
    /// first that does not, its error prefixed by `what` ("re-sampled", "the route's").
    fn replace_knots(&mut self, machine: &Machine, new: Vec<[f64; 3]>, what: &str) -> Result<bool, Refusal> {
        for (i, p) in new.iter().enumerate() {
            machine.solve_knot(p, i).map_err(|e| Refusal {
                knot: Some(i),
                attempted: Some(*p),
                reason: format!("{what} {e}"),
            })?;
        }
        self.checkpoint(None);
        let mut s = self.snapshot();
        s.knots = new;
        self.restore(machine, s);
        self.changed();
        Ok(true)
    }

    /// A captured knot: checked by IK and limits, and for its distance to its neighbours.
    fn capture(&mut self, machine: &Machine, at: [f64; 3], replace: Option<usize>) -> Result<bool, Refusal> {
        let n = self.knots.len();
        let index = replace.unwrap_or(n);
        if replace.is_some_and(|k| k >= n) {
            return Err(Refusal {
                knot: Some(index),
                attempted: Some(at),
                reason: format!("there is no knot {index} to re-capture; the path has {n} knots"),
            });
        }
        let q = machine.solve_knot(&at, index).map_err(|e| Refusal {
            knot: Some(index),
            attempted: Some(at),
            reason: e.to_string(),
        })?;
        let neighbours = [
            index.checked_sub(1),
            if replace.is_some() { Some(index + 1) } else { None },
        ];
        for k in neighbours.into_iter().flatten().filter(|&k| k < n) {
            let d = distance(&self.knots[k], &at);
            if d < MIN_CAPTURE_SPACING_M {
                return Err(Refusal {
                    knot: Some(index),
                    attempted: Some(at),
                    reason: format!(
                        "this point is {:.0} mm from knot {k}; move at least {:.0} mm away before capturing",
                        d * 1e3,
                        MIN_CAPTURE_SPACING_M * 1e3
                    ),
                });
            }
        }
        self.checkpoint(None);
        match replace {
            Some(k) => {
                self.knots[k] = at;
                self.joints[k] = Ok(q);
            }
            None => {
                self.knots.push(at);
                self.joints.push(Ok(q));
            }
        }
        self.selected = replace;
        self.changed();
        Ok(true)
    }

    /// Undo (`back`) or redo: the state at the top of one history goes onto the other.
    fn travel(&mut self, machine: &Machine, back: bool) -> Result<bool, Refusal> {
        let now = self.snapshot();
        let (from, to) = if back {
            (&mut self.undo, &mut self.redo)
        } else {
            (&mut self.redo, &mut self.undo)
        };
        let Some(target) = from.pop() else {
            return Err(Refusal {
                knot: None,
                attempted: None,
                reason: format!("nothing to {}", if back { "undo" } else { "redo" }),
            });
        };
        to.push(now);
        self.merge = None;
        self.restore(machine, target);
        self.changed();
        Ok(true)
    }

    /// A new knot after knot `k`: midway to the next one (in space, else in joint angles), or
    /// half a step beyond the last (shorter steps if that is out of reach).
    fn insert_after(&mut self, machine: &Machine, k: usize) -> Result<bool, Refusal> {
        let n = self.knots.len();
        if n == 0 || k >= n {
            return Err(Refusal {
                knot: Some(k),
                attempted: None,
                reason: format!("there is no knot {k} to insert after"),
            });
        }
        let a = self.knots[k];
        let candidates: Vec<[f64; 3]> = if k + 1 < n {
            let b = self.knots[k + 1];
            let mut c = vec![std::array::from_fn(|i| 0.5 * (a[i] + b[i]))];
            // The straight chord can pass inside the folded arm's reach; the joint-space midpoint
            // is always within the limits when both ends are.
            if let (Ok(qa), Ok(qb)) = (&self.joints[k], &self.joints[k + 1]) {
                let swing_b = hydroplan_core::kinematics::unwrap_near(qb[0], qa[0]);
                c.push(machine.forward(&[0.5 * (qa[0] + swing_b), 0.5 * (qa[1] + qb[1]), 0.5 * (qa[2] + qb[2])]));
            }
            c
        } else {
            let step: [f64; 3] = if k > 0 {
                std::array::from_fn(|i| a[i] - self.knots[k - 1][i])
            } else {
                [0.5, 0.0, 0.0]
            };
            [0.5, 0.25, 0.1]
                .iter()
                .map(|f| std::array::from_fn(|i| a[i] + f * step[i]))
                .collect()
        };
        let mut last_err = String::new();
        for p in candidates {
            match machine.solve_knot(&p, k + 1) {
                Ok(_) => {
                    self.checkpoint(None);
                    let mut s = self.snapshot();
                    s.knots.insert(k + 1, p);
                    self.restore(machine, s);
                    self.selected = Some(k + 1);
                    self.changed();
                    return Ok(true);
                }
                Err(e) => last_err = e.to_string(),
            }
        }
        Err(Refusal {
            knot: Some(k + 1),
            attempted: None,
            reason: format!("cannot insert here: {last_err}"),
        })
    }
}

fn snapshot_of(machine: &Machine, preset: &Preset) -> Snapshot {
    let knots = preset.knots.xyz(&machine.kinematics);
    Snapshot {
        knots,
        payload_kg: preset.payload_kg,
        name: preset.name.clone(),
        description: preset.description.clone(),
        scene: preset.scene.clone(),
        knot_tolerance_m: preset.knot_tolerance_m.clone(),
    }
}

/// Where the taught path is saved after every edit.
#[derive(Resource, Debug, Clone)]
pub struct Autosave {
    /// The file (`last_path.toml` in the state folder).
    pub path: PathBuf,
}

/// The path preview: the joint-space spline through the knots, mapped through forward
/// kinematics (eq. A.2), over the planner's starting intervals V0' (eq. 3.48), whose shape
/// every λ-scaled timing shares.
#[derive(Resource, Debug, Default)]
pub struct PathPreview {
    /// Points along the end-effector path (m, base frame).
    pub points: Vec<[f64; 3]>,
    /// Why the path cannot be planned as it is, if so (the core's sentence).
    pub problem: Option<String>,
    revision: Option<u64>,
}

/// Points per segment in the preview.
const PREVIEW_PER_SEGMENT: usize = 24;

impl PathPreview {
    /// Computes the preview of a path.
    pub fn of(machine: &Machine, path: &TaughtPath) -> Self {
        let req = PlanRequest {
            knots: Knots::Cartesian(path.knots.clone()),
            payload_kg: path.payload_kg,
            options: PlanOptions::default(),
            ..PlanRequest::default()
        };
        match validate(machine, &req) {
            Ok(valid) => {
                let h = v0_lower_bound(machine, &valid.joints);
                let tr = Trajectory::new(&valid.joints, &h);
                let points = tr
                    .sample_points(PREVIEW_PER_SEGMENT)
                    .into_iter()
                    .map(|(seg, tau)| machine.forward(&tr.at_segment(seg, tau).pos))
                    .collect();
                Self {
                    points,
                    problem: None,
                    revision: Some(path.revision),
                }
            }
            Err(e) => Self {
                points: path.knots.clone(),
                problem: Some(e.to_string()),
                revision: Some(path.revision),
            },
        }
    }
}

/// Puts the opened path into the world.
pub(super) fn insert_path(app: &mut App, preset: Preset) {
    let machine = app.world().resource::<MachineRes>().clone();
    app.insert_resource(TaughtPath::from_preset(&machine, &preset));
}

pub(super) fn plugin(app: &mut App) {
    app.add_message::<PathEdit>()
        .init_resource::<EditOutcome>()
        .init_resource::<PathPreview>()
        .add_systems(
            Update,
            (apply_edits, autosave, update_preview).chain().in_set(AppSystems::Edit),
        );
}

fn apply_edits(
    mut edits: MessageReader<PathEdit>,
    machine: Res<MachineRes>,
    mut path: ResMut<TaughtPath>,
    mut outcome: ResMut<EditOutcome>,
) {
    for edit in edits.read() {
        match path.apply(&machine, edit) {
            Ok(true) => outcome.refusal = None,
            Ok(false) => {}
            Err(r) => {
                debug!("edit refused: {}", r.reason);
                outcome.refusal = Some(r);
            }
        }
    }
}

/// Saves the path atomically (the core's `Preset::save`) whenever it changed.
fn autosave(path: Res<TaughtPath>, target: Res<Autosave>, mut saved: Local<u64>, mut notices: ResMut<Notices>) {
    if path.revision == *saved {
        return;
    }
    *saved = path.revision;
    if let Err(e) = path.preset().save(&target.path) {
        notices.push(format!("could not autosave the path: {e}"));
    }
}

fn update_preview(path: Res<TaughtPath>, machine: Res<MachineRes>, mut preview: ResMut<PathPreview>) {
    if preview.revision != Some(path.revision) {
        *preview = PathPreview::of(&machine, &path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path of two reachable knots in an empty cell.
    pub(super) fn two_knot_path(m: &Machine) -> TaughtPath {
        let preset = Preset {
            name: None,
            description: None,
            payload_kg: 0.0,
            knots: Knots::Cartesian(vec![[4.0, 0.0, -1.0], [3.0, 3.0, 0.0]]),
            scene: Scene::default(),
            knot_tolerance_m: None,
        };
        TaughtPath::from_preset(m, &preset)
    }

    #[test]
    fn a_drag_is_one_undo_step() {
        let m = Machine::bundled().unwrap();
        let mut p = two_knot_path(&m);
        for i in 0..5 {
            let to = [4.0 + 0.1 * f64::from(i), 0.0, -1.0];
            assert_eq!(
                p.apply(
                    &m,
                    &PathEdit::Move {
                        knot: 0,
                        to,
                        drag: true
                    }
                ),
                Ok(true)
            );
        }
        p.apply(&m, &PathEdit::EndDrag).unwrap();
        assert_eq!(p.knots[0], [4.4, 0.0, -1.0]);
        p.apply(&m, &PathEdit::Undo).unwrap();
        assert_eq!(p.knots[0], [4.0, 0.0, -1.0]);
        assert!(!p.can_undo());
        p.apply(&m, &PathEdit::Redo).unwrap();
        assert_eq!(p.knots[0], [4.4, 0.0, -1.0]);
    }

    #[test]
    fn insert_append_delete_keep_every_knot_reachable() {
        let m = Machine::bundled().unwrap();
        let mut p = two_knot_path(&m);
        // The chord's midpoint (3.5, 1.5, -0.5) folds the stick past -157°: the joint midpoint is used.
        assert!(m.solve_knot(&[3.5, 1.5, -0.5], 1).is_err());
        p.apply(&m, &PathEdit::InsertAfter(0)).unwrap();
        assert_eq!(p.knots.len(), 3);
        let (qa, qb) = (
            m.solve_knot(&p.knots[0], 0).unwrap(),
            m.solve_knot(&p.knots[2], 2).unwrap(),
        );
        let mid = m.forward(&std::array::from_fn(|j| 0.5 * (qa[j] + qb[j])));
        assert_eq!(p.knots[1], mid);
        p.apply(&m, &PathEdit::Append).unwrap();
        assert_eq!(p.knots.len(), 4);
        assert!(p.joints.iter().all(Result::is_ok));
        p.apply(&m, &PathEdit::Delete(0)).unwrap();
        p.apply(&m, &PathEdit::Delete(0)).unwrap();
        assert!(p.apply(&m, &PathEdit::Delete(0)).is_err(), "a path keeps 2 knots");
        assert_eq!(p.knots.len(), 2);
    }

    #[test]
    fn tolerances_come_from_the_panel_else_the_preset_and_spare_the_ends() {
        let m = Machine::bundled().unwrap();
        let mut p = two_knot_path(&m);
        p.apply(&m, &PathEdit::Append).unwrap();
        assert_eq!(p.tolerances_m(0.0), vec![0.0; 3]);
        assert_eq!(p.tolerances_m(0.3), vec![0.0, 0.3, 0.0]);
        p.knot_tolerance_m = Some(KnotTolerance::PerKnot(vec![0.1, 0.2, 0.05]));
        assert_eq!(p.tolerances_m(0.0), vec![0.1, 0.2, 0.05]);
        assert_eq!(p.tolerances_m(0.3), vec![0.0, 0.3, 0.0], "the panel's value wins");
    }

    #[test]
    fn captures_append_or_replace_and_refuse_close_points() {
        let m = Machine::bundled().unwrap();
        let mut p = two_knot_path(&m);
        let at = [4.0, 2.0, -0.5];
        assert_eq!(p.apply(&m, &PathEdit::Capture { at, replace: None }), Ok(true));
        assert_eq!(p.knots.len(), 3);
        assert_eq!(p.knots[2], at);
        assert_eq!(p.joints[2].as_ref().unwrap(), &m.solve_knot(&at, 2).unwrap());
        // Too close to the last knot: refused, path unchanged.
        let near = [4.05, 2.0, -0.5];
        let r = p
            .apply(
                &m,
                &PathEdit::Capture {
                    at: near,
                    replace: None,
                },
            )
            .unwrap_err();
        assert!(r.reason.contains("mm from knot 2"), "{}", r.reason);
        assert_eq!(p.knots.len(), 3);
        // Re-capture knot 1 elsewhere; unreachable points are refused.
        let moved = [3.5, 2.5, -0.2];
        assert_eq!(
            p.apply(
                &m,
                &PathEdit::Capture {
                    at: moved,
                    replace: Some(1)
                }
            ),
            Ok(true)
        );
        assert_eq!(p.knots[1], moved);
        assert!(
            p.apply(
                &m,
                &PathEdit::Capture {
                    at: [20.0, 0.0, 0.0],
                    replace: None
                }
            )
            .is_err()
        );
        assert!(p.apply(&m, &PathEdit::Capture { at, replace: Some(7) }).is_err());
        p.apply(&m, &PathEdit::Undo).unwrap();
        assert_eq!(p.knots[1], [3.0, 3.0, 0.0]);
    }

    #[test]
    fn preview_passes_through_the_knots() {
        let m = Machine::bundled().unwrap();
        let p = two_knot_path(&m);
        let pv = PathPreview::of(&m, &p);
        assert!(pv.problem.is_none(), "{:?}", pv.problem);
        let (first, last) = (pv.points[0], pv.points[pv.points.len() - 1]);
        for i in 0..3 {
            assert!((first[i] - p.knots[0][i]).abs() < 1e-9);
            assert!((last[i] - p.knots[1][i]).abs() < 1e-9);
        }
    }
}

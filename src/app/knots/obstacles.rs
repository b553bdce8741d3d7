//! The work cell's edits (`PathEdit::SetObstacle`, `AddObstacle`, `DeleteObstacle`): an obstacle
//! moved by a drag or resized in the panel, added or removed, each checked for a valid shape,
//! undoable in the same history as the knots (the preset holds both), a drag merged into one
//! undo step.

use hydroplan_core::Obstacle;

use super::{Merge, Refusal, TaughtPath};

impl TaughtPath {
    /// Replaces obstacle `index`; `drag`: part of a drag, merged into one undo step. Refused when
    /// there is no such obstacle or its shape is not valid.
    pub(super) fn set_obstacle(&mut self, index: usize, obstacle: &Obstacle, drag: bool) -> Result<bool, Refusal> {
        let m = self.scene.obstacles.len();
        if index >= m {
            return Err(no_obstacle(index, m));
        }
        if self.scene.obstacles[index] == *obstacle {
            return Ok(false);
        }
        check_shape(obstacle)?;
        self.checkpoint(Some(Merge::Obstacle(index)).filter(|_| drag));
        self.scene.obstacles[index] = obstacle.clone();
        self.changed();
        Ok(true)
    }

    /// Adds an obstacle to the work cell; refused when its shape is not valid.
    pub(super) fn add_obstacle(&mut self, obstacle: &Obstacle) -> Result<bool, Refusal> {
        check_shape(obstacle)?;
        self.checkpoint(None);
        self.scene.obstacles.push(obstacle.clone());
        self.changed();
        Ok(true)
    }

    /// Removes obstacle `index` from the work cell; refused when there is no such obstacle.
    pub(super) fn delete_obstacle(&mut self, index: usize) -> Result<bool, Refusal> {
        let m = self.scene.obstacles.len();
        if index >= m {
            return Err(no_obstacle(index, m));
        }
        self.checkpoint(None);
        self.scene.obstacles.remove(index);
        self.changed();
        Ok(true)
    }
}

/// The core's sentence when the obstacle's shape is not valid (sizes must be positive).
fn check_shape(obstacle: &Obstacle) -> Result<(), Refusal> {
    obstacle.shape().map(|_| ()).map_err(|e| Refusal {
        knot: None,
        attempted: None,
        reason: e.to_string(),
    })
}

fn no_obstacle(index: usize, count: usize) -> Refusal {
    Refusal {
        knot: None,
        attempted: None,
        reason: format!("there is no obstacle {index}; the work cell has {count}"),
    }
}

#[cfg(test)]
mod tests {
    use hydroplan_core::{Machine, Obstacle};

    use super::super::PathEdit;
    use super::super::tests::two_knot_path;

    #[test]
    fn obstacle_edits_are_checked_merged_per_drag_and_undoable() {
        let m = Machine::bundled().unwrap();
        let mut p = two_knot_path(&m);
        let crate_ = Obstacle::boxed("crate", [5.0, 0.0, -1.5], [1.0, 1.0, 1.0], 0.0);
        assert_eq!(p.apply(&m, &PathEdit::AddObstacle(crate_.clone())), Ok(true));
        let rev = p.revision;
        // A drag of three steps is one undo step, and each step bumps the revision (re-plan, autosave).
        for x in [5.1, 5.2, 5.3] {
            assert_eq!(
                p.apply(
                    &m,
                    &PathEdit::SetObstacle {
                        index: 0,
                        obstacle: crate_.moved_to([x, 0.0, -1.5]),
                        drag: true
                    }
                ),
                Ok(true)
            );
        }
        p.apply(&m, &PathEdit::EndDrag).unwrap();
        assert_eq!(p.revision, rev + 3);
        assert_eq!(p.scene.obstacles[0].center_m(), Some([5.3, 0.0, -1.5]));
        assert_eq!(
            p.preset().scene.obstacles[0],
            p.scene.obstacles[0],
            "saved with the path"
        );
        // A size of zero is refused and changes nothing.
        let mut flat = crate_.clone();
        flat.cuboid.as_mut().unwrap().size_m[2] = 0.0;
        let r = p
            .apply(
                &m,
                &PathEdit::SetObstacle {
                    index: 0,
                    obstacle: flat,
                    drag: false,
                },
            )
            .unwrap_err();
        assert!(
            r.reason.contains("crate") && r.reason.contains("positive"),
            "{}",
            r.reason
        );
        assert!(
            p.apply(&m, &PathEdit::DeleteObstacle(3))
                .unwrap_err()
                .reason
                .contains("no obstacle 3")
        );
        p.apply(&m, &PathEdit::Undo).unwrap();
        assert_eq!(
            p.scene.obstacles[0].center_m(),
            Some([5.0, 0.0, -1.5]),
            "the whole drag undone at once"
        );
        p.apply(&m, &PathEdit::DeleteObstacle(0)).unwrap();
        assert!(p.scene.obstacles.is_empty());
        p.apply(&m, &PathEdit::Undo).unwrap();
        assert_eq!(p.scene.obstacles.len(), 1);
    }
}

//! The work cell panel: the clearance margin and the knot tolerance the planner works to, and
//! every obstacle's position and size (each change a [`PathEdit::SetObstacle`], undoable; a
//! size the core refuses is reported and the obstacle stays as it was).

use bevy_egui::egui::{self, RichText};
use hydroplan_core::Obstacle;

use crate::app::knots::PathEdit;
use crate::app::planning::PlanCommand;

use super::{Out, View};

/// Where a new obstacle appears: in front of the machine, on the ground (m, base frame).
const NEW_BOX_CENTER_M: [f64; 3] = [6.0, 0.0, -1.5];
/// A new obstacle's size (m).
const NEW_BOX_SIZE_M: [f64; 3] = [1.0, 1.0, 1.0];

pub(super) fn cell_panel(ui: &mut egui::Ui, view: &View, out: &mut Out) {
    ui.heading("Work cell");
    let mut o = view.planner.options;
    let mut tolerance_m = view.planner.knot_tolerance_m;
    egui::Grid::new("cell_options").num_columns(2).show(ui, |ui| {
        ui.label("Clearance margin (m)");
        ui.add(egui::DragValue::new(&mut o.clearance_margin_m).speed(0.01).range(0.0..=2.0))
            .on_hover_text("least distance the planner keeps between any arm part and an obstacle, the ground or the tracks");
        ui.end_row();
        ui.label("Knot tolerance (m)");
        ui.add(egui::DragValue::new(&mut tolerance_m).speed(0.01).range(0.0..=1.0))
            .on_hover_text("the planner may move every inner knot within this radius to shorten the motion (a search: seconds); 0 = the preset's tolerance, if any");
        ui.end_row();
    });
    if o != view.planner.options {
        out.plan.write(PlanCommand::SetOptions(o));
    }
    if tolerance_m != view.planner.knot_tolerance_m {
        out.plan.write(PlanCommand::SetKnotTolerance(tolerance_m));
    }
    if tolerance_m == 0.0 && view.path.knot_tolerance_m.is_some() {
        let t = view.path.tolerances_m(0.0);
        ui.label(
            RichText::new(format!(
                "preset's tolerance per knot: {}",
                t.iter().map(|r| format!("{r:.2}")).collect::<Vec<_>>().join(", ")
            ))
            .small(),
        );
    }
    match view.path.scene.ground_z_m {
        Some(z) => ui.label(format!("Ground at z = {z:.2} m")),
        None => ui.label("No ground in this cell"),
    };
    for (i, obstacle) in view.path.scene.obstacles.iter().enumerate() {
        let mut edited = obstacle.clone();
        let mut delete = false;
        egui::CollapsingHeader::new(format!(
            "{} ({})",
            obstacle.name,
            if obstacle.cylinder.is_some() { "cylinder" } else { "box" }
        ))
        .id_salt(("obstacle", i))
        .show(ui, |ui| {
            obstacle_ui(ui, i, &mut edited);
            delete = ui.button("Delete").clicked();
        });
        if delete {
            out.edit.write(PathEdit::DeleteObstacle(i));
        } else if edited != *obstacle {
            out.edit.write(PathEdit::SetObstacle {
                index: i,
                obstacle: edited,
                drag: false,
            });
        }
    }
    if ui
        .button("Add a box")
        .on_hover_text("a 1 m box in front of the machine; drag its grip in the 3D view to place it")
        .clicked()
    {
        let n = view.path.scene.obstacles.len() + 1;
        out.edit.write(PathEdit::AddObstacle(Obstacle::boxed(
            &format!("box {n}"),
            NEW_BOX_CENTER_M,
            NEW_BOX_SIZE_M,
            0.0,
        )));
    }
    ui.label(
        RichText::new(
            "Drag an obstacle's grip to move it (Shift: up and down). Links closer than the margin turn red.",
        )
        .small(),
    );
}

/// A length field (m).
fn metres(v: &mut f64) -> egui::DragValue<'_> {
    egui::DragValue::new(v).speed(0.02).max_decimals(2).suffix(" m")
}

/// Centre, and the box's size and yaw or the cylinder's radius and height.
fn obstacle_ui(ui: &mut egui::Ui, i: usize, o: &mut Obstacle) {
    egui::Grid::new(("obstacle_grid", i)).num_columns(4).show(ui, |ui| {
        let (centre, size) = match (&mut o.cuboid, &mut o.cylinder) {
            (Some(b), _) => (&mut b.center_m, Some((&mut b.size_m, &mut b.yaw_deg))),
            (None, Some(c)) => (&mut c.center_m, None),
            (None, None) => return,
        };
        ui.label("centre x y z");
        for v in centre.iter_mut() {
            ui.add(metres(v));
        }
        ui.end_row();
        if let Some((size, yaw)) = size {
            ui.label("size x y z");
            for v in size.iter_mut() {
                ui.add(metres(v).range(0.01..=50.0));
            }
            ui.end_row();
            ui.label("yaw");
            ui.add(egui::DragValue::new(yaw).speed(1.0).range(-180.0..=180.0).suffix("°"));
            ui.end_row();
        }
    });
    if let Some(c) = &mut o.cylinder {
        ui.horizontal(|ui| {
            ui.label("radius");
            ui.add(metres(&mut c.radius_m).range(0.01..=20.0));
            ui.label("height");
            ui.add(metres(&mut c.height_m).range(0.01..=50.0));
        });
    }
}

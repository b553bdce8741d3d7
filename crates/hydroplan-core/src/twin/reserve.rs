//! The price of flying (ours): the same request planned with each reserve r held back for the
//! feedback ([`PlanOptions::reserve`](crate::PlanOptions::reserve)) and each plan flown with the
//! tracking controller, so that the motion time a reserve costs stands beside the tracking it buys.

use super::{Feedback, fly};
use crate::error::Result;
use crate::machine::Machine;
use crate::planner::{PlanRequest, Progress, plan};

/// One reserve's plan and flight.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ReserveRow {
    /// The reserve r (fraction of the pump flow and of each relief above tank pressure).
    pub reserve: f64,
    /// The plan's motion time (s).
    pub motion_time_s: f64,
    /// When the flown grapple arrives at the last knot and rests (s), if it does.
    pub arrival_time_s: Option<f64>,
    /// Largest contour deviation of the flight (mm).
    pub max_contour_mm: f64,
    /// Distance from the last knot once settled, or at the flight's end if it never settles (mm).
    pub end_error_mm: f64,
}

/// Plans `req` with each of `reserves` (its other options kept) and flies each plan with
/// [`Feedback::Track`]; `done` hears each row as it is finished. The first reserve that cannot
/// be planned or flown ends the study with its error.
pub fn study_reserve(
    machine: &Machine,
    req: &PlanRequest,
    reserves: &[f64],
    done: &dyn Fn(&ReserveRow),
) -> Result<Vec<ReserveRow>> {
    reserves
        .iter()
        .map(|&reserve| {
            let mut r = req.clone();
            r.options.reserve = reserve;
            let p = plan(machine, &r, &Progress::none())?;
            let f = fly(machine, &p, Feedback::Track)?;
            let row = ReserveRow {
                reserve,
                motion_time_s: p.duration(),
                arrival_time_s: f.arrival_time_s,
                max_contour_mm: f.max_contour_m * 1e3,
                end_error_mm: f.end_error_m * 1e3,
            };
            done(&row);
            Ok(row)
        })
        .collect()
}

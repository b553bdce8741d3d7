//! The price of flying (ours): the same request planned with each reserve r held back for the
//! feedback ([`PlanOptions::reserve`](crate::PlanOptions::reserve)) and each plan flown with the
//! tracking controller, so that the motion time a reserve costs stands beside the tracking it buys.

use super::{Feedback, fly};
use crate::error::Result;
use crate::machine::Machine;
use crate::planner::{PlanRequest, Progress, plan};

/// One reserve's plan and flight (every figure `None` where the reserve leaves no plan).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReserveRow {
    /// The reserve r (fraction of the pump flow and of each relief above tank pressure).
    pub reserve: f64,
    /// The plan's motion time (s).
    pub motion_time_s: Option<f64>,
    /// When the flown grapple arrives at the last knot and rests (s), if it does.
    pub arrival_time_s: Option<f64>,
    /// Largest contour deviation of the flight (mm).
    pub max_contour_mm: Option<f64>,
    /// Distance from the last knot once settled, or at the flight's end if it never settles (mm).
    pub end_error_mm: Option<f64>,
    /// Why this reserve could not be planned or flown, if it could not.
    pub error: Option<String>,
}

/// Plans `req` with each of `reserves` (its other options kept) and flies each plan with
/// [`Feedback::Track`]; `done` hears each row as it is finished. A reserve that cannot be
/// planned or flown (a payload held above the relief it leaves, say) is a row with its error;
/// the study fails only where none can be planned.
pub fn study_reserve(
    machine: &Machine,
    req: &PlanRequest,
    reserves: &[f64],
    done: &dyn Fn(&ReserveRow),
) -> Result<Vec<ReserveRow>> {
    let mut first_error = None;
    let rows: Vec<ReserveRow> = reserves
        .iter()
        .map(|&reserve| {
            let mut r = req.clone();
            r.options.reserve = reserve;
            let flown = plan(machine, &r, &Progress::none()).and_then(|p| Ok((fly(machine, &p, Feedback::Track)?, p)));
            let row = match flown {
                Ok((f, p)) => ReserveRow {
                    reserve,
                    motion_time_s: Some(p.duration()),
                    arrival_time_s: f.arrival_time_s,
                    max_contour_mm: Some(f.max_contour_m * 1e3),
                    end_error_mm: Some(f.end_error_m * 1e3),
                    error: None,
                },
                Err(e) => {
                    let row = ReserveRow {
                        reserve,
                        motion_time_s: None,
                        arrival_time_s: None,
                        max_contour_mm: None,
                        end_error_mm: None,
                        error: Some(e.to_string()),
                    };
                    first_error.get_or_insert(e);
                    row
                }
            };
            done(&row);
            row
        })
        .collect();
    match first_error {
        Some(e) if rows.iter().all(|r| r.error.is_some()) => Err(e),
        _ => Ok(rows),
    }
}

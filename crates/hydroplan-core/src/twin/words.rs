//! A flight in words a trainer reads (ours): how close the grapple stays to the planned path and
//! when it arrives at the last knot against the plan's motion time, or, where it never arrives
//! or never settles, why and what to try. The CLI prints it under `plan --fly`, `route` and the
//! app can show the same line.

use super::flight::Flight;
use super::metrics::{ARRIVAL_RADIUS_M, MAX_SETTLE_S};

/// An arrival this close to the plan's motion time (s) reads "on time": the flight's samples
/// are 10 ms apart, so a closer figure says nothing.
const ON_TIME_S: f64 = 0.005;

/// What to try where a plan is not flown to its end: the planner's margin between the plan and
/// the machine's limits.
const TRY: &str = "plan with a larger reserve (--reserve)";

impl Flight {
    /// The flight in one line of words: the largest contour deviation and the arrival against
    /// the plan's motion time ([`Flight::motion_time_s`]), e.g. "flies within 46 mm of the path,
    /// arrives 0.11 s late (6.92 s)"; where the grapple never arrives within
    /// [`ARRIVAL_RADIUS_M`] of the last knot or never settles within [`MAX_SETTLE_S`] of the
    /// plan's end, it says so, how far it strayed, and what to try.
    pub fn summary(&self) -> String {
        let within = format!("{:.0} mm", self.max_contour_m * 1e3);
        let end_mm = format!("{:.0} mm", self.end_error_m * 1e3);
        let radius = format!("{:.0} mm", ARRIVAL_RADIUS_M * 1e3);
        match (self.arrival_time_s, self.settled_at_s) {
            (Some(t), Some(_)) => {
                let late = t - self.motion_time_s;
                let when = if late.abs() < ON_TIME_S {
                    "on time".to_string()
                } else if late > 0.0 {
                    format!("{late:.2} s late")
                } else {
                    format!("{:.2} s early", -late)
                };
                format!("flies within {within} of the path, arrives {when} ({t:.2} s)")
            }
            (Some(t), None) => format!(
                "flies within {within} of the path and reaches the last knot at {t:.2} s, but does not settle within {MAX_SETTLE_S} s of the plan's end ({end_mm} from the knot at the last sample); {TRY}"
            ),
            (None, Some(_)) => format!(
                "never arrives: strays up to {within} from the path and settles {end_mm} from the last knot (the arrival radius is {radius}); {TRY}"
            ),
            (None, None) => format!(
                "never arrives: strays up to {within} from the path and does not settle within {MAX_SETTLE_S} s of the plan's end ({end_mm} from the last knot at the last sample); {TRY}"
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{EnergyBudget, Feedback};
    use super::*;

    /// A flight of a 6.81 s plan with only the figures the words read set.
    fn flight(arrival: Option<f64>, settled: Option<f64>, max_contour_m: f64, end_error_m: f64) -> Flight {
        Flight {
            samples: Vec::new(),
            motion_time_s: 6.81,
            feedback: Feedback::Track,
            max_deviation_m: 0.0,
            rms_deviation_m: 0.0,
            end_deviation_m: 0.0,
            max_contour_m,
            rms_contour_m: 0.0,
            arrival_time_s: arrival,
            settled_at_s: settled,
            end_error_m,
            swing_overrun_rad: 0.0,
            makeup_samples: 0,
            port_relief_samples: 0,
            makeup_s: 0.0,
            port_relief_s: 0.0,
            max_pressure_pa: 0.0,
            max_over_relief_pa: 0.0,
            energy: EnergyBudget::default(),
            steps: 0,
        }
    }

    #[test]
    fn a_late_arrival_reads_its_delay_and_its_time() {
        let words = flight(Some(6.92), Some(7.4), 0.046, 0.01).summary();
        assert_eq!(words, "flies within 46 mm of the path, arrives 0.11 s late (6.92 s)");
    }

    #[test]
    fn an_arrival_at_the_plans_time_is_on_time_and_an_earlier_one_early() {
        let on = flight(Some(6.812), Some(7.3), 0.012, 0.005).summary();
        assert_eq!(on, "flies within 12 mm of the path, arrives on time (6.81 s)");
        let early = flight(Some(6.75), Some(7.3), 0.012, 0.005).summary();
        assert_eq!(early, "flies within 12 mm of the path, arrives 0.06 s early (6.75 s)");
    }

    #[test]
    fn a_flight_that_never_arrives_says_why_and_what_to_try() {
        let unsettled = flight(None, None, 0.312, 0.18).summary();
        assert!(
            unsettled.starts_with("never arrives: strays up to 312 mm from the path"),
            "{unsettled}"
        );
        assert!(unsettled.contains("does not settle within 3 s"), "{unsettled}");
        assert!(unsettled.contains("180 mm from the last knot"), "{unsettled}");
        assert!(unsettled.ends_with("a larger reserve (--reserve)"), "{unsettled}");

        let settled_away = flight(None, Some(9.0), 0.2, 0.082).summary();
        assert!(
            settled_away.contains("settles 82 mm from the last knot"),
            "{settled_away}"
        );
        assert!(settled_away.contains("the arrival radius is 50 mm"), "{settled_away}");
        assert!(settled_away.ends_with("(--reserve)"), "{settled_away}");

        let restless = flight(Some(7.0), None, 0.03, 0.07).summary();
        assert!(restless.contains("reaches the last knot at 7.00 s"), "{restless}");
        assert!(restless.contains("does not settle within 3 s"), "{restless}");
        assert!(!restless.contains("arrives"), "{restless}");
    }
}

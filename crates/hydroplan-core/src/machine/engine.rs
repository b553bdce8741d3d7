//! The engine driving the pumps (`engine.toml`): its rating, the pumps' share of it and their
//! efficiency, and its fuel-rate map, the (E2)–(E3) of `energy.rs`, which integrates them over a
//! motion.

use crate::hydraulics::Table;

/// The engine driving the pumps (`engine.toml`): its rating, the pumps' share of it and their
/// efficiency, and its fuel-rate map, (E2)–(E3).
#[derive(Debug, Clone, PartialEq)]
pub struct Engine {
    /// Rated brake power P_rated (W).
    pub rated_power_w: f64,
    /// Share of the rating left to the pumps; the rest drives the other loads, (E2).
    pub pump_share: f64,
    /// The pumps' overall efficiency η_pump, hydraulic over shaft power, (E2).
    pub pump_efficiency: f64,
    /// Fuel rate (g/s) against brake power (W), (E3): strictly increasing power from 0, fuel
    /// never falling.
    fuel_map: Table,
}

impl Engine {
    /// An engine from its rating (W), the pumps' share and efficiency, and its map as
    /// [brake power W, fuel g/s] points; `None` unless the map starts at 0 W with strictly
    /// increasing power and has at least two points (the loader checks the rest).
    pub fn new(rated_power_w: f64, pump_share: f64, pump_efficiency: f64, map: &[[f64; 2]]) -> Option<Self> {
        if map.first().map(|p| p[0]) != Some(0.0) {
            return None;
        }
        Some(Self {
            rated_power_w,
            pump_share,
            pump_efficiency,
            fuel_map: Table::new(map)?,
        })
    }

    /// The power the loads other than the pumps take all the time, (1 − share) P_rated (W), (E2).
    pub fn auxiliary_power_w(&self) -> f64 {
        (1.0 - self.pump_share) * self.rated_power_w
    }

    /// The hydraulic power the pumps deliver at the engine's rating, share · η_pump · P_rated (W):
    /// what the pump curve of eq. (3.23) is drawn at.
    pub fn pump_hydraulic_rating_w(&self) -> f64 {
        self.rated_power_w * self.pump_share * self.pump_efficiency
    }

    /// Brake power P_b = P_h / η_pump + (1 − share) P_rated (W) for both pumps' hydraulic power
    /// P_h (W, negative read as 0), (E2).
    pub fn brake_power_w(&self, pump_hydraulic_power_w: f64) -> f64 {
        pump_hydraulic_power_w.max(0.0) / self.pump_efficiency + self.auxiliary_power_w()
    }

    /// Fuel rate of the map at brake power P_b (W), (E3) (g/s): linear between its points, the
    /// last piece extended beyond the last one, the no-load rate at and below 0.
    pub fn fuel_rate_at_brake_power_g_per_s(&self, brake_power_w: f64) -> f64 {
        let pts: Vec<(f64, f64)> = self.fuel_map.points().collect();
        let n = pts.len();
        let ((p0, f0), (p1, f1)) = (pts[n - 2], pts[n - 1]);
        if brake_power_w > p1 {
            f1 + (brake_power_w - p1) * (f1 - f0) / (p1 - p0)
        } else {
            self.fuel_map.eval(brake_power_w)
        }
    }

    /// Fuel rate (g/s) at both pumps' hydraulic power P_h (W), (E2)–(E3): at P_h = 0 the engine
    /// still drives the other loads and burns the map's rate at that brake power.
    pub fn fuel_rate_g_per_s(&self, pump_hydraulic_power_w: f64) -> f64 {
        self.fuel_rate_at_brake_power_g_per_s(self.brake_power_w(pump_hydraulic_power_w))
    }

    /// Fuel (g) over samples (t in s, both pumps' hydraulic power in W), the trapezoid of (E4) on
    /// the fuel rate; 0 with fewer than two samples.
    pub fn fuel_g(&self, samples: &[(f64, f64)]) -> f64 {
        samples
            .windows(2)
            .map(|w| 0.5 * (w[1].0 - w[0].0) * (self.fuel_rate_g_per_s(w[0].1) + self.fuel_rate_g_per_s(w[1].1)))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn engine() -> Engine {
        crate::machine::Machine::bundled().unwrap().engine
    }

    #[test]
    fn fuel_map_interpolates_and_idles_at_zero_pump_power() {
        let e = engine();
        let pts: Vec<(f64, f64)> = e.fuel_map.points().collect();
        let (idle, last) = (pts[0], pts[pts.len() - 1]);
        assert_eq!(idle.0, 0.0);
        // No hydraulic power: the other loads alone, on the map between its first two points.
        let aux = e.auxiliary_power_w();
        assert_relative_eq!(aux, (1.0 - e.pump_share) * e.rated_power_w, max_relative = 1e-15);
        let (p1, f1) = pts[1];
        let want = idle.1 + aux * (f1 - idle.1) / p1;
        assert_relative_eq!(e.fuel_rate_g_per_s(0.0), want, max_relative = 1e-12);
        assert_relative_eq!(e.fuel_rate_at_brake_power_g_per_s(0.0), idle.1, max_relative = 1e-15);
        // At the pumps' rating the engine gives its rating, and burns the map's last point.
        assert_relative_eq!(
            e.brake_power_w(e.pump_hydraulic_rating_w()),
            e.rated_power_w,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            e.fuel_rate_g_per_s(e.pump_hydraulic_rating_w()),
            last.1,
            max_relative = 1e-12
        );
        // Linear between points: the midpoint of a piece is the mean of its ends.
        for w in pts.windows(2) {
            let mid = e.fuel_rate_at_brake_power_g_per_s(0.5 * (w[0].0 + w[1].0));
            assert_relative_eq!(mid, 0.5 * (w[0].1 + w[1].1), max_relative = 1e-12);
        }
        // Never falling with power; negative power is read as none.
        let rates: Vec<f64> = (0..=100).map(|i| e.fuel_rate_g_per_s(i as f64 * 1e3)).collect();
        assert!(rates.windows(2).all(|w| w[1] >= w[0]));
        assert_eq!(e.fuel_rate_g_per_s(-5e3), e.fuel_rate_g_per_s(0.0));
    }

    #[test]
    fn fuel_of_constant_power_is_rate_times_time() {
        let e = engine();
        let p = 30e3;
        let samples: Vec<(f64, f64)> = (0..=10).map(|i| (0.3 * i as f64, p)).collect();
        assert_relative_eq!(e.fuel_g(&samples), 3.0 * e.fuel_rate_g_per_s(p), max_relative = 1e-12);
        assert_eq!(e.fuel_g(&samples[..1]), 0.0);
    }
}

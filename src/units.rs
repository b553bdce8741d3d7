//! Display units: the core is SI (m, rad, m³/s, Pa); the app's panels and the figures show deg, L/min, MPa.

/// m³/s → L/min.
pub fn lpm(q_m3_s: f64) -> f64 {
    q_m3_s * 60_000.0
}

/// Pa → MPa.
pub fn mpa(p_pa: f64) -> f64 {
    p_pa * 1e-6
}

/// rad → deg (also rad/s → deg/s, rad/s² → deg/s²).
pub fn deg(rad: f64) -> f64 {
    rad.to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_match_the_csv_export() {
        // The core's CSV writes L/min as 60 000 × m³/s and MPa as Pa / 1e6.
        assert!((lpm(0.003) - 180.0).abs() < 1e-9);
        assert!((mpa(31.4e6) - 31.4).abs() < 1e-12);
        assert!((deg(std::f64::consts::PI) - 180.0).abs() < 1e-12);
    }
}

//! The valve laws of the dynamic twin, smoothed so that an implicit solver's Newton steps
//! converge (ours): the orifice of eq. (2.10) with a laminar region near zero pressure drop, a
//! check valve that opens over a small width, and a relief valve with a linear override.

/// Orifice flow k a √ΔP of eq. (2.10), made laminar below `laminar` (Pa): k a ΔP / (ΔP² + δ²)^¼.
///
/// Far above δ it is eq. (2.10) with the sign of ΔP (within 0.3 % at 10 δ); at ΔP → 0 its slope
/// is k a / √δ instead of unbounded. The flow has the sign of the drop, so k a φ ΔP ≥ 0: an
/// orifice never makes energy.
#[inline]
pub fn orifice(k_a: f64, dp: f64, laminar: f64) -> f64 {
    k_a * dp / (dp * dp + laminar * laminar).sqrt().sqrt()
}

/// The opening of a check valve at drop ΔP (0 shut … 1 open): ½ (1 + tanh(ΔP / w)), open over a
/// width w (Pa) about zero instead of switching at it.
#[inline]
pub fn check_opening(dp: f64, width: f64) -> f64 {
    0.5 * (1.0 + (dp / width).tanh())
}

/// Flow through an orifice behind a check valve: [`orifice`] × [`check_opening`] (forward only,
/// to within the opening width).
#[inline]
pub fn checked_orifice(k_a: f64, dp: f64, laminar: f64) -> f64 {
    orifice(k_a, dp, laminar) * check_opening(dp, laminar)
}

/// Relief flow at pressure p against setting `p_set`: q_full (p − p_set) / Δp_override past the
/// setting, smoothed over `width` (Pa) at the setting (a softplus), zero well below it.
#[inline]
pub fn relief(p: f64, p_set: f64, override_at_full: f64, q_full: f64, width: f64) -> f64 {
    let x = (p - p_set) / width;
    // softplus(x) = ln(1 + eˣ), written so that it neither overflows nor loses the tail.
    let soft = if x > 30.0 { x } else { x.exp().ln_1p() };
    q_full * width * soft / override_at_full
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_orifice_is_eq_2_10_above_the_laminar_region_and_linear_at_zero() {
        let (ka, d) = (2.0e-6, 2.0e4);
        for dp in [10.0 * d, 1e6, 3.5e7_f64] {
            let turbulent = ka * dp.sqrt();
            assert_relative_eq!(orifice(ka, dp, d), turbulent, max_relative = 3e-3);
            assert_relative_eq!(orifice(ka, -dp, d), -turbulent, max_relative = 3e-3);
        }
        // Slope at zero: k a / √δ, from a central difference.
        let h = 1e-3;
        let slope = (orifice(ka, h, d) - orifice(ka, -h, d)) / (2.0 * h);
        assert_relative_eq!(slope, ka / d.sqrt(), max_relative = 1e-6);
    }

    #[test]
    fn a_check_valve_passes_forward_and_stops_backward_flow() {
        let (ka, d) = (2.0e-6, 2.0e4);
        assert_relative_eq!(checked_orifice(ka, 1e6, d), orifice(ka, 1e6, d), max_relative = 1e-12);
        assert!(checked_orifice(ka, -1e6, d).abs() < 1e-20);
        // Never against the drop: the product flow × drop is a loss at every drop.
        for i in -50..=50 {
            let dp = f64::from(i) * 1e3;
            assert!(checked_orifice(ka, dp, d) * dp >= 0.0);
        }
    }

    #[test]
    fn the_relief_opens_past_its_setting_with_its_override() {
        let (set, over, q, w) = (35e6, 1.5e6, 200.0 / 60_000.0, 2e4);
        assert!(relief(set - 20.0 * w, set, over, q, w) < 1e-9 * q);
        assert_relative_eq!(relief(set + over, set, over, q, w), q, max_relative = 1e-3);
        assert_relative_eq!(relief(set + 0.5 * over, set, over, q, w), 0.5 * q, max_relative = 2e-3);
    }
}

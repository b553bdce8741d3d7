//! Bracketing root finders shared by the circuit solves (`hydraulics`), the exact λ (`scaling`)
//! and the time-optimal parameterization (`topp`), which all lie above this module.
//!
//! Numerical failure is a value: a root finder whose bracket holds no sign change returns `None`
//! and never panics or loops (a trace event; the caller, which knows whether an end of its
//! bracket is the answer or a fallback, says which at debug level). Every iteration limit
//! reached and every end taken here is a debug event.

/// Most steps [`brent_value`] takes before it returns its last iterate.
pub(crate) const MAX_STEPS: usize = 200;

/// Brent's method (Brent 1973, as in Press et al. 1992, `zbrent`) on a bracket [a, b] of a
/// function that changes sign there: the root to within `x_tol`, or as soon as |f| ≤ `y_tol`.
/// `None` when f does not change sign (it never panics or loops: at most [`MAX_STEPS`] steps).
///
/// Hand-written because it is the planner's hot path (nested in the exact λ's root on every
/// sample): the `roots` crate's version evaluates f at a bracket end again on every step.
pub(crate) fn brent(a: f64, b: f64, mut f: impl FnMut(f64) -> f64, x_tol: f64, y_tol: f64) -> Option<f64> {
    let (fa, fb) = (f(a), f(b));
    brent_from(a, fa, b, fb, f, x_tol, y_tol)
}

/// [`brent`] when f(a) and f(b) are already known.
pub(crate) fn brent_from(
    a: f64,
    fa: f64,
    b: f64,
    fb: f64,
    f: impl FnMut(f64) -> f64,
    x_tol: f64,
    y_tol: f64,
) -> Option<f64> {
    brent_value(a, fa, b, fb, f, x_tol, y_tol).map(|(x, _)| x)
}

/// [`brent_from`] returning f at the root too (the caller need not evaluate it again).
pub(crate) fn brent_value(
    a: f64,
    fa: f64,
    b: f64,
    fb: f64,
    mut f: impl FnMut(f64) -> f64,
    x_tol: f64,
    y_tol: f64,
) -> Option<(f64, f64)> {
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    if fa == 0.0 {
        return Some((a, fa));
    }
    if fb == 0.0 {
        return Some((b, fb));
    }
    if fa.signum() == fb.signum() || !(fa.is_finite() && fb.is_finite()) {
        tracing::trace!(a, b, fa, fb, "brent: no sign change on the bracket, no root");
        return None;
    }
    let (mut c, mut fc) = (b, fb);
    let (mut d, mut e) = (b - a, b - a);
    for _ in 0..MAX_STEPS {
        if fb.signum() == fc.signum() {
            (c, fc) = (a, fa);
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            (a, fa) = (b, fb);
            (b, fb) = (c, fc);
            (c, fc) = (a, fa);
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * x_tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol || fb.abs() <= y_tol || fb == 0.0 {
            return Some((b, fb));
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation, or the secant when only two points are distinct.
            let s = fb / fa;
            let (mut p, mut q) = if a == c {
                (2.0 * xm * s, 1.0 - s)
            } else {
                let (qq, r) = (fa / fc, fb / fc);
                (
                    s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0)),
                    (qq - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            if 2.0 * p < (3.0 * xm * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        (a, fa) = (b, fb);
        b += if d.abs() > tol { d } else { tol.copysign(xm) };
        fb = f(b);
    }
    tracing::debug!(
        b,
        fb,
        x_tol,
        "brent: not converged in {MAX_STEPS} steps, taking the last iterate"
    );
    Some((b, fb))
}

/// Highest degree of a polynomial [`polynomial_roots`] takes: the quintic pieces of the joint
/// spline (eqs. (3.1)/(3.2)).
pub(crate) const MAX_DEGREE: usize = 5;

/// At most [`MAX_DEGREE`] roots of a polynomial, in increasing order (no allocation: the
/// time-optimal parameterization asks for them on every grid interval).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Roots {
    at: [f64; MAX_DEGREE],
    len: usize,
}

impl Roots {
    /// The roots found.
    pub(crate) fn as_slice(&self) -> &[f64] {
        &self.at[..self.len]
    }
}

/// The roots of the polynomial Σ c_i x^i (degree at most [`MAX_DEGREE`]) strictly inside
/// (lo, hi): the roots of its derivative split [lo, hi] into spans on which it is monotone
/// ([`monotone_roots`]). An identically zero polynomial has none.
pub(crate) fn polynomial_roots(c: &[f64], lo: f64, hi: f64) -> Roots {
    let degree = c.iter().rposition(|v| *v != 0.0).unwrap_or(0);
    assert!(degree <= MAX_DEGREE, "polynomial of degree {degree}");
    if degree <= 1 {
        return monotone_roots(c, lo, hi, &[]);
    }
    let mut derivative = [0.0; MAX_DEGREE];
    for i in 1..=degree {
        derivative[i - 1] = i as f64 * c[i];
    }
    let critical = polynomial_roots(&derivative[..degree], lo, hi);
    monotone_roots(c, lo, hi, critical.as_slice())
}

/// The roots of the polynomial Σ c_i x^i strictly inside (lo, hi), given the roots `critical`
/// of its derivative there (increasing), between which it is monotone: Brent's method finds the
/// one root of each span whose ends differ in sign, to a part in 10¹² of hi − lo; a critical
/// point where the polynomial is zero is a root too.
pub(crate) fn monotone_roots(c: &[f64], lo: f64, hi: f64, critical: &[f64]) -> Roots {
    let p = |x: f64| c.iter().rev().fold(0.0, |acc, ci| acc * x + ci);
    let tol = 1e-12 * (hi - lo);
    let mut roots = Roots {
        at: [0.0; MAX_DEGREE],
        len: 0,
    };
    let (mut a, mut fa) = (lo, p(lo));
    for &b in critical.iter().chain([&hi]) {
        let fb = p(b);
        // A root on a span's end (a root of the derivative too) is that end.
        let root = if fb == 0.0 && b < hi {
            Some(b)
        } else if fa * fb < 0.0 {
            brent_from(a, fa, b, fb, p, tol, 0.0)
        } else {
            None
        };
        if let Some(r) = root
            && roots.len < MAX_DEGREE
        {
            roots.at[roots.len] = r;
            roots.len += 1;
        }
        (a, fa) = (b, fb);
    }
    roots
}

/// The largest x in [lo, hi] found with f(x) ≤ 0, for f rising from f(lo) ≤ 0 to f(hi) > 0: a
/// root to 1e-12 (absolute; flows in m³/s), always on the side where f ≤ 0. Without a sign
/// change (the caller's test and this solve can differ by rounding) it takes an end: `hi` where
/// f(hi) ≤ 0, else `lo`.
pub(crate) fn largest_within(lo: f64, hi: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    let (f_lo, f_hi) = (f(lo), f(hi));
    if f_hi <= 0.0 {
        tracing::debug!(lo, hi, f_hi, "largest_within: f ≤ 0 at the upper end, taking it");
        return hi;
    }
    if !(f_lo <= 0.0) {
        tracing::debug!(lo, hi, f_lo, "largest_within: f > 0 at the lower end, taking it");
        return lo;
    }
    let mut best = lo;
    let root = brent_value(
        lo,
        f_lo,
        hi,
        f_hi,
        |x| {
            let y = f(x);
            if y <= 0.0 && x > best {
                best = x;
            }
            y
        },
        1e-12,
        0.0,
    );
    match root {
        Some((x, y)) if y <= 0.0 && x > best => x,
        _ => best,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn brent_finds_bracketed_roots_and_refuses_unbracketed_ones() {
        let r = brent(0.0, 2.0, |x| x * x * x - 2.0, 1e-14, 0.0).unwrap();
        assert_relative_eq!(r, 2f64.cbrt(), epsilon = 1e-12);
        assert!(brent(2.0, 3.0, |x| x * x - 2.0, 1e-12, 0.0).is_none());
        // A kinked, piecewise function still converges.
        let r = brent(
            -1.0,
            1.0,
            |x| if x < 0.3 { 1.0 - x / 0.3 } else { -(x - 0.3) },
            1e-13,
            0.0,
        )
        .unwrap();
        assert_relative_eq!(r, 0.3, epsilon = 1e-12);
    }

    #[test]
    fn largest_within_stays_on_the_feasible_side_and_takes_an_end_without_a_sign_change() {
        let x = largest_within(0.0, 2.0, |x| x * x - 2.0);
        assert!(x * x - 2.0 <= 0.0 && (x - 2f64.sqrt()).abs() <= 1e-11, "{x}");
        assert_eq!(largest_within(0.0, 1.0, |x| x - 3.0), 1.0);
        assert_eq!(largest_within(0.0, 1.0, |x| x + 3.0), 0.0);
        assert_eq!(largest_within(0.0, 1.0, |_| f64::NAN), 0.0);
    }

    #[test]
    fn polynomial_roots_are_the_sign_changes_inside_the_span() {
        // (x − 0.2)(x − 0.5)(x − 0.9)(x + 1) = x⁴ − 0.6 x³ − 0.87 x² + 0.64 x − 0.09: the three
        // roots inside (0, 1) in order, not the one outside.
        let r = polynomial_roots(&[-0.09, 0.64, -0.87, -0.6, 1.0], 0.0, 1.0);
        let r = r.as_slice();
        assert_eq!(r.len(), 3, "{r:?}");
        for (got, want) in r.iter().zip([0.2, 0.5, 0.9]) {
            assert_relative_eq!(*got, want, epsilon = 1e-11);
        }
        // A double root is a zero of the derivative too; a constant has no root; trailing zeros are
        // no degree.
        let r = polynomial_roots(&[0.25, -1.0, 1.0], 0.0, 1.0);
        assert_eq!(r.as_slice(), &[0.5]);
        assert!(polynomial_roots(&[3.0, 0.0, 0.0], 0.0, 1.0).as_slice().is_empty());
        let r = polynomial_roots(&[-0.5, 1.0, 0.0, 0.0], 0.0, 1.0);
        let r = r.as_slice();
        assert_eq!(r.len(), 1);
        assert_relative_eq!(r[0], 0.5, epsilon = 1e-12);
    }
}

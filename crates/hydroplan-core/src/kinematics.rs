//! Forward and inverse kinematics of the swing-boom-stick arm (Appendix A).

use crate::error::{Error, Result};

/// Joint angles [θ1 swing, θ2 boom, θ3 stick] in radians (Table A.1 convention).
pub type Joints = [f64; 3];

/// Names of the three joints, in order, as the URDF and the user see them.
pub const JOINT_NAMES: [&str; 3] = ["swing", "boom", "stick"];

/// Lower and upper limit of one joint in radians; `None` for the unbounded swing (Table A.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// Lowest allowed angle, rad.
    pub min: f64,
    /// Highest allowed angle, rad.
    pub max: f64,
}

impl Limit {
    /// Whether a joint at `angle` sits on this limit and `direction` (any rate or command, by
    /// its sign) would drive it past: such a joint is held.
    pub fn holds(&self, angle: f64, direction: f64) -> bool {
        (angle <= self.min + 1e-12 && direction < 0.0) || (angle >= self.max - 1e-12 && direction > 0.0)
    }
}

/// Link parameters a1, d1, a2, a3 of Table A.1 and the joint limits, read from the URDF.
#[derive(Debug, Clone, PartialEq)]
pub struct Kinematics {
    /// Offset of the boom pin ahead of the swing axis, a1 (m).
    pub a1: f64,
    /// Sideways offset of the boom pin, d1 (m).
    pub d1: f64,
    /// Boom length, pin to pin, a2 (m).
    pub a2: f64,
    /// Stick length, pin to end-effector, a3 (m).
    pub a3: f64,
    /// Limits per joint; `None` = unbounded.
    pub limits: [Option<Limit>; 3],
}

impl Kinematics {
    /// The range of joint `j` (rad): its limits, or for an unbounded joint one full turn
    /// [−π, π], which holds every angle a revolute joint can take up to whole turns. The one rule
    /// for a joint without limits, wherever a range is needed.
    pub fn range(&self, j: usize) -> Limit {
        self.limits[j].unwrap_or(Limit {
            min: -std::f64::consts::PI,
            max: std::f64::consts::PI,
        })
    }

    /// End-effector position in the base frame, eq. (A.2).
    pub fn forward(&self, q: &Joints) -> [f64; 3] {
        let (s1, c1) = q[0].sin_cos();
        let reach = self.a1 + self.a2 * q[1].cos() + self.a3 * (q[1] + q[2]).cos();
        [
            c1 * reach + self.d1 * s1,
            s1 * reach - self.d1 * c1,
            self.a2 * q[1].sin() + self.a3 * (q[1] + q[2]).sin(),
        ]
    }

    /// Joint angles for an end-effector position, elbow up, eq. (A.6); `knot` names the point in errors.
    ///
    /// Swing comes out in (-π, π]; the caller unwraps it along a path.
    pub fn inverse(&self, p: &[f64; 3], knot: usize) -> Result<Joints> {
        let [x, y, z] = *p;
        let unreachable = |reason: String| Error::Unreachable {
            knot,
            point: *p,
            reason,
        };
        if !(x.is_finite() && y.is_finite() && z.is_finite()) {
            return Err(Error::NotFinite {
                what: format!("knot {knot} coordinate"),
                value: [x, y, z].into_iter().find(|v| !v.is_finite()).unwrap_or(f64::NAN),
            });
        }
        let rho2 = x * x + y * y - self.d1 * self.d1;
        if rho2 <= 0.0 {
            return Err(unreachable(format!("it is within {:.2} m of the swing axis", self.d1)));
        }
        let r = rho2.sqrt() - self.a1;
        let theta1 = ((r + self.a1) * y + self.d1 * x).atan2((r + self.a1) * x - self.d1 * y);
        let l = (r * r + z * z).sqrt();
        let (lo, hi) = ((self.a2 - self.a3).abs(), self.a2 + self.a3);
        if l > hi {
            return Err(unreachable(format!(
                "it is {l:.2} m from the boom pin, beyond the arm's full reach of {hi:.2} m"
            )));
        }
        if l < lo {
            return Err(unreachable(format!(
                "it is {l:.2} m from the boom pin, closer than the folded arm's {lo:.2} m"
            )));
        }
        let cos2 = ((self.a2 * self.a2 + l * l - self.a3 * self.a3) / (2.0 * self.a2 * l)).clamp(-1.0, 1.0);
        let cos3 = ((self.a2 * self.a2 + self.a3 * self.a3 - l * l) / (2.0 * self.a2 * self.a3)).clamp(-1.0, 1.0);
        let theta2 = z.atan2(r) + cos2.acos();
        let theta3 = -std::f64::consts::PI + cos3.acos();
        Ok([theta1, theta2, theta3])
    }

    /// Checks each joint against its limit (Table A.1), naming the first one out of range.
    pub fn check_limits(&self, q: &Joints, knot: usize) -> Result<()> {
        for (j, lim) in self.limits.iter().enumerate() {
            if let Some(lim) = lim {
                let tol = 1e-9;
                if q[j] < lim.min - tol || q[j] > lim.max + tol {
                    return Err(Error::JointLimit {
                        knot,
                        joint: JOINT_NAMES[j],
                        value: q[j].to_degrees(),
                        min: lim.min.to_degrees(),
                        max: lim.max.to_degrees(),
                    });
                }
            }
        }
        Ok(())
    }

    /// Inverse kinematics followed by the limit check: a valid joint knot or the reason it is not.
    pub fn solve_knot(&self, p: &[f64; 3], knot: usize) -> Result<Joints> {
        let q = self.inverse(p, knot)?;
        self.check_limits(&q, knot)?;
        Ok(q)
    }

    /// Translational Jacobian ∂p/∂θ (3×3, columns per joint), the derivative of eq. (A.2).
    pub fn jacobian(&self, q: &Joints) -> [[f64; 3]; 3] {
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let (s23, c23) = (q[1] + q[2]).sin_cos();
        let reach = self.a1 + self.a2 * c2 + self.a3 * c23;
        let dreach2 = -self.a2 * s2 - self.a3 * s23;
        let dreach3 = -self.a3 * s23;
        // rows x, y, z; columns θ1, θ2, θ3
        [
            [-s1 * reach + self.d1 * c1, c1 * dreach2, c1 * dreach3],
            [c1 * reach + self.d1 * s1, s1 * dreach2, s1 * dreach3],
            [0.0, self.a2 * c2 + self.a3 * c23, self.a3 * c23],
        ]
    }

    /// End-effector velocity ṗ = J(θ) θ̇ (m/s), the time derivative of eq. (A.2) through
    /// [`Kinematics::jacobian`]: the grapple's Cartesian velocities of Fig. 4.40.
    pub fn velocity(&self, q: &Joints, qd: &Joints) -> [f64; 3] {
        let jac = self.jacobian(q);
        jac.map(|row| row[0] * qd[0] + row[1] * qd[1] + row[2] * qd[2])
    }
}

/// Shifts `angle` by whole turns to lie within π of `reference` (unwrapping swing along a path).
pub fn unwrap_near(angle: f64, reference: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    angle - ((angle - reference) / tau).round() * tau
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    pub(crate) fn table_a1() -> Kinematics {
        Kinematics {
            a1: 0.31,
            d1: 0.12,
            a2: 5.19,
            a3: 1.8,
            limits: [
                None,
                Some(Limit {
                    min: (-27f64).to_radians(),
                    max: 45f64.to_radians(),
                }),
                Some(Limit {
                    min: (-157f64).to_radians(),
                    max: (-25f64).to_radians(),
                }),
            ],
        }
    }

    #[test]
    fn inverse_undoes_forward_over_the_joint_range() {
        let k = table_a1();
        for s in [-170.0f64, -60.0, 0.0, 35.0, 120.0] {
            for b in [-27.0f64, -5.0, 20.0, 45.0] {
                for st in [-157.0f64, -100.0, -60.0, -25.0] {
                    let q = [s.to_radians(), b.to_radians(), st.to_radians()];
                    let p = k.forward(&q);
                    let back = k.inverse(&p, 0).unwrap();
                    for j in 0..3 {
                        assert_relative_eq!(back[j], q[j], epsilon = 1e-9);
                    }
                }
            }
        }
    }

    #[test]
    fn example2_start_is_the_thesis_angles_and_its_printed_point_is_beyond_their_printing() {
        // Sec. 4.2 prints [4.352, -0.12, -1.757] m for [0, -4.4121, -126.67] deg. At swing 0,
        // eq. (A.2) puts y at −d1 exactly, as printed. An angle printed to its last digit is off
        // by at most half a unit (δθ), which moves the tip by at most a2 |δθ2| + a3 (|δθ2| + |δθ3|),
        // plus half a unit of the printed metre: the printed x lies beyond that (z too, barely),
        // so the print is not this point (presets/example2_straight_line.toml takes the angles as
        // truth) and x and z are checked against the planar arm worked by hand instead.
        let k = table_a1();
        let q = [0.0, (-4.4121f64).to_radians(), (-126.67f64).to_radians()];
        let p = k.forward(&q);
        let (d2, d3) = (0.00005f64.to_radians(), 0.005f64.to_radians());
        let printing = k.a2 * d2 + k.a3 * (d2 + d3) + 0.0005;
        assert_relative_eq!(p[1], -0.12, epsilon = 1e-12);
        assert!((p[0] - 4.352).abs() > printing, "x = {} agrees with the print", p[0]);
        let reach = k.a1 + k.a2 * q[1].cos() + k.a3 * (q[1] + q[2]).cos();
        assert_relative_eq!(p[0], reach, epsilon = 1e-12);
        assert_relative_eq!(p[2], k.a2 * q[1].sin() + k.a3 * (q[1] + q[2]).sin(), epsilon = 1e-12);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let k = table_a1();
        let q = [0.4, 0.2, -1.3];
        let jac = k.jacobian(&q);
        let h = 1e-6;
        for j in 0..3 {
            let mut qp = q;
            let mut qm = q;
            qp[j] += h;
            qm[j] -= h;
            let (pp, pm) = (k.forward(&qp), k.forward(&qm));
            for i in 0..3 {
                assert_relative_eq!(jac[i][j], (pp[i] - pm[i]) / (2.0 * h), epsilon = 1e-6);
            }
        }
    }

    #[test]
    fn velocity_is_the_time_derivative_of_the_forward_kinematics() {
        // θ(t) = q + t θ̇: ṗ at t = 0 against a central difference of FK(θ(t)).
        let k = table_a1();
        let (q, qd) = ([0.4, 0.2, -1.3], [0.3, -0.2, 0.5]);
        let h = 1e-6;
        let at = |t: f64| k.forward(&std::array::from_fn(|j| q[j] + t * qd[j]));
        let (pp, pm) = (at(h), at(-h));
        let v = k.velocity(&q, &qd);
        for i in 0..3 {
            assert_relative_eq!(v[i], (pp[i] - pm[i]) / (2.0 * h), epsilon = 1e-6);
        }
    }

    #[test]
    fn unreachable_and_limit_errors_name_the_knot() {
        let k = table_a1();
        assert!(matches!(
            k.inverse(&[20.0, 0.0, 0.0], 3),
            Err(Error::Unreachable { knot: 3, .. })
        ));
        // Elbow-up IK of a point needing the stick beyond -25 deg (arm almost straight).
        let p = k.forward(&[0.0, 0.0, (-10f64).to_radians()]);
        assert!(matches!(
            k.solve_knot(&p, 2),
            Err(Error::JointLimit {
                knot: 2,
                joint: "stick",
                ..
            })
        ));
    }

    #[test]
    fn unwrap_keeps_swing_continuous() {
        assert_relative_eq!(unwrap_near(-3.1, 3.1), -3.1 + std::f64::consts::TAU, epsilon = 1e-12);
        assert_relative_eq!(unwrap_near(0.5, 0.4), 0.5, epsilon = 1e-12);
    }
}

//! Actuators: the cylinder–linkage geometry X(θ), J(θ) of eqs. (2.5)–(2.8), force F = T/J (2.3),
//! desired flow Q_d = θ̇ J A (2.25), and the swing motor of eqs. (2.18)–(2.21).

/// Joint speed below which an actuator counts as still (rad/s): the rounding of a state at rest
/// (a spline's velocity at its end reads 1e-16, not 0), far below any speed a valve meters.
pub const STILL_BELOW_RAD_S: f64 = 1e-12;

/// What an actuator asks of its valve at one instant: flows and the pressure its load needs.
///
/// Inlet/outlet follow the direction of motion: a cylinder extending takes oil on the cap side
/// and returns it from the rod side, retracting the other way round (Sec. 2.1.2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Demand {
    /// Desired inflow Q_i = Ẋ A_i (or n θ̇ D_m), m³/s, ≥ 0; eq. (2.25) / (3.27).
    pub q_in: f64,
    /// Outflow Q_o = Ẋ A_o, m³/s, ≥ 0; eq. (3.17) / (3.30).
    pub q_out: f64,
    /// Load pressure on the inlet side F_dir / A_i (Pa), from eq. (3.21) or (3.45).
    pub p_load: f64,
    /// A_o / A_i: how outlet back-pressure adds to inlet pressure, eq. (3.21).
    pub area_ratio: f64,
    /// Whether the actuator moves; a still actuator is held by its closed valve.
    pub moving: bool,
    /// Pressure (Pa) on the side that holds the load when still (gravity + inertia).
    pub p_hold: f64,
}

/// Cylinder–linkage geometry of Fig. 2.4 and the cylinder(s) driving one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Number of identical cylinders in parallel.
    pub count: f64,
    /// Total cap-side piston area (m²).
    pub area_cap: f64,
    /// Total rod-side (annulus) area (m²).
    pub area_rod: f64,
    /// l_p of Fig. 2.4 (m).
    pub lp: f64,
    /// l_r of Fig. 2.4 (m).
    pub lr: f64,
    /// δ1 of Fig. 2.4 (rad).
    pub delta1: f64,
    /// δ2 of Fig. 2.4 (rad).
    pub delta2: f64,
    /// Pin-to-pin length fully retracted (m): X = l − this.
    pub retracted_length: f64,
    /// Stroke (m).
    pub stroke: f64,
    /// Port relief setting on either cylinder line (Pa): what bounds the braking pressure.
    pub port_relief: f64,
}

impl Cylinder {
    /// Pin-to-pin length l(θ), eq. (2.5).
    #[inline]
    pub fn length(&self, theta: f64) -> f64 {
        let d = self.delta1 + self.delta2;
        (self.lp * self.lp + self.lr * self.lr + 2.0 * self.lp * self.lr * (theta + d).cos()).sqrt()
    }

    /// Piston displacement X(θ) = l(θ) − l_retracted (Fig. 2.5b).
    pub fn displacement(&self, theta: f64) -> f64 {
        self.length(theta) - self.retracted_length
    }

    /// J(θ) = dX/dθ, eq. (2.8) (m/rad).
    #[inline]
    pub fn jacobian(&self, theta: f64) -> f64 {
        let d = self.delta1 + self.delta2;
        -self.lp * self.lr * (theta + d).sin() / self.length(theta)
    }

    /// Parent-side and child-side pin positions in the plane of motion (x along the link, second
    /// coordinate in the joint's positive sense), relative to the joint: parent pin in the parent
    /// link's axes, child pin in the child link's axes (see hydraulics.toml).
    pub fn pins(&self) -> ([f64; 2], [f64; 2]) {
        let ap = std::f64::consts::PI - self.delta1;
        (
            [self.lp * ap.cos(), self.lp * ap.sin()],
            [self.lr * self.delta2.cos(), self.lr * self.delta2.sin()],
        )
    }

    /// What the cylinder needs to move its joint at θ̇ against joint torque T (eqs. 2.3, 2.7, 2.25).
    pub fn demand(&self, theta: f64, theta_dot: f64, torque: f64, p_tank: f64) -> Demand {
        self.demand_with_jacobian(self.jacobian(theta), theta_dot, torque, p_tank)
    }

    /// The inflow Q_i of [`Cylinder::demand_with_jacobian`] alone (it needs no torque).
    #[inline]
    pub fn inflow_with_jacobian(&self, j: f64, theta_dot: f64) -> f64 {
        let x_dot = j * theta_dot;
        if x_dot >= 0.0 {
            x_dot * self.area_cap
        } else {
            -x_dot * self.area_rod
        }
    }

    /// [`Cylinder::demand`] with J(θ) already known (it does not change with the time scale).
    #[inline]
    pub fn demand_with_jacobian(&self, j: f64, theta_dot: f64, torque: f64, p_tank: f64) -> Demand {
        let x_dot = j * theta_dot; // eq. (2.7)
        let force = torque / j; // eq. (2.3): force along extension
        let p_hold = if force >= 0.0 {
            force / self.area_cap
        } else {
            -force / self.area_rod
        } + p_tank;
        let moving = theta_dot.abs() > STILL_BELOW_RAD_S;
        if x_dot >= 0.0 {
            Demand {
                q_in: x_dot * self.area_cap,
                q_out: x_dot * self.area_rod,
                p_load: force / self.area_cap,
                area_ratio: self.area_rod / self.area_cap,
                moving,
                p_hold,
            }
        } else {
            Demand {
                q_in: -x_dot * self.area_rod,
                q_out: -x_dot * self.area_cap,
                p_load: -force / self.area_rod,
                area_ratio: self.area_cap / self.area_rod,
                moving,
                p_hold,
            }
        }
    }
}

/// Swing motor and its reduction gear, eqs. (2.18)–(2.21).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwingMotor {
    /// Volumetric displacement D_m (m³/rad).
    pub displacement: f64,
    /// Gear reduction n from motor to cab.
    pub gear_ratio: f64,
    /// Swing circuit (port) relief pressure (Pa).
    pub relief: f64,
    /// Mechanical efficiency η of motor and gear: driving delivers η n D_m ΔP, braking takes
    /// n D_m ΔP / η (ours, beyond eq. 2.20's lossless motor).
    pub mechanical_efficiency: f64,
}

impl SwingMotor {
    /// Motor flow Q = D_m n |θ̇| (eqs. 2.18, 2.21): the inflow of [`SwingMotor::demand`].
    #[inline]
    pub fn inflow(&self, theta_dot: f64) -> f64 {
        self.displacement * self.gear_ratio * theta_dot.abs()
    }

    /// The pressure rise across the motor for cab torque T in the direction of motion `dir`
    /// (eqs. 2.19, 2.20 with τ = T / n): driving (dir T ≥ 0) ΔP = dir τ / (η D_m), braking
    /// ΔP = dir τ η / D_m (negative: the load drives the motor).
    #[inline]
    pub fn pressure_rise(&self, dir: f64, torque: f64) -> f64 {
        let along = dir * torque / self.gear_ratio / self.displacement;
        if along >= 0.0 {
            along / self.mechanical_efficiency
        } else {
            along * self.mechanical_efficiency
        }
    }

    /// Motor flow Q = D_m n θ̇ (eqs. 2.18, 2.21) and the pressure rise of
    /// [`SwingMotor::pressure_rise`]; held still, the driving pressure |τ| / (η D_m).
    #[inline]
    pub fn demand(&self, theta_dot: f64, torque: f64, p_tank: f64) -> Demand {
        let q = self.inflow(theta_dot);
        let dir = if theta_dot >= 0.0 { 1.0 } else { -1.0 };
        Demand {
            q_in: q,
            q_out: q,
            p_load: self.pressure_rise(dir, torque),
            area_ratio: 1.0,
            moving: theta_dot.abs() > STILL_BELOW_RAD_S,
            p_hold: self.pressure_rise(1.0, torque.abs()) + p_tank,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn boom() -> Cylinder {
        let a = std::f64::consts::PI * 0.06f64.powi(2) * 2.0;
        let rod = a - std::f64::consts::PI * 0.0425f64.powi(2) * 2.0;
        Cylinder {
            count: 2.0,
            area_cap: a,
            area_rod: rod,
            lp: 1.1,
            lr: 2.95,
            delta1: 279f64.to_radians(),
            delta2: (-57f64).to_radians(),
            retracted_length: 1.909,
            stroke: 1.19,
            port_relief: 36.8e6,
        }
    }

    #[test]
    fn jacobian_is_the_derivative_of_displacement() {
        let c = boom();
        for th in [-0.4, 0.0, 0.5] {
            let h = 1e-6;
            let fd = (c.displacement(th + h) - c.displacement(th - h)) / (2.0 * h);
            assert_relative_eq!(c.jacobian(th), fd, epsilon = 1e-8);
        }
    }

    #[test]
    fn pins_reproduce_the_length_law() {
        // |child pin rotated by θ − parent pin| = l(θ), eq. (2.5), from the drawn pin positions.
        let c = boom();
        let (p, r) = c.pins();
        for th in [-0.47f64, 0.1, 0.78] {
            let (s, co) = th.sin_cos();
            let rr = [r[0] * co - r[1] * s, r[0] * s + r[1] * co];
            let l = ((rr[0] - p[0]).powi(2) + (rr[1] - p[1]).powi(2)).sqrt();
            assert_relative_eq!(l, c.length(th), epsilon = 1e-12);
        }
    }

    #[test]
    fn desired_flow_uses_the_inlet_area_of_the_direction_of_motion() {
        let c = boom();
        let up = c.demand(0.2, 0.3, 1e5, 0.0);
        let down = c.demand(0.2, -0.3, 1e5, 0.0);
        let xd = c.jacobian(0.2) * 0.3;
        assert_relative_eq!(up.q_in, xd * c.area_cap, epsilon = 1e-15); // eq. (2.25)
        assert_relative_eq!(down.q_in, xd * c.area_rod, epsilon = 1e-15);
        // Force balance (3.18): P_i A_i − P_o A_o = F with P_i = p_load + ratio · P_o.
        let f = 1e5 / c.jacobian(0.2);
        let p_o = 2e6;
        assert_relative_eq!(
            (up.p_load + up.area_ratio * p_o) * c.area_cap - p_o * c.area_rod,
            f,
            max_relative = 1e-12
        );
    }

    #[test]
    fn swing_motor_flow_and_pressure_follow_2_18_to_2_21() {
        let m = SwingMotor {
            displacement: 150e-6 / std::f64::consts::TAU,
            gear_ratio: 200.0,
            relief: 25e6,
            mechanical_efficiency: 0.9,
        };
        let d = m.demand(0.5, 4e4, 0.0);
        assert_relative_eq!(d.q_in, m.displacement * 200.0 * 0.5);
        // Driving: the motor delivers η n D_m ΔP.
        assert_relative_eq!(
            0.9 * d.p_load * m.displacement * m.gear_ratio,
            4e4,
            max_relative = 1e-12
        );
        // Braking (the load drives the motor): n D_m ΔP / η absorbs the cab's torque.
        let b = m.demand(0.5, -4e4, 0.0);
        assert_relative_eq!(
            b.p_load * m.displacement * m.gear_ratio / 0.9,
            -4e4,
            max_relative = 1e-12
        );
        // Swinging the other way the roles swap.
        let back = m.demand(-0.5, -4e4, 0.0);
        assert_relative_eq!(back.p_load, d.p_load, max_relative = 1e-12);
    }
}

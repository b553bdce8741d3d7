//! The hydraulics file's `[dynamics]` and `[feedback]` (SI units), which the dynamic twin needs
//! beyond the steady-state circuit: the compliances C = V / β of eq. (2.11), the pump regulator's
//! lag, the relief, check and make-up valves, the damping d of eq. (2.15), the PI gains, and
//! `[tracking]`, the gains of the twin's tracking controller.

/// Parameters of the dynamic model that the steady-state model does not need (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicParams {
    /// Effective bulk modulus β of eq. (2.11) (Pa).
    pub bulk_modulus: f64,
    /// Oil volume of each pump's line up to its first valve (m³).
    pub pump_line_volume: f64,
    /// Oil volume of a passage between two valves in series (m³).
    pub valve_passage_volume: f64,
    /// Hose volume on each port of the swing motor, the boom cylinders and the stick cylinder (m³).
    pub hose_volume: [f64; 3],
    /// Time constant of the pumps' power regulator on the pump curve (s).
    pub pump_regulator_time_constant: f64,
    /// Pressure rise past a relief valve's setting at its full flow (Pa).
    pub relief_override: f64,
    /// Flow of a relief valve at its full override (m³/s).
    pub relief_full_flow: f64,
    /// Area of each port's make-up check valve from tank (m²).
    pub makeup_area: f64,
    /// Pressure drop below which an orifice's flow is laminar, and a check valve's opening width (Pa).
    pub laminar_below: f64,
    /// Swing speed below which the swing drive's mechanical loss fades out (rad/s): keeps the
    /// twin's drive torque smooth through rest.
    pub swing_loss_fade: f64,
    /// Viscous damping d of eq. (2.15): swing at the cab (N m s/rad), boom and stick cylinders (N s/m).
    pub damping: [f64; 3],
}

/// Gains of the PI correction of each spool on its joint's angle error (swing, boom, stick).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeedbackGains {
    /// Proportional gain (V/rad).
    pub kp: [f64; 3],
    /// Integral gain (V/(rad s)).
    pub ki: [f64; 3],
}

/// Gains of the twin's tracking controller (`[tracking]`; swing, boom, stick; SI units, volts
/// on the valve's input): feedback on the joints' angles, velocities and hydraulic torques
/// around the plan's open-loop voltages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingGains {
    /// Angle gain (V/rad).
    pub kp: [f64; 3],
    /// Integral gain on the angle error (V/(rad s)).
    pub ki: [f64; 3],
    /// Velocity gain (V/(rad/s)).
    pub kv: [f64; 3],
    /// Gain on the hydraulic torque's excess over the planned torque (V/(N m)).
    pub kt: [f64; 3],
    /// Back-calculation time constant of the integrators' anti-windup (s).
    pub anti_windup_s: f64,
    /// Width of the smoothed dead-band inverse, in spool stroke (0 … 1).
    pub deadband_width: f64,
    /// Delay of the joints' measurements (s).
    pub measurement_delay_s: f64,
    /// Lag of the grapple behind the reference at which the reference's clock runs at half speed (m).
    pub lag_at_half_speed_m: f64,
}

//! The machine's TOML files: the hydraulics file (actuators, valves, pumps; Sec. 3.2.1's data),
//! the motion-continuity file (the joint jerk bound) and the engine file (rating, fuel map), read
//! into their schemas with every error at its line and column or naming its field.

use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::path::Path;

use serde::Deserialize;

use crate::actuator::{Cylinder, SwingMotor};
use crate::error::{Error, Result, line_col};
use crate::hydraulics::{
    Crossover, DynamicParams, FeedbackGains, Hydraulics, PumpCurve, Table, TrackingGains, Valve, ValveInput,
};
use crate::kinematics::Joints;

use super::{Engine, FenceDefaults, machine_err};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct HydraulicsFile {
    pub(super) environment: EnvironmentFile,
    fluid: FluidFile,
    pump: PumpFile,
    valves: BTreeMap<String, ValveFile>,
    swing: SwingFile,
    boom: CylinderFile,
    stick: CylinderFile,
    #[serde(default)]
    crossover: Option<CrossoverFile>,
    valve_input: ValveInputFile,
    dynamics: DynamicsFile,
    feedback: FeedbackFile,
    tracking: TrackingFile,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DynamicsFile {
    bulk_modulus_mpa: f64,
    pump_line_volume_l: f64,
    valve_passage_volume_l: f64,
    hose_volume_swing_l: f64,
    hose_volume_boom_l: f64,
    hose_volume_stick_l: f64,
    pump_regulator_time_constant_s: f64,
    relief_override_mpa: f64,
    relief_full_flow_lpm: f64,
    makeup_area_mm2: f64,
    laminar_below_mpa: f64,
    damping_boom_kn_s_m: f64,
    damping_stick_kn_s_m: f64,
    damping_swing_knm_s_rad: f64,
    swing_loss_fade_deg_s: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FeedbackFile {
    kp_v_per_deg: [f64; 3],
    ki_v_per_deg_s: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrackingFile {
    kp_v_per_deg: [f64; 3],
    ki_v_per_deg_s: [f64; 3],
    kv_v_per_deg_s: [f64; 3],
    kt_v_per_knm: [f64; 3],
    anti_windup_s: f64,
    deadband_width: f64,
    measurement_delay_s: f64,
    lag_at_half_speed_mm: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ValveInputFile {
    gain_per_volt: f64,
    time_constant_s: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CrossoverFile {
    enabled: bool,
    inlet_area_mm2: Vec<[f64; 2]>,
    bypass_area_mm2: Vec<[f64; 2]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct EnvironmentFile {
    pub(super) gravity_m_s2: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FluidFile {
    orifice_coefficient: f64,
    tank_pressure_mpa: f64,
    vapour_pressure_mpa: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PumpFile {
    flow_vs_pressure_sum: Vec<[f64; 2]>,
    main_relief_mpa: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ValveFile {
    inlet_area_mm2: Vec<[f64; 2]>,
    outlet_area_mm2: Vec<[f64; 2]>,
    bypass_area_mm2: Vec<[f64; 2]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SwingFile {
    motor_displacement_cm3_rev: f64,
    gear_ratio: f64,
    relief_mpa: f64,
    mechanical_efficiency: f64,
    valve: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CylinderFile {
    count: u32,
    bore_mm: f64,
    rod_mm: f64,
    lp_m: f64,
    lr_m: f64,
    delta1_deg: f64,
    delta2_deg: f64,
    retracted_length_m: f64,
    stroke_m: f64,
    port_relief_mpa: f64,
    valve: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MotionFile {
    continuity: ContinuityFile,
    fences: FenceDefaults,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ContinuityFile {
    joint_jerk_deg_s3: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EngineFile {
    engine: EngineSection,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EngineSection {
    rated_power_kw: f64,
    pump_share: f64,
    pump_efficiency: f64,
    fuel_rate_vs_brake_power: Vec<[f64; 2]>,
}

/// How far the pump curve's most power (eq. 3.23) may lie from the engine's rating × the pumps'
/// share × their efficiency: the curve's chords exceed its hyperbola by a fraction of this.
const PUMP_POWER_TOLERANCE: f64 = 0.01;

/// Reads the required `engine.toml` beside the hydraulics file: the engine of (E2)–(E3), checked
/// against the pump curve it drives (`pump_power_w`, max Q (P1 + P2) of eq. 3.23); syntax errors at
/// their line and column, a bad value naming its key.
pub(super) fn parse_engine(path: &Path, text: &str, pump_power_w: f64) -> Result<Engine> {
    let file: EngineFile = parse_toml(path, text)?;
    let e = file.engine;
    let err = |msg: String| machine_err(path, msg);
    if !(e.rated_power_kw > 0.0 && e.rated_power_kw.is_finite()) {
        return Err(err(format!(
            "engine.rated_power_kw must be a positive number, got {}",
            e.rated_power_kw
        )));
    }
    for (key, v) in [("pump_share", e.pump_share), ("pump_efficiency", e.pump_efficiency)] {
        if !(v > 0.0 && v <= 1.0) {
            return Err(err(format!(
                "engine.{key} must be a fraction above 0 and at most 1, got {v}"
            )));
        }
    }
    let map = &e.fuel_rate_vs_brake_power;
    let key = "engine.fuel_rate_vs_brake_power";
    if map.len() < 2 || map.iter().flatten().any(|v| !v.is_finite()) {
        return Err(err(format!(
            "{key}: needs at least 2 [kW, g/h] points of finite numbers"
        )));
    }
    if map[0][0] != 0.0 {
        return Err(err(format!(
            "{key}: the first point must be the no-load rate at 0 kW, got {} kW",
            map[0][0]
        )));
    }
    if map.windows(2).any(|w| !(w[1][0] > w[0][0])) {
        return Err(err(format!("{key}: brake power must strictly increase")));
    }
    if map.iter().any(|p| !(p[1] > 0.0)) || map.windows(2).any(|w| w[1][1] < w[0][1]) {
        return Err(err(format!(
            "{key}: fuel rates must be positive and never fall with power"
        )));
    }
    if map[map.len() - 1][0] < e.rated_power_kw {
        return Err(err(format!(
            "{key}: the map must reach the rating (engine.rated_power_kw = {} kW), it ends at {} kW",
            e.rated_power_kw,
            map[map.len() - 1][0]
        )));
    }
    let si: Vec<[f64; 2]> = map.iter().map(|p| [p[0] * 1e3, p[1] / 3600.0]).collect();
    let engine = Engine::new(e.rated_power_kw * 1e3, e.pump_share, e.pump_efficiency, &si)
        .ok_or_else(|| err(format!("{key}: not a table of increasing power from 0")))?;
    let w = engine.pump_hydraulic_rating_w();
    if !((pump_power_w - w).abs() <= PUMP_POWER_TOLERANCE * w) {
        return Err(err(format!(
            "engine.rated_power_kw x engine.pump_share x engine.pump_efficiency = {:.1} kW, but the pump curve \
             (pump.flow_vs_pressure_sum of the hydraulics file) delivers at most {:.1} kW; make them agree within 1 %",
            w / 1e3,
            pump_power_w / 1e3
        )));
    }
    Ok(engine)
}

/// Reads the required `motion.toml` beside the hydraulics file: the joint jerk bound (rad/s³)
/// and the fences' braking distance and stop tolerance, syntax errors at their line and column.
pub(super) fn parse_motion(path: &Path, text: &str) -> Result<(Joints, FenceDefaults)> {
    let file: MotionFile = parse_toml(path, text)?;
    let j = file.continuity.joint_jerk_deg_s3;
    if j.iter().any(|v| !(*v > 0.0 && v.is_finite())) {
        return Err(machine_err(path, "joint_jerk_deg_s3 must be three positive numbers"));
    }
    if !file.fences.is_valid() {
        return Err(machine_err(
            path,
            "fences.braking_distance_m must be a positive distance and fences.stop_tolerance_m 0 or more, below it",
        ));
    }
    Ok((j.map(f64::to_radians), file.fences))
}

fn mpa(v: f64) -> f64 {
    v * 1e6
}

/// Parses a TOML machine file into its schema, errors carrying line and column.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| {
        let (line, column) = e.span().map_or((1, 1), |s| line_col(text, s.start));
        Error::MachineSyntax {
            path: path.to_path_buf(),
            line,
            column,
            msg: e.message().trim().to_string(),
        }
    })
}

fn table_mm2(name: &str, pts: &[[f64; 2]]) -> Result<Table, String> {
    let scaled: Vec<[f64; 2]> = pts.iter().map(|p| [p[0], p[1] * 1e-6]).collect();
    let t = Table::new(&scaled)
        .ok_or_else(|| format!("{name}: needs at least 2 points with strictly increasing spool displacement"))?;
    if pts.first().map(|p| p[0]) != Some(0.0) || pts.last().map(|p| p[0]) != Some(1.0) {
        return Err(format!("{name}: spool displacement must run from 0 to 1"));
    }
    if pts.iter().any(|p| p[1] < 0.0) {
        return Err(format!("{name}: areas must not be negative"));
    }
    Ok(t)
}

fn valve_from_file(name: &str, v: &ValveFile) -> Result<Valve, String> {
    let inlet = table_mm2(&format!("valves.{name}.inlet_area_mm2"), &v.inlet_area_mm2)?;
    let outlet = table_mm2(&format!("valves.{name}.outlet_area_mm2"), &v.outlet_area_mm2)?;
    let bypass = table_mm2(&format!("valves.{name}.bypass_area_mm2"), &v.bypass_area_mm2)?;
    if !inlet.non_decreasing() || !outlet.non_decreasing() || !bypass.non_increasing() {
        return Err(format!(
            "valves.{name}: inlet and outlet areas must open with the spool and the bypass must close"
        ));
    }
    let shut_early = v.bypass_area_mm2.iter().any(|p| p[0] < 1.0 && p[1] <= 0.0);
    if bypass.eval(1.0) != 0.0 || shut_early {
        return Err(format!(
            "valves.{name}: the open centre must be open below full stroke and shut exactly at full stroke (1)"
        ));
    }
    if inlet.eval(1.0) <= 0.0 || outlet.eval(1.0) <= 0.0 {
        return Err(format!("valves.{name}: inlet and outlet must be open at full stroke"));
    }
    Ok(Valve::new(inlet, outlet, bypass))
}

/// A cross-over valve has an inlet (to the receiving valve's supply) and an open centre; the
/// actuator's return flow goes through its main valve, so the outlet table is the inlet's, unused.
fn crossover_from_file(c: &CrossoverFile) -> Result<Crossover, String> {
    let file = ValveFile {
        inlet_area_mm2: c.inlet_area_mm2.clone(),
        outlet_area_mm2: c.inlet_area_mm2.clone(),
        bypass_area_mm2: c.bypass_area_mm2.clone(),
    };
    let v = valve_from_file("crossover", &file).map_err(|e| e.replace("valves.crossover", "crossover"))?;
    Ok(Crossover {
        enabled: c.enabled,
        valves: [v.clone(), v],
    })
}

pub(super) fn hydraulics_from_file(f: &HydraulicsFile) -> Result<Hydraulics, String> {
    let valve = |name: &str| -> Result<Valve, String> {
        let v = f
            .valves
            .get(name)
            .ok_or_else(|| format!("no [valves.{name}] section"))?;
        valve_from_file(name, v)
    };
    let pump_pts: Vec<[f64; 2]> = f
        .pump
        .flow_vs_pressure_sum
        .iter()
        .map(|p| [mpa(p[0]), p[1] / 60_000.0])
        .collect();
    let table = Table::new(&pump_pts)
        .ok_or("pump.flow_vs_pressure_sum: needs at least 2 points with strictly increasing pressure")?;
    if !table.non_increasing() || pump_pts.iter().any(|p| p[1] <= 0.0) {
        return Err("pump.flow_vs_pressure_sum: flow must be positive and never rise with pressure (Fig. 3.3)".into());
    }
    let positive = |name: &str, v: f64| {
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(format!("{name} must be a positive number, got {v}"))
        }
    };
    let cylinder = |name: &str, c: &CylinderFile| -> Result<Cylinder, String> {
        let bore = positive(&format!("{name}.bore_mm"), c.bore_mm)? * 1e-3;
        let rod = positive(&format!("{name}.rod_mm"), c.rod_mm)? * 1e-3;
        if rod >= bore {
            return Err(format!("{name}: rod must be thinner than the bore"));
        }
        if c.count == 0 {
            return Err(format!("{name}.count must be at least 1"));
        }
        let n = f64::from(c.count);
        let angle = |key: &str, v: f64| {
            if v.is_finite() {
                Ok(v.to_radians())
            } else {
                Err(format!("{name}.{key} must be a finite number, got {v}"))
            }
        };
        let cap = n * std::f64::consts::PI * bore * bore / 4.0;
        Ok(Cylinder {
            count: n,
            area_cap: cap,
            area_rod: cap - n * std::f64::consts::PI * rod * rod / 4.0,
            lp: positive(&format!("{name}.lp_m"), c.lp_m)?,
            lr: positive(&format!("{name}.lr_m"), c.lr_m)?,
            delta1: angle("delta1_deg", c.delta1_deg)?,
            delta2: angle("delta2_deg", c.delta2_deg)?,
            retracted_length: positive(&format!("{name}.retracted_length_m"), c.retracted_length_m)?,
            stroke: positive(&format!("{name}.stroke_m"), c.stroke_m)?,
            port_relief: mpa(positive(&format!("{name}.port_relief_mpa"), c.port_relief_mpa)?),
        })
    };
    let main_relief = positive("pump.main_relief_mpa", f.pump.main_relief_mpa)?;
    let swing_relief = positive("swing.relief_mpa", f.swing.relief_mpa)?;
    let tank = f.fluid.tank_pressure_mpa;
    if !(tank >= 0.0 && tank < main_relief.min(swing_relief)) {
        return Err(format!(
            "fluid.tank_pressure_mpa must be at least 0 and below every relief pressure, got {tank}"
        ));
    }
    Ok(Hydraulics {
        k: positive("fluid.orifice_coefficient", f.fluid.orifice_coefficient)?,
        p_tank: mpa(tank),
        pump: PumpCurve { table },
        main_relief: mpa(main_relief),
        swing: SwingMotor {
            displacement: positive("swing.motor_displacement_cm3_rev", f.swing.motor_displacement_cm3_rev)? * 1e-6
                / TAU,
            gear_ratio: positive("swing.gear_ratio", f.swing.gear_ratio)?,
            relief: mpa(swing_relief),
            mechanical_efficiency: {
                let eta = f.swing.mechanical_efficiency;
                if !(eta > 0.0 && eta <= 1.0) {
                    return Err(format!("swing.mechanical_efficiency must be in (0, 1], got {eta}"));
                }
                eta
            },
        },
        boom: cylinder("boom", &f.boom)?,
        stick: cylinder("stick", &f.stick)?,
        valves: [valve(&f.swing.valve)?, valve(&f.boom.valve)?, valve(&f.stick.valve)?],
        crossover: f.crossover.as_ref().map(crossover_from_file).transpose()?,
        valve_input: ValveInput {
            gain_per_volt: positive("valve_input.gain_per_volt", f.valve_input.gain_per_volt)?,
            time_constant_s: positive("valve_input.time_constant_s", f.valve_input.time_constant_s)?,
        },
        dynamics: dynamics_from_file(&f.dynamics)?,
        feedback: feedback_from_file(&f.feedback)?,
        tracking: tracking_from_file(&f.tracking)?,
        braking: crate::hydraulics::Braking::Ports,
        reserve: 0.0,
        makeup: crate::hydraulics::MakeUp {
            area: positive("dynamics.makeup_area_mm2", f.dynamics.makeup_area_mm2)? * 1e-6,
            p_vapour: {
                let v = f.fluid.vapour_pressure_mpa;
                if !(v.is_finite() && v > -0.101325 && v < tank) {
                    return Err(format!(
                        "fluid.vapour_pressure_mpa must lie above -0.101325 (vacuum, gauge) and below the tank pressure, got {v}"
                    ));
                }
                mpa(v)
            },
        },
    })
}

/// `[dynamics]` in SI units; every value must be positive (the damping may be zero).
fn dynamics_from_file(d: &DynamicsFile) -> Result<DynamicParams, String> {
    let positive = |key: &str, v: f64| {
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(format!("dynamics.{key} must be a positive number, got {v}"))
        }
    };
    let at_least_zero = |key: &str, v: f64| {
        if v >= 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(format!("dynamics.{key} must be zero or more, got {v}"))
        }
    };
    let litres = |key: &str, v: f64| positive(key, v).map(|v| v * 1e-3);
    Ok(DynamicParams {
        bulk_modulus: mpa(positive("bulk_modulus_mpa", d.bulk_modulus_mpa)?),
        pump_line_volume: litres("pump_line_volume_l", d.pump_line_volume_l)?,
        valve_passage_volume: litres("valve_passage_volume_l", d.valve_passage_volume_l)?,
        hose_volume: [
            litres("hose_volume_swing_l", d.hose_volume_swing_l)?,
            litres("hose_volume_boom_l", d.hose_volume_boom_l)?,
            litres("hose_volume_stick_l", d.hose_volume_stick_l)?,
        ],
        pump_regulator_time_constant: positive("pump_regulator_time_constant_s", d.pump_regulator_time_constant_s)?,
        relief_override: mpa(positive("relief_override_mpa", d.relief_override_mpa)?),
        relief_full_flow: positive("relief_full_flow_lpm", d.relief_full_flow_lpm)? / 60_000.0,
        makeup_area: positive("makeup_area_mm2", d.makeup_area_mm2)? * 1e-6,
        laminar_below: mpa(positive("laminar_below_mpa", d.laminar_below_mpa)?),
        swing_loss_fade: positive("swing_loss_fade_deg_s", d.swing_loss_fade_deg_s)?.to_radians(),
        damping: [
            at_least_zero("damping_swing_knm_s_rad", d.damping_swing_knm_s_rad)? * 1e3,
            at_least_zero("damping_boom_kn_s_m", d.damping_boom_kn_s_m)? * 1e3,
            at_least_zero("damping_stick_kn_s_m", d.damping_stick_kn_s_m)? * 1e3,
        ],
    })
}

/// `[feedback]` per radian; gains must be zero or more.
fn feedback_from_file(f: &FeedbackFile) -> Result<FeedbackGains, String> {
    let per_rad = |key: &str, g: [f64; 3]| {
        if g.iter().all(|v| *v >= 0.0 && v.is_finite()) {
            Ok(g.map(|v| v.to_degrees()))
        } else {
            Err(format!(
                "feedback.{key} must be three numbers of zero or more, got {g:?}"
            ))
        }
    };
    Ok(FeedbackGains {
        kp: per_rad("kp_v_per_deg", f.kp_v_per_deg)?,
        ki: per_rad("ki_v_per_deg_s", f.ki_v_per_deg_s)?,
    })
}

/// `[tracking]` per radian and per N m; gains zero or more, the times and widths positive.
fn tracking_from_file(f: &TrackingFile) -> Result<TrackingGains, String> {
    let gains = |key: &str, g: [f64; 3], per_si: f64| {
        if g.iter().all(|v| *v >= 0.0 && v.is_finite()) {
            Ok(g.map(|v| v * per_si))
        } else {
            Err(format!(
                "tracking.{key} must be three numbers of zero or more, got {g:?}"
            ))
        }
    };
    let positive = |key: &str, v: f64| {
        if v > 0.0 && v.is_finite() {
            Ok(v)
        } else {
            Err(format!("tracking.{key} must be a positive number, got {v}"))
        }
    };
    let per_deg = 1.0_f64.to_degrees();
    Ok(TrackingGains {
        kp: gains("kp_v_per_deg", f.kp_v_per_deg, per_deg)?,
        ki: gains("ki_v_per_deg_s", f.ki_v_per_deg_s, per_deg)?,
        kv: gains("kv_v_per_deg_s", f.kv_v_per_deg_s, per_deg)?,
        kt: gains("kt_v_per_knm", f.kt_v_per_knm, 1e-3)?,
        anti_windup_s: positive("anti_windup_s", f.anti_windup_s)?,
        deadband_width: positive("deadband_width", f.deadband_width)?,
        measurement_delay_s: positive("measurement_delay_s", f.measurement_delay_s)?,
        lag_at_half_speed_m: positive("lag_at_half_speed_mm", f.lag_at_half_speed_mm)? * 1e-3,
    })
}

#[cfg(test)]
mod tests {
    use super::super::{BUNDLED_FILES, HYDRAULICS_FILE, Machine, MachineSources};
    use crate::error::Error;

    #[test]
    fn bad_hydraulics_file_names_the_problem() {
        let good = MachineSources::bundled().text(HYDRAULICS_FILE).unwrap().to_string();
        let bad = good.replace("[18.94, 200.0],", "[18.94, 250.0],");
        assert_ne!(bad, good);
        let err = Machine::parse(&MachineSources::bundled().with(HYDRAULICS_FILE, bad.clone()))
            .unwrap_err()
            .to_string();
        assert!(err.contains("never rise with pressure"), "{err}");
        // The same through a folder on disk.
        let dir = std::env::temp_dir().join(format!("hydroplan-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (name, text) in BUNDLED_FILES {
            std::fs::write(dir.join(name), text).unwrap();
        }
        std::fs::write(dir.join(HYDRAULICS_FILE), bad).unwrap();
        let err = Machine::load(&dir).unwrap_err();
        assert!(
            matches!(&err, Error::Machine { path, .. } if path == &dir.join(HYDRAULICS_FILE)),
            "{err}"
        );
    }

    #[test]
    fn bad_dynamic_parameters_are_refused_naming_the_key() {
        let good = MachineSources::bundled().text(HYDRAULICS_FILE).unwrap().to_string();
        for (from, to, key) in [
            (
                "bulk_modulus_mpa = 1400.0",
                "bulk_modulus_mpa = 0.0",
                "dynamics.bulk_modulus_mpa",
            ),
            (
                "hose_volume_boom_l = 2.0",
                "hose_volume_boom_l = -2.0",
                "dynamics.hose_volume_boom_l",
            ),
            (
                "pump_line_volume_l = 1.5",
                "pump_line_volume_l = nan",
                "dynamics.pump_line_volume_l",
            ),
            (
                "damping_stick_kn_s_m = 10.0",
                "damping_stick_kn_s_m = -1.0",
                "dynamics.damping_stick_kn_s_m",
            ),
            (
                "kp_v_per_deg = [0.5, 0.5, 0.5]",
                "kp_v_per_deg = [0.5, -0.5, 0.5]",
                "feedback.kp_v_per_deg",
            ),
        ] {
            let bad = good.replace(from, to);
            assert_ne!(bad, good, "{from}");
            let err = Machine::parse(&MachineSources::bundled().with(HYDRAULICS_FILE, bad))
                .unwrap_err()
                .to_string();
            assert!(err.contains(key), "{err}");
        }
        let missing = good.replace("bulk_modulus_mpa = 1400.0\n", "");
        let err = Machine::parse(&MachineSources::bundled().with(HYDRAULICS_FILE, missing))
            .unwrap_err()
            .to_string();
        assert!(err.contains("bulk_modulus_mpa"), "{err}");
    }

    #[test]
    fn bad_engine_file_is_refused_naming_the_key() {
        use super::super::ENGINE_FILE;
        let good = MachineSources::bundled().text(ENGINE_FILE).unwrap().to_string();
        let map = "fuel_rate_vs_brake_power = [[0.0, 3175.0], [78.0, 17550.0]]";
        assert!(good.contains(map));
        let with = |from: &str, to: &str| {
            assert!(good.contains(from), "{from}");
            let bad = good.replace(from, to);
            Machine::parse(&MachineSources::bundled().with(ENGINE_FILE, bad))
                .map(|_| ())
                .unwrap_err()
                .to_string()
        };
        let cases = [
            (
                "rated_power_kw = 78.0",
                "rated_power_kw = -78.0",
                "engine.rated_power_kw",
            ),
            ("rated_power_kw = 78.0", "rated_power_kw = nan", "engine.rated_power_kw"),
            ("pump_share = 0.92", "pump_share = 1.5", "engine.pump_share"),
            (
                "pump_efficiency = 0.88",
                "pump_efficiency = 0.0",
                "engine.pump_efficiency",
            ),
            // The product no longer gives the pump curve's power.
            (
                "pump_efficiency = 0.88",
                "pump_efficiency = 0.8",
                "pump.flow_vs_pressure_sum",
            ),
            (
                map,
                "fuel_rate_vs_brake_power = [[0.0, -3175.0], [78.0, 17550.0]]",
                "fuel_rate_vs_brake_power",
            ),
            (
                map,
                "fuel_rate_vs_brake_power = [[0.0, nan], [78.0, 17550.0]]",
                "fuel_rate_vs_brake_power",
            ),
            (
                map,
                "fuel_rate_vs_brake_power = [[0.0, 3175.0], [78.0, 2000.0]]",
                "fuel_rate_vs_brake_power",
            ),
            (
                map,
                "fuel_rate_vs_brake_power = [[0.0, 3175.0], [50.0, 9000.0], [40.0, 17550.0], [78.0, 18000.0]]",
                "fuel_rate_vs_brake_power",
            ),
            (
                map,
                "fuel_rate_vs_brake_power = [[5.0, 3175.0], [78.0, 17550.0]]",
                "fuel_rate_vs_brake_power",
            ),
            (
                map,
                "fuel_rate_vs_brake_power = [[0.0, 3175.0], [60.0, 17550.0]]",
                "fuel_rate_vs_brake_power",
            ),
            (
                map,
                "fuel_rate_vs_brake_power = [[0.0, 3175.0]]",
                "fuel_rate_vs_brake_power",
            ),
            ("pump_share = 0.92", "pump_share = 0.92\nidle_rpm = 800", "idle_rpm"),
        ];
        for (from, to, key) in cases {
            let err = with(from, to);
            assert!(err.contains(key), "{to}: {err}");
            assert!(err.contains(ENGINE_FILE), "{to}: {err}");
        }
    }

    #[test]
    fn toml_syntax_errors_carry_line_and_column() {
        let good = MachineSources::bundled().text(HYDRAULICS_FILE).unwrap().to_string();
        let bad = good.replace("gravity_m_s2 = 9.80665", "gravity_m_s2 = 9.80665 x");
        let line = bad.lines().position(|l| l.contains("9.80665 x")).unwrap() + 1;
        match Machine::parse(&MachineSources::bundled().with(HYDRAULICS_FILE, bad)) {
            Err(Error::MachineSyntax { line: l, column, .. }) => assert_eq!((l, column), (line, 16)),
            other => panic!("{other:?}"),
        }
    }
}

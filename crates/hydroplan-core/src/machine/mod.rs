//! The machine, loaded once from its files: the URDF (kinematics, inertias, visuals, collision
//! geometry; `urdf.rs`), the hydraulics and motion files (actuators, valves, pumps, the jerk bound;
//! `files.rs`), the stability file (undercarriage, tipping lines) and the engine file (rating,
//! fuel map; `files.rs`). Nothing physical is written
//! in code.

mod engine;
mod files;
mod urdf;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::collision::ArmGeometry;
use crate::dynamics::Chain;
use crate::error::{Error, IoError, Result, decode_utf8, line_col};
use crate::hydraulics::Hydraulics;
use crate::kinematics::{Joints, Kinematics};
use crate::stability::{Stability, StabilityError};

pub use engine::Engine;
pub(crate) use files::parse_toml;
use files::{HydraulicsFile, hydraulics_from_file, parse_engine, parse_motion};
use urdf::{check_urdf_numbers, kinematics_from_chain, parse_urdf};

/// Name of the URDF link whose origin is the end-effector point (payload attachment).
pub const END_EFFECTOR: &str = "end_effector";
/// Name of the URDF root link: the base frame {x0, y0, z0} of Appendix A.
pub const BASE: &str = "base_link";

/// The log loader: kinematics (App. A), linkage dynamics (2.1) and hydraulics (Sec. 3.2.1).
#[derive(Debug, Clone)]
pub struct Machine {
    /// Link parameters and joint limits of Table A.1, read from the URDF.
    pub kinematics: Kinematics,
    /// The URDF's serial chain with inertias, without payload.
    pub chain: Chain,
    /// Pumps, valves and actuators.
    pub hydraulics: Hydraulics,
    /// Undercarriage and support polygon for the tip-over margin (`stability.toml`).
    pub stability: Stability,
    /// The parsed URDF (visual geometry for the app).
    pub urdf: urdf_rs::Robot,
    /// Where the URDF was read from (mesh paths are relative to it).
    pub urdf_path: PathBuf,
    /// Joint jerk bound of the optimal timing (rad/s³), from the required `motion.toml` beside
    /// the hydraulics file.
    pub joint_jerk_limit: Joints,
    /// The arm's collision geometry from the URDF's `<collision>` elements, built once here.
    pub geometry: ArmGeometry,
    /// The engine driving the pumps: rating and fuel map (`engine.toml`).
    pub engine: Engine,
    /// The fences' braking distance and stop tolerance where a preset gives none (`motion.toml`).
    pub fence_defaults: FenceDefaults,
}

/// The machine's braking distance and stop tolerance (`motion.toml`'s `[fences]`), which a
/// preset's `[fences]` may override.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FenceDefaults {
    /// Distance from a fence within which a command towards it is scaled down (m).
    pub braking_distance_m: f64,
    /// Distance from a fence within which a command towards it is stopped (m).
    pub stop_tolerance_m: f64,
}

impl FenceDefaults {
    /// Whether both are usable: a positive braking distance, a stop tolerance of 0 or more below it.
    pub fn is_valid(&self) -> bool {
        let (b, t) = (self.braking_distance_m, self.stop_tolerance_m);
        b > 0.0 && b.is_finite() && t >= 0.0 && t < b
    }
}

/// A machine file that parses but is wrong: the file and what to change.
fn machine_err(path: &Path, msg: impl Into<String>) -> Error {
    Error::Machine {
        path: path.to_path_buf(),
        msg: msg.into(),
    }
}

/// File name of the URDF inside a machine folder.
pub const URDF_FILE: &str = "cat215b.urdf";
/// File name of the hydraulics file inside a machine folder.
pub const HYDRAULICS_FILE: &str = "hydraulics.toml";
/// File name of the stability data (mass, centres of gravity, footprint) inside a machine folder.
pub const STABILITY_FILE: &str = "stability.toml";
/// File name of the motion-continuity data (joint jerk bound) inside a machine folder.
pub const MOTION_FILE: &str = "motion.toml";
/// File name of the engine data (rating, the pumps' share and efficiency, fuel map) inside a
/// machine folder.
pub const ENGINE_FILE: &str = "engine.toml";

/// The files of the machine shipped with the project (`assets/cat215b/`), embedded at build time
/// as (file name, text), so the program runs from any folder. A file added to that folder is one
/// line here; a test fails while the folder holds a file this list lacks.
pub const BUNDLED_FILES: &[(&str, &str)] = &[
    (URDF_FILE, include_str!("../../../../assets/cat215b/cat215b.urdf")),
    (
        HYDRAULICS_FILE,
        include_str!("../../../../assets/cat215b/hydraulics.toml"),
    ),
    (
        STABILITY_FILE,
        include_str!("../../../../assets/cat215b/stability.toml"),
    ),
    (MOTION_FILE, include_str!("../../../../assets/cat215b/motion.toml")),
    (ENGINE_FILE, include_str!("../../../../assets/cat215b/engine.toml")),
];

/// Label used in place of a folder for the embedded machine in messages and `urdf_path`.
pub const BUNDLED_DIR: &str = "(bundled)/cat215b";

/// The text of every file of a machine folder, by file name: what [`Machine::parse`] reads.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MachineSources {
    /// Folder the files came from (names the files in errors).
    pub dir: PathBuf,
    /// File name → text.
    pub files: BTreeMap<String, String>,
}

impl MachineSources {
    /// The embedded files of the bundled machine ([`BUNDLED_FILES`]).
    pub fn bundled() -> Self {
        Self {
            dir: PathBuf::from(BUNDLED_DIR),
            files: BUNDLED_FILES
                .iter()
                .map(|(n, t)| ((*n).to_string(), (*t).to_string()))
                .collect(),
        }
    }

    /// Reads a machine folder: every file the bundled machine has ([`BUNDLED_FILES`]) must be there.
    pub fn read_dir(dir: &Path) -> Result<Self> {
        let mut files = Vec::new();
        for (name, _) in BUNDLED_FILES {
            let path = dir.join(name);
            let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
            files.push(((*name).to_string(), bytes));
        }
        Self::from_bytes(dir, files)
    }

    /// Sources from the bytes of each file (UTF-8 text, else an error with line and column).
    pub fn from_bytes(dir: &Path, files: impl IntoIterator<Item = (String, Vec<u8>)>) -> Result<Self> {
        let mut out = Self {
            dir: dir.to_path_buf(),
            files: BTreeMap::new(),
        };
        for (name, bytes) in files {
            let text = decode_utf8(&bytes)
                .map_err(|(line, column, msg)| Error::MachineSyntax {
                    path: dir.join(&name),
                    line,
                    column,
                    msg,
                })?
                .to_string();
            out.files.insert(name, text);
        }
        Ok(out)
    }

    /// The same sources with one file's text replaced (or added).
    pub fn with(mut self, name: &str, text: impl Into<String>) -> Self {
        self.files.insert(name.to_string(), text.into());
        self
    }

    /// Path of a file of the folder, for messages.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// The text of a file, or an error naming the missing file.
    pub fn text(&self, name: &str) -> Result<&str> {
        self.files.get(name).map(String::as_str).ok_or_else(|| Error::Io {
            path: self.path(name),
            source: IoError::new(std::io::ErrorKind::NotFound, "missing from the machine folder"),
        })
    }
}

impl Machine {
    /// The machine shipped with the project, from its embedded files ([`BUNDLED_FILES`]).
    pub fn bundled() -> Result<Self> {
        Self::parse(&MachineSources::bundled())
    }

    /// Loads a machine folder such as `assets/cat215b` (the files of [`BUNDLED_FILES`]).
    pub fn load(dir: impl AsRef<Path>) -> Result<Self> {
        Self::parse(&MachineSources::read_dir(dir.as_ref())?)
    }

    /// Loads a machine from a URDF and a hydraulics file given by path (the stability, motion and
    /// engine files beside the hydraulics file).
    pub fn load_files(urdf_path: &Path, hydraulics_path: &Path) -> Result<Self> {
        let read = |p: &Path| std::fs::read_to_string(p).map_err(|e| Error::io(p, e));
        let dir = urdf_path.parent().unwrap_or(Path::new("")).to_path_buf();
        let mut src = MachineSources {
            dir,
            files: BTreeMap::new(),
        };
        src.files.insert(URDF_FILE.into(), read(urdf_path)?);
        src.files.insert(HYDRAULICS_FILE.into(), read(hydraulics_path)?);
        src.files.insert(
            STABILITY_FILE.into(),
            read(&hydraulics_path.with_file_name(STABILITY_FILE))?,
        );
        src.files
            .insert(MOTION_FILE.into(), read(&hydraulics_path.with_file_name(MOTION_FILE))?);
        src.files
            .insert(ENGINE_FILE.into(), read(&hydraulics_path.with_file_name(ENGINE_FILE))?);
        Self::parse(&src)
    }

    /// Builds the machine from the text of its files, checking that they describe the
    /// swing–boom–stick arm of Appendix A and a usable circuit; every problem is a typed error
    /// naming the file and the field.
    pub fn parse(src: &MachineSources) -> Result<Self> {
        let urdf_path = src.path(URDF_FILE);
        let hydraulics_path = src.path(HYDRAULICS_FILE);
        let urdf = parse_urdf(&urdf_path, src.text(URDF_FILE)?)?;
        let file: HydraulicsFile = parse_toml(&hydraulics_path, src.text(HYDRAULICS_FILE)?)?;
        check_urdf_numbers(&urdf).map_err(|m| machine_err(&urdf_path, m))?;
        let g = file.environment.gravity_m_s2;
        if !(g > 0.0 && g.is_finite()) {
            return Err(machine_err(
                &hydraulics_path,
                format!("environment.gravity_m_s2 must be a positive number, got {g}"),
            ));
        }
        let gravity = Vector3::new(0.0, 0.0, -g);
        let chain = Chain::from_urdf(&urdf, BASE, gravity).map_err(|e| machine_err(&urdf_path, e.to_string()))?;
        let kinematics = kinematics_from_chain(&chain, &urdf).map_err(|m| machine_err(&urdf_path, m))?;
        let hydraulics = hydraulics_from_file(&file).map_err(|m| machine_err(&hydraulics_path, m))?;
        let stability_path = src.path(STABILITY_FILE);
        let stext = src.text(STABILITY_FILE)?;
        let moving_mass: f64 = chain.bodies.iter().map(|b| b.mass).sum();
        let stability = Stability::from_toml(stext, moving_mass).map_err(|e| match e {
            StabilityError::Syntax { span: Some(r), msg } => {
                let (line, column) = line_col(stext, r.start);
                Error::MachineSyntax {
                    path: stability_path.clone(),
                    line,
                    column,
                    msg,
                }
            }
            e => machine_err(&stability_path, e.to_string()),
        })?;
        let (joint_jerk_limit, fence_defaults) = parse_motion(&src.path(MOTION_FILE), src.text(MOTION_FILE)?)?;
        let engine = parse_engine(&src.path(ENGINE_FILE), src.text(ENGINE_FILE)?, hydraulics.pump.power())?;
        // The collision geometry, built once: every plan and check of this machine uses it.
        let geometry = ArmGeometry::new(&chain, &urdf).map_err(|e| machine_err(&urdf_path, e.to_string()))?;
        Ok(Self {
            kinematics,
            chain,
            hydraulics,
            stability,
            urdf,
            urdf_path,
            joint_jerk_limit,
            geometry,
            engine,
            fence_defaults,
        })
    }

    /// End-effector position for joint angles, eq. (A.2).
    pub fn forward(&self, q: &Joints) -> [f64; 3] {
        self.kinematics.forward(q)
    }

    /// Valid joint angles for a Cartesian point (IK A.6 + limits), naming `knot` in errors.
    pub fn solve_knot(&self, p: &[f64; 3], knot: usize) -> Result<Joints> {
        self.kinematics.solve_knot(p, knot)
    }

    /// The same machine with its cross-over valves switched on or off (overrides the file).
    pub fn with_crossover(&self, on: bool) -> Self {
        Self {
            hydraulics: self.hydraulics.with_crossover(on),
            ..self.clone()
        }
    }

    /// This machine as a request's cross-over option asks: itself when the option is unset or
    /// agrees with the file, else [`Machine::with_crossover`].
    pub fn for_crossover(&self, crossover: Option<bool>) -> std::borrow::Cow<'_, Machine> {
        match crossover {
            Some(on) if on != self.hydraulics.crossover_on() => std::borrow::Cow::Owned(self.with_crossover(on)),
            _ => std::borrow::Cow::Borrowed(self),
        }
    }

    /// The chain carrying `payload_kg` at the end-effector.
    pub fn chain_with_payload(&self, payload_kg: f64) -> Chain {
        self.chain
            .with_point_mass(payload_kg, END_EFFECTOR)
            .unwrap_or_else(|| self.chain.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn cylinders_stay_within_their_stroke_over_the_joint_range() {
        let m = Machine::bundled().unwrap();
        for (cyl, lim) in [
            (&m.hydraulics.boom, m.kinematics.limits[1].unwrap()),
            (&m.hydraulics.stick, m.kinematics.limits[2].unwrap()),
        ] {
            for i in 0..=100 {
                let th = lim.min + (lim.max - lim.min) * i as f64 / 100.0;
                let x = cyl.displacement(th);
                assert!(x > -0.01 && x < cyl.stroke + 0.01, "X = {x} outside 0..{}", cyl.stroke);
            }
        }
        // Boom extends to lift, stick extends to curl in.
        assert!(m.hydraulics.boom.jacobian(0.0) > 0.0);
        assert!(m.hydraulics.stick.jacobian(-1.5) < 0.0);
    }

    fn asset_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/cat215b")
    }

    #[test]
    fn embedded_files_are_the_asset_folder() {
        // Every file of assets/cat215b is embedded, byte for byte, so the bundled machine is the
        // one in the source tree.
        let mut on_disk: Vec<String> = std::fs::read_dir(asset_dir())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        on_disk.sort();
        let mut embedded: Vec<String> = BUNDLED_FILES.iter().map(|(n, _)| n.to_string()).collect();
        embedded.sort();
        assert_eq!(embedded, on_disk, "add the new file to BUNDLED_FILES");
        for (name, text) in BUNDLED_FILES {
            assert_eq!(
                std::fs::read_to_string(asset_dir().join(name)).unwrap(),
                *text,
                "{name}"
            );
        }
        let from_disk = Machine::load(asset_dir()).unwrap();
        let bundled = Machine::bundled().unwrap();
        assert_eq!(from_disk.hydraulics, bundled.hydraulics);
        assert_eq!(from_disk.urdf_path, asset_dir().join(URDF_FILE));
        assert_eq!(bundled.urdf_path, Path::new(BUNDLED_DIR).join(URDF_FILE));
    }

    #[test]
    fn stability_file_gives_the_undercarriage_the_rest_of_the_operating_mass() {
        let m = Machine::bundled().unwrap();
        let text = MachineSources::bundled().text(STABILITY_FILE).unwrap().to_string();
        let operating: f64 = text
            .lines()
            .find_map(|l| l.strip_prefix("operating_mass_kg = "))
            .unwrap()
            .parse()
            .unwrap();
        let moving: f64 = m.chain.bodies.iter().map(|b| b.mass).sum();
        assert_relative_eq!(m.stability.undercarriage_mass + moving, operating, max_relative = 1e-12);
        assert_eq!(m.stability.lines.len(), 4);
        // An operating mass below the URDF's moving masses is refused with the reason.
        let bad = text.replace(
            &format!("operating_mass_kg = {operating:.1}"),
            "operating_mass_kg = 9000.0",
        );
        assert_ne!(bad, text);
        let err = Stability::from_toml(&bad, moving).unwrap_err().to_string();
        assert!(err.contains("undercarriage mass must be positive"), "{err}");
    }
}

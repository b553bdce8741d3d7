//! Presets: a taught path as a TOML file (`presets/*.toml`), read and written losslessly.
//!
//! Schema: optional `name`, `description`, `payload_kg` (default 0), and exactly one of
//! `knots_xyz_m = [[x, y, z], …]` (m, Appendix A base frame) or
//! `knots_joint_deg = [[swing, boom, stick], …]` (deg); optional work cell (`scene/`):
//! `ground_z_m` (m, base frame) and `obstacles = [{ name, box = { center_m, size_m, yaw_deg } }`
//! or `{ name, cylinder = { center_m, radius_m, height_m } }, …]`; optional virtual fences
//! (`scene/fence_spec.rs`): a `[fences]` table of `ceiling_z_m`, `floor_z_m` (m, at or above `ground_z_m`),
//! `swing_deg = [min, max]`, `keep_out = [{ name, box = { center_m, size_m, yaw_deg } }, …]`,
//! `braking_distance_m` and `stop_tolerance_m`. Unknown keys are errors.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, decode_utf8, line_col};
use crate::path::Knots;
use crate::scene::{FenceSpec, Obstacle, Scene};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PresetFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    description: Option<String>,
    #[serde(default)]
    payload_kg: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    knots_xyz_m: Option<Vec<[f64; 3]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    knots_joint_deg: Option<Vec<[f64; 3]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    ground_z_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    knot_tolerance_m: Option<KnotTolerance>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    obstacles: Vec<Obstacle>,
    #[serde(default, skip_serializing_if = "FenceSpec::is_unset")]
    fences: FenceSpec,
}

/// How far the planner may move the knots (m, [`PlanRequest::knot_tolerance_m`](crate::PlanRequest::knot_tolerance_m)): one radius for
/// every knot but the first and the last, or one per knot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum KnotTolerance {
    /// The same radius for the inner knots; the first and the last stay where taught.
    Inner(f64),
    /// One radius per knot, in order.
    PerKnot(Vec<f64>),
}

impl KnotTolerance {
    /// The radius of each of `n` knots (m).
    pub fn per_knot(&self, n: usize) -> Vec<f64> {
        match self {
            Self::Inner(r) => (0..n).map(|k| if k == 0 || k + 1 == n { 0.0 } else { *r }).collect(),
            Self::PerKnot(v) => v.clone(),
        }
    }
}

/// The presets shipped in `presets/`, embedded at build time as (name, TOML text), so a bundled
/// preset opens by name from any folder. A test fails while `presets/` holds a file not listed.
pub const BUNDLED: &[(&str, &str)] = &[
    (
        "example1_pick_and_place",
        include_str!("../../../presets/example1_pick_and_place.toml"),
    ),
    (
        "example1_4_knots",
        include_str!("../../../presets/example1_4_knots.toml"),
    ),
    (
        "example1_6_knots",
        include_str!("../../../presets/example1_6_knots.toml"),
    ),
    (
        "example1_10_knots",
        include_str!("../../../presets/example1_10_knots.toml"),
    ),
    (
        "example2_straight_line",
        include_str!("../../../presets/example2_straight_line.toml"),
    ),
    (
        "example2_8_knots",
        include_str!("../../../presets/example2_8_knots.toml"),
    ),
    ("truck_loading", include_str!("../../../presets/truck_loading.toml")),
    ("walled_cell", include_str!("../../../presets/walled_cell.toml")),
    ("fenced_cell", include_str!("../../../presets/fenced_cell.toml")),
];

/// Label used in place of a folder for the embedded presets in messages.
pub const BUNDLED_DIR: &str = "(bundled)/presets";

/// The bundled presets, (name, TOML text), Example 1 first.
pub fn bundled() -> &'static [(&'static str, &'static str)] {
    BUNDLED
}

/// Names of the presets available by name: `*.toml` in `dir` (when given) and the bundled ones,
/// sorted, each once.
pub fn names(dir: Option<&Path>) -> Vec<String> {
    let mut out: Vec<String> = BUNDLED.iter().map(|(n, _)| (*n).to_string()).collect();
    if let Some(entries) = dir.and_then(|d| std::fs::read_dir(d).ok()) {
        for e in entries.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "toml")
                && let Some(stem) = p.file_stem()
            {
                out.push(stem.to_string_lossy().into_owned());
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

/// A taught path with its payload, as stored in a preset file.
#[derive(Debug, Clone, PartialEq)]
pub struct Preset {
    /// Short name.
    pub name: Option<String>,
    /// One-paragraph description.
    pub description: Option<String>,
    /// Payload (kg).
    pub payload_kg: f64,
    /// The knots (joint knots in radians).
    pub knots: Knots,
    /// The work cell: obstacles and ground (empty when the file has none).
    pub scene: Scene,
    /// How far the planner may move the knots; `None`: not at all.
    pub knot_tolerance_m: Option<KnotTolerance>,
}

impl Preset {
    /// Parses a preset file's bytes (UTF-8 TOML); `path` names the file in errors.
    pub fn parse_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        let text = decode_utf8(bytes).map_err(|(line, column, msg)| Error::Preset {
            path: path.to_path_buf(),
            line,
            column,
            msg,
        })?;
        Self::parse(text, path)
    }

    /// Parses preset TOML; `path` is only used to name the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let err = |offset: Option<usize>, msg: String| {
            let (line, column) = offset.map(|o| line_col(text, o)).unwrap_or((1, 1));
            Error::Preset {
                path: path.to_path_buf(),
                line,
                column,
                msg,
            }
        };
        let f: PresetFile =
            toml::from_str(text).map_err(|e| err(e.span().map(|s| s.start), e.message().trim().to_string()))?;
        // A number TOML accepts (nan, inf) can still be no position or mass: named at its key.
        let at_key = |key: &str| text.find(key);
        if !(f.payload_kg >= 0.0 && f.payload_kg.is_finite()) {
            return Err(err(
                at_key("payload_kg"),
                format!("payload_kg = {} must be a finite number of kg, 0 or more", f.payload_kg),
            ));
        }
        for (key, list) in [("knots_xyz_m", &f.knots_xyz_m), ("knots_joint_deg", &f.knots_joint_deg)] {
            if let Some((i, v)) = list
                .iter()
                .flatten()
                .enumerate()
                .find_map(|(i, k)| k.iter().find(|v| !v.is_finite()).map(|v| (i, *v)))
            {
                return Err(err(
                    at_key(key),
                    format!("{key}: knot {i} has {v}, give finite numbers"),
                ));
            }
        }
        // The fences' own keys, each named at its place in the file.
        if let Err(e) = f.fences.validate(f.ground_z_m) {
            let at = text
                .find("[fences]")
                .and_then(|start| text[start..].find(e.key).map(|o| start + o))
                .or(at_key(e.key));
            return Err(err(at, e.msg));
        }
        let scene = Scene {
            obstacles: f.obstacles,
            ground_z_m: f.ground_z_m,
            fences: f.fences,
        };
        if let Err(e) = scene.validate() {
            let msg = match e {
                Error::BadScene { msg } => msg,
                other => other.to_string(),
            };
            let key = if scene.ground_z_m.is_some_and(|g| !g.is_finite()) {
                "ground_z_m"
            } else {
                "obstacles"
            };
            return Err(err(at_key(key), msg));
        }
        if let Some(t) = &f.knot_tolerance_m {
            let n = f
                .knots_xyz_m
                .as_ref()
                .or(f.knots_joint_deg.as_ref())
                .map_or(0, Vec::len);
            // The one radius is checked as given, even where only end knots would carry it.
            let v = match t {
                KnotTolerance::Inner(r) => vec![*r; n],
                KnotTolerance::PerKnot(v) => v.clone(),
            };
            if v.len() != n || v.iter().any(|r| !(*r >= 0.0 && r.is_finite())) {
                return Err(err(
                    at_key("knot_tolerance_m"),
                    format!("knot_tolerance_m must be one radius of 0 m or more, or {n} of them (one per knot)"),
                ));
            }
        }
        let knots = match (f.knots_xyz_m, f.knots_joint_deg) {
            (Some(k), None) => Knots::Cartesian(k),
            (None, Some(k)) => Knots::Joint(k.iter().map(|q| q.map(f64::to_radians)).collect()),
            (Some(_), Some(_)) => return Err(err(None, "give either knots_xyz_m or knots_joint_deg, not both".into())),
            (None, None) => {
                return Err(err(
                    None,
                    "no knots: add knots_xyz_m = [[x, y, z], ...] or knots_joint_deg = [[swing, boom, stick], ...]"
                        .into(),
                ));
            }
        };
        Ok(Self {
            name: f.name,
            description: f.description,
            payload_kg: f.payload_kg,
            knots,
            scene,
            knot_tolerance_m: f.knot_tolerance_m,
        })
    }

    /// Reads a preset file.
    pub fn load(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        Self::parse_bytes(&bytes, path)
    }

    /// Opens a preset given as a path or a name: an existing file (or any spec with a folder in
    /// it) first, then `NAME.toml` in `dir` (the `--presets` folder, when given), then the
    /// bundled preset `NAME` (`.toml` optional).
    pub fn open(spec: &str, dir: Option<&Path>) -> Result<Self> {
        let as_path = Path::new(spec);
        // A spec with a folder in it is a path: a missing file is an I/O error naming it.
        if as_path.is_file() || as_path.components().count() > 1 {
            return Self::load(as_path);
        }
        let name = spec.strip_suffix(".toml").unwrap_or(spec);
        if let Some(d) = dir {
            let p = d.join(format!("{name}.toml"));
            if p.is_file() {
                return Self::load(&p);
            }
        }
        match BUNDLED.iter().find(|(n, _)| *n == name) {
            Some((n, text)) => Self::parse(text, &Path::new(BUNDLED_DIR).join(format!("{n}.toml"))),
            None => Err(Error::UnknownPreset {
                name: spec.to_string(),
                available: names(dir),
            }),
        }
    }

    /// The preset as TOML text.
    pub fn to_toml(&self) -> String {
        let (xyz, joint) = match &self.knots {
            Knots::Cartesian(k) => (Some(k.clone()), None),
            Knots::Joint(k) => (None, Some(k.iter().map(|q| q.map(f64::to_degrees)).collect())),
        };
        let f = PresetFile {
            name: self.name.clone(),
            description: self.description.clone(),
            payload_kg: self.payload_kg,
            knots_xyz_m: xyz,
            knots_joint_deg: joint,
            ground_z_m: self.scene.ground_z_m,
            knot_tolerance_m: self.knot_tolerance_m.clone(),
            obstacles: self.scene.obstacles.clone(),
            fences: self.scene.fences.clone(),
        };
        toml::to_string(&f).unwrap_or_default()
    }

    /// Writes the preset atomically: to a temporary file beside it, then renamed over it, so a
    /// crash never leaves a half-written path behind.
    pub fn save(&self, path: &Path) -> Result<()> {
        let io = |e: std::io::Error| Error::io(path, e);
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let tmp = path.with_extension("toml.tmp");
        {
            let mut f = std::fs::File::create(&tmp).map_err(io)?;
            f.write_all(self.to_toml().as_bytes()).map_err(io)?;
            f.sync_all().map_err(io)?;
        }
        std::fs::rename(&tmp, path).map_err(io)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_through_toml_is_lossless() {
        let p = Preset {
            name: Some("t".into()),
            description: None,
            payload_kg: 500.0,
            knots: Knots::Cartesian(vec![[4.0, 0.1, -1.0], [5.123456789, 2.0, 0.5]]),
            scene: Scene::default(),
            knot_tolerance_m: None,
        };
        let back = Preset::parse(&p.to_toml(), Path::new("x.toml")).unwrap();
        assert_eq!(back, p);
        let dir = std::env::temp_dir().join(format!("hydroplan-preset-{}", std::process::id()));
        let file = dir.join("p.toml");
        p.save(&file).unwrap();
        assert_eq!(Preset::load(&file).unwrap(), p);
    }

    #[test]
    fn scene_round_trips_and_its_unknown_keys_are_errors() {
        use crate::scene::CylinderObstacle;
        let mut post = Obstacle {
            cylinder: Some(CylinderObstacle {
                center_m: [2.0, -3.0, -1.0],
                radius_m: 0.15,
                height_m: 2.0,
            }),
            ..Obstacle::boxed("post", [0.0; 3], [1.0; 3], 0.0)
        };
        post.cuboid = None;
        let p = Preset {
            name: Some("cell".into()),
            description: None,
            payload_kg: 0.0,
            knots: Knots::Cartesian(vec![[4.0, 0.1, -1.0], [5.0, 2.0, 0.5]]),
            scene: Scene {
                obstacles: vec![
                    Obstacle::boxed("truck bed", [1.0, 5.5, -1.1], [2.4, 6.0, 1.8], 12.5),
                    post,
                ],
                ground_z_m: Some(-2.0),
                ..Scene::default()
            },
            knot_tolerance_m: Some(KnotTolerance::PerKnot(vec![0.0, 0.25])),
        };
        let text = p.to_toml();
        assert_eq!(Preset::parse(&text, Path::new("x.toml")).unwrap(), p, "{text}");
        // An unknown key inside an obstacle, inside its box, or a second shape: errors.
        let base = "knots_xyz_m = [[4, 0, -1], [5, 2, 0]]\n";
        for bad in [
            "obstacles = [{ name = \"a\", box = { center_m = [1, 2, 3], size_m = [1, 1, 1] }, colour = 1 }]\n",
            "obstacles = [{ name = \"a\", box = { center_m = [1, 2, 3], size_m = [1, 1, 1], yaw = 3 } }]\n",
            "obstacles = [{ name = \"a\", sphere = { center_m = [1, 2, 3] } }]\n",
            "obstacles = [{ name = \"a\" }]\n",
            "obstacles = [{ name = \"a\", box = { center_m = [1, 2, 3], size_m = [1, -1, 1] } }]\n",
            "ground_z_m = nan\n",
            "knot_tolerance_m = [0.1]\n",
            "knot_tolerance_m = -0.1\n",
        ] {
            let e = Preset::parse(&format!("{base}{bad}"), Path::new("bad.toml")).unwrap_err();
            assert!(matches!(e, Error::Preset { line: 2, .. }), "{bad}: {e}");
        }
        let one = Preset::parse(&format!("{base}knot_tolerance_m = 0.3\n"), Path::new("a")).unwrap();
        assert_eq!(one.knot_tolerance_m, Some(KnotTolerance::Inner(0.3)));
        assert_eq!(
            one.knot_tolerance_m.as_ref().unwrap().per_knot(4),
            vec![0.0, 0.3, 0.3, 0.0]
        );
        assert_eq!(Preset::parse(&one.to_toml(), Path::new("a")).unwrap(), one);
        // Presets without a scene parse to an empty one.
        assert_eq!(Preset::parse(base, Path::new("a")).unwrap().scene, Scene::default());
    }

    #[test]
    fn fences_round_trip_and_bad_values_are_refused_naming_their_key() {
        let base = "knots_xyz_m = [[4, 0, -1], [5, 2, 0]]\nground_z_m = -2.0\n";
        let good = format!(
            "{base}[fences]\nceiling_z_m = 4.5\nfloor_z_m = -1.5\nswing_deg = [-10.0, 100.0]\nbraking_distance_m = 0.8\n\
             keep_out = [{{ name = \"hut\", box = {{ center_m = [-5.0, -5.0, -2.0], size_m = [3.0, 3.0, 3.0] }} }}]\n"
        );
        let p = Preset::parse(&good, Path::new("f.toml")).unwrap();
        let f = &p.scene.fences;
        assert_eq!(
            (
                f.ceiling_z_m,
                f.floor_z_m,
                f.swing_deg,
                f.braking_distance_m,
                f.stop_tolerance_m
            ),
            (Some(4.5), Some(-1.5), Some([-10.0, 100.0]), Some(0.8), None)
        );
        assert_eq!(f.keep_out[0].name, "hut");
        assert_eq!(
            Preset::parse(&p.to_toml(), Path::new("f.toml")).unwrap(),
            p,
            "{}",
            p.to_toml()
        );
        // Each bad value is refused at its line, naming its key.
        for (bad, key) in [
            ("swing_deg = [30.0, -10.0]", "swing_deg"),
            ("swing_deg = [0.0, inf]", "swing_deg"),
            ("ceiling_z_m = 1.0\nfloor_z_m = 1.5", "floor_z_m"),
            ("floor_z_m = -2.5", "floor_z_m"),
            ("ceiling_z_m = nan", "ceiling_z_m"),
            ("braking_distance_m = 0.0", "braking_distance_m"),
            ("braking_distance_m = 0.5\nstop_tolerance_m = 0.5", "stop_tolerance_m"),
            (
                "keep_out = [{ name = \"hut\", box = { center_m = [0.0, 0.0, 0.0], size_m = [1.0, 0.0, 1.0] } }]",
                "keep_out",
            ),
        ] {
            let text = format!("{base}[fences]\n{bad}\n");
            match Preset::parse(&text, Path::new("bad.toml")) {
                Err(Error::Preset { line, msg, .. }) => {
                    assert!(msg.contains(&format!("fences.{key}")), "{bad}: {msg}");
                    let at = text.lines().nth(line - 1).unwrap_or_default();
                    assert!(at.starts_with(key), "{bad}: line {line} is '{at}'");
                }
                other => panic!("{bad}: {other:?}"),
            }
        }
        // Unknown keys, in the table or a keep-out, are errors.
        for bad in [
            "wall_z_m = 3.0",
            "keep_out = [{ name = \"hut\", box = { center_m = [0.0, 0.0, 0.0], size_m = [1.0, 1.0, 1.0] }, colour = 1 }]",
            "keep_out = [{ name = \"hut\", cylinder = { center_m = [0.0, 0.0, 0.0], radius_m = 1.0, height_m = 1.0 } }]",
        ] {
            let e = Preset::parse(&format!("{base}[fences]\n{bad}\n"), Path::new("bad.toml")).unwrap_err();
            assert!(matches!(e, Error::Preset { line: 4, .. }), "{bad}: {e}");
        }
    }

    #[test]
    fn unknown_key_is_an_error_with_line_and_column() {
        let text = "name = \"a\"\npayload = 3\nknots_xyz_m = [[1, 2, 3], [2, 3, 4]]\n";
        match Preset::parse(text, Path::new("bad.toml")) {
            Err(Error::Preset { line, column, msg, .. }) => {
                assert_eq!((line, column), (2, 1), "{msg}");
                assert!(msg.contains("payload"), "{msg}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn malformed_toml_names_line_and_column() {
        let text = "payload_kg = 1\nknots_xyz_m = [[1, 2, 3], [2, 3\n";
        let e = Preset::parse(text, Path::new("m.toml")).unwrap_err();
        assert!(matches!(e, Error::Preset { line: 2, .. }), "{e}");
    }

    #[test]
    fn embedded_presets_are_the_presets_folder() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../presets");
        let on_disk = names(Some(&dir));
        let mut embedded: Vec<String> = BUNDLED.iter().map(|(n, _)| n.to_string()).collect();
        embedded.sort();
        assert_eq!(embedded, on_disk, "add the new preset to BUNDLED");
        for (name, text) in BUNDLED {
            assert_eq!(
                std::fs::read_to_string(dir.join(format!("{name}.toml"))).unwrap(),
                *text,
                "{name}"
            );
        }
    }

    #[test]
    fn open_takes_a_path_a_folder_name_or_a_bundled_name() {
        let by_name = Preset::open("example1_pick_and_place", None).unwrap();
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../presets");
        let by_path = Preset::open(dir.join("example1_pick_and_place.toml").to_str().unwrap(), None).unwrap();
        assert_eq!(by_name, by_path);
        assert_eq!(Preset::open("example1_pick_and_place.toml", None).unwrap(), by_name);
        // A folder's preset wins over the bundled one of the same name.
        let own = std::env::temp_dir().join(format!("hydroplan-presets-{}", std::process::id()));
        let mine = Preset {
            name: Some("mine".into()),
            description: None,
            payload_kg: 1.0,
            knots: Knots::Joint(vec![[0.0, 0.1, -1.0], [0.2, 0.1, -1.0]]),
            scene: Scene::default(),
            knot_tolerance_m: None,
        };
        mine.save(&own.join("example1_pick_and_place.toml")).unwrap();
        mine.save(&own.join("my_path.toml")).unwrap();
        assert_eq!(
            Preset::open("example1_pick_and_place", Some(&own))
                .unwrap()
                .name
                .as_deref(),
            Some("mine")
        );
        assert!(names(Some(&own)).contains(&"my_path".to_string()));
        assert!(matches!(
            Preset::open("/nonexistent/p.toml", Some(&own)),
            Err(Error::Io { .. })
        ));
        match Preset::open("no_such_path", Some(&own)) {
            Err(e @ Error::UnknownPreset { .. }) => {
                let msg = e.to_string();
                assert!(
                    msg.contains("no_such_path") && msg.contains("example1_pick_and_place") && msg.contains("my_path"),
                    "{msg}"
                );
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn both_or_no_knot_lists_are_errors() {
        assert!(Preset::parse("payload_kg = 0\n", Path::new("a")).is_err());
        assert!(Preset::parse("knots_xyz_m = [[1,2,3]]\nknots_joint_deg = [[1,2,3]]\n", Path::new("a")).is_err());
    }
}

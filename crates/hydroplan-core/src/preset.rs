//! Presets: a taught path as a TOML file (`presets/*.toml`), read and written losslessly.
//!
//! Schema: optional `name`, `description`, `payload_kg` (default 0), and exactly one of
//! `knots_xyz_m = [[x, y, z], …]` (m, Appendix A base frame) or
//! `knots_joint_deg = [[swing, boom, stick], …]` (deg). Unknown keys are errors.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::planner::Knots;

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
}

/// 1-based line and column of a byte offset in `text`.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

impl Preset {
    /// Parses preset TOML; `path` is only used to name the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let err = |offset: Option<usize>, msg: String| {
            let (line, column) = offset.map(|o| line_col(text, o)).unwrap_or((1, 1));
            Error::Preset { path: path.to_path_buf(), line, column, msg }
        };
        let f: PresetFile = toml::from_str(text).map_err(|e| err(e.span().map(|s| s.start), e.message().trim().to_string()))?;
        let knots = match (f.knots_xyz_m, f.knots_joint_deg) {
            (Some(k), None) => Knots::Cartesian(k),
            (None, Some(k)) => Knots::Joint(k.iter().map(|q| q.map(f64::to_radians)).collect()),
            (Some(_), Some(_)) => return Err(err(None, "give either knots_xyz_m or knots_joint_deg, not both".into())),
            (None, None) => return Err(err(None, "no knots: add knots_xyz_m = [[x, y, z], ...] or knots_joint_deg = [[swing, boom, stick], ...]".into())),
        };
        Ok(Self { name: f.name, description: f.description, payload_kg: f.payload_kg, knots })
    }

    /// Reads a preset file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io { path: path.to_path_buf(), msg: e.to_string() })?;
        Self::parse(&text, path)
    }

    /// The preset as TOML text.
    pub fn to_toml(&self) -> String {
        let (xyz, joint) = match &self.knots {
            Knots::Cartesian(k) => (Some(k.clone()), None),
            Knots::Joint(k) => (None, Some(k.iter().map(|q| q.map(f64::to_degrees)).collect())),
        };
        let f = PresetFile { name: self.name.clone(), description: self.description.clone(), payload_kg: self.payload_kg, knots_xyz_m: xyz, knots_joint_deg: joint };
        toml::to_string(&f).unwrap_or_default()
    }

    /// Writes the preset atomically: to a temporary file beside it, then renamed over it, so a
    /// crash never leaves a half-written path behind.
    pub fn save(&self, path: &Path) -> Result<()> {
        let io = |e: std::io::Error| Error::Io { path: path.to_path_buf(), msg: e.to_string() };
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
        };
        let back = Preset::parse(&p.to_toml(), Path::new("x.toml")).unwrap();
        assert_eq!(back, p);
        let dir = std::env::temp_dir().join(format!("hydroplan-preset-{}", std::process::id()));
        let file = dir.join("p.toml");
        p.save(&file).unwrap();
        assert_eq!(Preset::load(&file).unwrap(), p);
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
    fn both_or_no_knot_lists_are_errors() {
        assert!(Preset::parse("payload_kg = 0\n", Path::new("a")).is_err());
        assert!(Preset::parse("knots_xyz_m = [[1,2,3]]\nknots_joint_deg = [[1,2,3]]\n", Path::new("a")).is_err());
    }
}

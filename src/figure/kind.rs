//! Which plot to draw and in which file format: the names `--plot` and the output's extension give.

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use super::FigureError;

/// Which plot to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotKind {
    /// Desired flows Q_d to swing, boom, stick, line 2's sum and the available pump flow over time.
    Flows,
    /// k1, k2, k over time, λ = 1 / min k and the tip margin.
    Scaling,
    /// Joint velocities over time (and, for the optimal timing, the constant scaling's).
    Velocities,
    /// The gauges at one instant as bars: pump flows, pressures, spools, k1, k2, k, tip margin.
    Gauges,
}

impl PlotKind {
    /// Every plot, in the order the help lists them.
    pub const ALL: [PlotKind; 4] = [
        PlotKind::Flows,
        PlotKind::Scaling,
        PlotKind::Velocities,
        PlotKind::Gauges,
    ];

    /// The name `--plot` takes.
    pub fn name(self) -> &'static str {
        match self {
            PlotKind::Flows => "flows",
            PlotKind::Scaling => "scaling",
            PlotKind::Velocities => "velocities",
            PlotKind::Gauges => "gauges",
        }
    }
}

impl fmt::Display for PlotKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for PlotKind {
    type Err = FigureError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        PlotKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| FigureError::UnknownPlot { name: s.to_string() })
    }
}

/// The file format, from the output's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// A bitmap of [`SIZE`](super::SIZE) pixels, 8-bit RGB.
    Png,
    /// A vector drawing of [`SIZE`](super::SIZE) user units.
    Svg,
}

impl Format {
    /// The format a path's extension names (`.png` or `.svg`, any case).
    pub fn of(path: &Path) -> Result<Format, FigureError> {
        let ext = path.extension().map(|e| e.to_string_lossy().to_lowercase());
        match ext.as_deref() {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            _ => Err(FigureError::Extension {
                path: path.to_path_buf(),
                extension: ext.map(|e| format!(".{e}")).unwrap_or_else(|| "none".into()),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_extension_picks_the_format_and_anything_else_is_named() {
        assert_eq!(Format::of(Path::new("a/b.png")).ok(), Some(Format::Png));
        assert_eq!(Format::of(Path::new("b.SVG")).ok(), Some(Format::Svg));
        let e = Format::of(Path::new("b.jpg")).unwrap_err().to_string();
        assert!(e.contains(".jpg") && e.contains(".png") && e.contains(".svg"), "{e}");
        let e = Format::of(Path::new("figure")).unwrap_err().to_string();
        assert!(e.contains("none"), "{e}");
    }

    #[test]
    fn plot_names_round_trip_and_an_unknown_one_is_named() {
        for k in PlotKind::ALL {
            assert_eq!(k.name().parse::<PlotKind>().ok(), Some(k));
        }
        let e = "pressure".parse::<PlotKind>().unwrap_err().to_string();
        assert!(e.contains("\"pressure\"") && e.contains("gauges"), "{e}");
    }
}

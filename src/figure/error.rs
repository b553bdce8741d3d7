//! Why a figure was not drawn or not written.

use std::path::PathBuf;

use super::PlotKind;

/// Why a figure was not drawn or not written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FigureError {
    /// `--plot` names no plot.
    #[error("unknown plot {name:?}: use flows, scaling, velocities or gauges")]
    UnknownPlot {
        /// The name given.
        name: String,
    },
    /// The output's extension is neither `.png` nor `.svg`.
    #[error("cannot draw {}: its extension ({extension}) is not a figure format; name the file .png or .svg", path.display())]
    Extension {
        /// The output path.
        path: PathBuf,
        /// Its extension with the dot, or "none".
        extension: String,
    },
    /// The instant asked for lies outside the motion.
    #[error("--at {at_s} s is outside the plan, which runs from 0 to {duration_s:.3} s")]
    OutsidePlan {
        /// The instant asked for (s).
        at_s: f64,
        /// The plan's motion time (s).
        duration_s: f64,
    },
    /// The plan has no samples to draw.
    #[error("the plan has no samples to draw")]
    NoSamples,
    /// The drawing library failed (a font that does not load, a backend error).
    #[error("the {plot} plot could not be drawn: {msg}")]
    Draw {
        /// The plot.
        plot: PlotKind,
        /// What the drawing library said.
        msg: String,
    },
    /// The file could not be written.
    #[error("cannot write {}: {cause}", path.display())]
    Write {
        /// The output path.
        path: PathBuf,
        /// The error of the file system (in the message, so not a `source` too).
        cause: std::io::Error,
    },
}

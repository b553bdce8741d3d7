//! The plain values a chart draws: curves of a time plot, rows and markers of a bar panel, and
//! the legend's entries, in the palette's colours.

use crate::palette::Rgb;

/// One curve of a time plot.
pub(super) struct Series {
    pub(super) name: String,
    pub(super) color: Rgb,
    pub(super) width: u32,
    pub(super) dashed: bool,
    pub(super) points: Vec<(f64, f64)>,
}

impl Series {
    pub(super) fn new(name: impl Into<String>, color: Rgb, width: u32, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            color,
            width,
            dashed: false,
            points,
        }
    }

    pub(super) fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// One entry of a legend: a stroke (solid, dashed or a filled box) and a name.
pub(super) struct Key {
    pub(super) name: String,
    pub(super) color: Rgb,
    pub(super) mark: Mark,
}

/// How a legend entry is stroked: a line of a width, dashes, or a filled box.
#[derive(Clone, Copy)]
pub(super) enum Mark {
    Line(u32),
    Dashed,
    Bar,
}

/// The least and greatest value of the curves, with a margin, 0 and `top` included.
pub(super) fn y_bounds(series: &[Series], top: f64) -> (f64, f64) {
    let (lo, hi) = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (if lo < 0.0 { lo - pad } else { 0.0 }, (hi + pad).max(top))
}

/// One row of a bar panel: a name, its bar segments (colour, value, stacked), and a caption.
pub(super) struct Row {
    pub(super) name: String,
    pub(super) segments: Vec<(Rgb, f64)>,
    pub(super) caption: String,
}

impl Row {
    pub(super) fn bar(name: &str, color: Rgb, value: f64, caption: String) -> Self {
        Row {
            name: name.to_string(),
            segments: vec![(color, value)],
            caption,
        }
    }

    pub(super) fn stacked(name: &str, segments: Vec<(Rgb, f64)>, caption: String) -> Self {
        Row {
            name: name.to_string(),
            segments,
            caption,
        }
    }
}

/// A vertical line across the bars of a panel (a limit): at `x`, dashed or solid, on every row or one.
pub(super) struct Marker {
    pub(super) x: f64,
    pub(super) color: Rgb,
    pub(super) dashed: bool,
    pub(super) row: Option<usize>,
}

impl Marker {
    pub(super) fn solid(x: f64, color: Rgb, row: Option<usize>) -> Self {
        Marker {
            x,
            color,
            dashed: false,
            row,
        }
    }

    pub(super) fn dashed(x: f64, color: Rgb, row: Option<usize>) -> Self {
        Marker {
            x,
            color,
            dashed: true,
            row,
        }
    }
}

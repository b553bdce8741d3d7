//! Figures to take out of the tool: the app's plots of a plan drawn to PNG or SVG, headless.
//!
//! `draw` renders the whole picture in memory (plotters' bitmap backend for PNG, its SVG
//! backend for SVG), then writes it to a temporary file beside the output and renames it over
//! the output, so a failed draw or write never leaves half a file. The bitmap backend measures
//! and draws text with the DejaVu Sans font committed under `assets/fonts/` (registered at run
//! time through plotters' `ab_glyph` feature), so nothing depends on the system's fonts.
//!
//! The plots are the app's, in its colours ([`crate::palette`]) and units ([`crate::units`]):
//! the desired flows of Figs. 4.18, 4.19 and 4.25 against the pump flow; the scaling factors k1,
//! k2, k of eqs. (3.8)–(3.11) with λ = 1 / min k (Sec. 3.2.2, Fig. 3.26); the joint velocities
//! (Figs. 4.22, 4.29); and the gauges at one instant.
//!
//! Here: what to draw ([`PlotKind`], [`Format`]), what each plot shows (`plots`), the values a
//! chart draws (`series`) and the drawing itself (`chart`), the font, the file and the errors.

mod chart;
mod error;
mod file;
mod font;
mod kind;
mod plots;
mod series;

use std::path::Path;

use hydroplan_core::{Machine, Plan, Sample};
use plotters::prelude::*;

pub use error::FigureError;
pub use file::write_atomically;
pub use kind::{Format, PlotKind};

use file::encode_png;
use font::register_font;
use plots::Figure;

/// Width and height of every figure (pixels; the SVG's user units).
pub const SIZE: (u32, u32) = (1280, 720);

/// How far past the motion's end an instant may lie and still be taken as its end (s): the
/// rounding of the end time's own arithmetic.
const AT_SLACK_S: f64 = 1e-9;

/// What [`draw`] drew.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drawn {
    /// The format written.
    pub format: Format,
    /// The instant the gauges show, or the cursor stands at (s); `None` for a time plot without
    /// `at`.
    pub at_s: Option<f64>,
    /// Whether `at_s` is the busiest instant, chosen because no instant was given.
    pub busiest: bool,
}

/// The busiest instant of a motion: the sample demanding the most flow of one pump,
/// max(Q_boom, Q_swing + Q_stick) (the q_need of eqs. 3.8–3.11); the first of equals.
pub fn busiest_instant(samples: &[Sample]) -> Option<f64> {
    samples
        .iter()
        .fold(None, |best: Option<&Sample>, s| match best {
            Some(b) if b.hydraulics.q_need >= s.hydraulics.q_need => Some(b),
            _ => Some(s),
        })
        .map(|s| s.t)
}

/// Draws `plot` of `plan` to `out` (PNG or SVG by its extension), titled with `preset` and the
/// payload. `at` puts the cursor there (time plots) or picks the gauges' instant (default: the
/// [`busiest_instant`]); it must lie within the motion. See [`encode`] for the bytes alone.
pub fn draw(
    plot: PlotKind,
    plan: &Plan,
    machine: &Machine,
    preset: &str,
    at: Option<f64>,
    out: &Path,
) -> Result<Drawn, FigureError> {
    let format = Format::of(out)?;
    let (bytes, drawn) = encode(plot, plan, machine, preset, at, format)?;
    write_atomically(out, &bytes)?;
    Ok(drawn)
}

/// The file [`draw`] writes, as bytes in `format`, and what it drew.
pub fn encode(
    plot: PlotKind,
    plan: &Plan,
    machine: &Machine,
    preset: &str,
    at: Option<f64>,
    format: Format,
) -> Result<(Vec<u8>, Drawn), FigureError> {
    let samples = plan.samples();
    if samples.is_empty() {
        return Err(FigureError::NoSamples);
    }
    let duration = plan.duration();
    if let Some(t) = at
        && !(t.is_finite() && (0.0..=duration + AT_SLACK_S).contains(&t))
    {
        return Err(FigureError::OutsidePlan {
            at_s: t,
            duration_s: duration,
        });
    }
    let (at_s, busiest) = match (plot, at) {
        (PlotKind::Gauges, None) => (busiest_instant(samples), true),
        (_, at) => (at, false),
    };
    let figure = Figure {
        plot,
        plan,
        machine,
        preset,
        at: at_s,
        busiest,
    };
    let fail = |msg: String| FigureError::Draw { plot, msg };
    let bytes = match format {
        Format::Png => {
            register_font().map_err(fail)?;
            let (w, h) = SIZE;
            let mut rgb = vec![0u8; (w * h * 3) as usize];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
                figure.render(&root).map_err(|e| fail(e.to_string()))?;
                root.present().map_err(|e| fail(e.to_string()))?;
            }
            encode_png(&rgb, SIZE).map_err(|e| fail(e.to_string()))?
        }
        Format::Svg => {
            // Text is laid out (legend widths, label areas) with the same font metrics.
            register_font().map_err(fail)?;
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, SIZE).into_drawing_area();
                figure.render(&root).map_err(|e| fail(e.to_string()))?;
                root.present().map_err(|e| fail(e.to_string()))?;
            }
            text.into_bytes()
        }
    };
    Ok((bytes, Drawn { format, at_s, busiest }))
}

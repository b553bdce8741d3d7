//! Figures to take out of the tool: the app's plots of a plan drawn to PNG or SVG, headless.
//!
//! `draw` renders the whole picture in memory (plotters' bitmap backend for PNG, its SVG
//! backend for SVG), then writes it to a temporary file beside the output and renames it over
//! the output, so a failed draw or write never leaves half a file. The bitmap backend measures
//! and draws text with the DejaVu Sans font committed under `assets/fonts/` (registered at run
//! time through plotters' `ab_glyph` feature), so nothing depends on the system's fonts.
//!
//! The plots are the app's, with its colours: the desired flows of Figs. 4.18, 4.19 and 4.25
//! against the pump flow; the scaling factors k1, k2, k of eqs. (3.8)–(3.11) with λ = 1 / min k
//! (Sec. 3.2.2, Fig. 3.26); the joint velocities (Figs. 4.22, 4.29); and the gauges at one
//! instant.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::OnceLock;

use hydroplan_core::{Machine, Plan, Sample, Timing};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Width and height of every figure (pixels; the SVG's user units).
pub const SIZE: (u32, u32) = (1280, 720);

/// The app's colours (its plots and gauges), so a figure reads like the screen.
pub mod palette {
    use plotters::style::RGBColor;

    /// Swing, boom, stick: the joints' colours in every plot and gauge.
    pub const JOINTS: [RGBColor; 3] = [RGBColor(70, 150, 255), RGBColor(255, 150, 40), RGBColor(80, 200, 90)];
    /// The available pump flow, and k = k1 k2.
    pub const AVAILABLE: RGBColor = RGBColor(20, 20, 20);
    /// Line 2's demand, swing + stick.
    pub const LINE2: RGBColor = RGBColor(130, 60, 160);
    /// k1, the availability factor.
    pub const K1: RGBColor = RGBColor(40, 120, 220);
    /// k2, the priority factor.
    pub const K2: RGBColor = RGBColor(230, 130, 0);
    /// The tip-over margin.
    pub const TIP: RGBColor = RGBColor(140, 60, 170);
    /// The playback cursor.
    pub const CURSOR: RGBColor = RGBColor(200, 0, 120);
    /// Pump pressures.
    pub const PRESSURE: RGBColor = RGBColor(190, 40, 40);
    /// A limit that is exceeded (λ above 1).
    pub const BAD: RGBColor = RGBColor(220, 40, 40);
    /// A limit that holds (λ = 1).
    pub const GOOD: RGBColor = RGBColor(0, 130, 0);
    /// A limit line: the main relief, the least tip margin allowed.
    pub const LIMIT: RGBColor = RGBColor(60, 60, 60);
}

const JOINT_NAMES: [&str; 3] = ["swing", "boom", "stick"];
const FONT_BYTES: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
const FONT: &str = "sans-serif";
/// How far past the motion's end an instant may lie and still be taken as its end (s): the
/// rounding of the end time's own arithmetic.
const AT_SLACK_S: f64 = 1e-9;
/// Width of the legend column at the right of every figure (pixels).
const LEGEND_WIDTH: u32 = 300;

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
    /// A bitmap of [`SIZE`] pixels, 8-bit RGB.
    Png,
    /// A vector drawing of [`SIZE`] user units.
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

/// Registers the committed DejaVu Sans as plotters' sans-serif, once per process.
fn register_font() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
            .map_err(|_| "the bundled font assets/fonts/DejaVuSans.ttf does not load".to_string())
    })
    .clone()
}

/// 8-bit RGB pixels as a PNG file's bytes.
fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(rgb)?;
        writer.finish()?;
    }
    Ok(bytes)
}

/// Writes `bytes` to a temporary file beside `out`, then renames it over `out`: a reader sees
/// the old file or the whole new one, never part of it; on failure the temporary file is removed.
pub fn write_atomically(out: &Path, bytes: &[u8]) -> Result<(), FigureError> {
    let werr = |cause| FigureError::Write {
        path: out.to_path_buf(),
        cause,
    };
    let Some(name) = out.file_name() else {
        return Err(werr(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path names no file",
        )));
    };
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = out.with_file_name(tmp_name);
    let result = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, out));
    if let Err(e) = result {
        // The temporary file may not exist (the write failed at creation); either way none is left.
        let _ = std::fs::remove_file(&tmp);
        return Err(werr(e));
    }
    Ok(())
}

/// m³/s → L/min.
fn lpm(q: f64) -> f64 {
    q * 60_000.0
}

/// Pa → MPa.
fn mpa(p: f64) -> f64 {
    p * 1e-6
}

/// One curve of a time plot.
struct Series {
    name: String,
    color: RGBColor,
    width: u32,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

impl Series {
    fn new(name: impl Into<String>, color: RGBColor, width: u32, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            color,
            width,
            dashed: false,
            points,
        }
    }

    fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// One entry of a legend: a stroke (solid, dashed or a filled box) and a name.
struct Key {
    name: String,
    color: RGBColor,
    mark: Mark,
}

#[derive(Clone, Copy)]
enum Mark {
    Line(u32),
    Dashed,
    Bar,
}

/// A figure being drawn: the plot, the plan and what the title names.
struct Figure<'a> {
    plot: PlotKind,
    plan: &'a Plan,
    machine: &'a Machine,
    preset: &'a str,
    at: Option<f64>,
    busiest: bool,
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

impl Figure<'_> {
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let what = match self.plot {
            PlotKind::Flows => "Desired flows and pump flow".to_string(),
            PlotKind::Scaling => "Scaling factors k1, k2, k and λ".to_string(),
            PlotKind::Velocities => "Joint velocities".to_string(),
            PlotKind::Gauges => match self.at {
                Some(t) if self.busiest => format!("Gauges at t = {t:.2} s (the busiest instant)"),
                Some(t) => format!("Gauges at t = {t:.2} s"),
                None => "Gauges".to_string(),
            },
        };
        let title = format!(
            "{what} — {}, payload {:.0} kg ({} timing, {:.2} s)",
            self.preset,
            self.plan.payload_kg,
            self.plan.timing.name(),
            self.plan.duration()
        );
        let body = root.titled(&title, (FONT, 22).into_font().color(&BLACK))?;
        let (w, _) = body.dim_in_pixel();
        let (plot_area, legend_area) = body.split_horizontally(w - LEGEND_WIDTH);
        let keys = match self.plot {
            PlotKind::Gauges => self.gauges(&plot_area)?,
            _ => {
                let (series, y_desc, top) = self.time_series();
                time_plot(&plot_area, &series, y_desc, top)?;
                series
                    .iter()
                    .map(|s| Key {
                        name: s.name.clone(),
                        color: s.color,
                        mark: if s.dashed { Mark::Dashed } else { Mark::Line(s.width) },
                    })
                    .collect()
            }
        };
        legend(&legend_area, &keys)
    }

    /// The curves of a time plot, its y-axis description and the least top of its y axis.
    fn time_series(&self) -> (Vec<Series>, &'static str, f64) {
        let samples = self.plan.samples();
        let over = |f: &dyn Fn(&Sample) -> f64| -> Vec<(f64, f64)> { samples.iter().map(|s| (s.t, f(s))).collect() };
        let (t0, t1) = (0.0, self.plan.duration());
        let mut series = Vec::new();
        // The factors' plot reaches above 1, so the band where they sit at 1 stays in view.
        let top = if self.plot == PlotKind::Scaling { 1.12 } else { 0.0 };
        let y_desc = match self.plot {
            PlotKind::Flows => {
                for j in 0..3 {
                    series.push(Series::new(
                        format!("Q {}", JOINT_NAMES[j]),
                        palette::JOINTS[j],
                        2,
                        over(&|s| lpm(s.q_desired[j])),
                    ));
                }
                series.push(
                    Series::new(
                        "line 2 = swing + stick",
                        palette::LINE2,
                        2,
                        over(&|s| lpm(s.q_desired[0] + s.q_desired[2])),
                    )
                    .dashed(),
                );
                series.push(Series::new(
                    "available Q (each pump)",
                    palette::AVAILABLE,
                    3,
                    over(&|s| lpm(s.hydraulics.q_available)),
                ));
                "flow (L/min)"
            }
            PlotKind::Scaling => {
                // Widest first: where the factors coincide (k1 = k2 = k = 1 wherever the pumps
                // keep up) each still shows as a band around the next; λ dashed over them.
                series.push(Series::new(
                    "k1 availability",
                    palette::K1,
                    8,
                    over(&|s| s.hydraulics.k1),
                ));
                series.push(Series::new("k2 priority", palette::K2, 5, over(&|s| s.hydraulics.k2)));
                series.push(Series::new(
                    "k = k1 k2",
                    palette::AVAILABLE,
                    2,
                    over(&|s| s.hydraulics.k),
                ));
                let min_k = samples.iter().map(|s| s.hydraulics.k).fold(f64::INFINITY, f64::min);
                let lambda = (1.0 / min_k).max(1.0);
                let color = if lambda > 1.0 + 1e-9 {
                    palette::BAD
                } else {
                    palette::GOOD
                };
                series.push(
                    Series::new(
                        format!("λ = 1 / min k = {lambda:.3}"),
                        color,
                        2,
                        vec![(t0, lambda), (t1, lambda)],
                    )
                    .dashed(),
                );
                series.push(Series::new("tip margin", palette::TIP, 2, over(&|s| s.tip_margin)).dashed());
                if let Some(m) = self.plan.options.min_tip_margin {
                    series.push(
                        Series::new(
                            format!("least tip margin ({m:.2})"),
                            palette::LIMIT,
                            1,
                            vec![(t0, m), (t1, m)],
                        )
                        .dashed(),
                    );
                }
                "scaling factor, tip margin (dimensionless)"
            }
            PlotKind::Velocities => {
                for j in 0..3 {
                    series.push(Series::new(
                        JOINT_NAMES[j],
                        palette::JOINTS[j],
                        2,
                        over(&|s| s.state.vel[j].to_degrees()),
                    ));
                }
                // The optimal timing against the constant scaling of the same spline, as the
                // app's timings plot shows it.
                if self.plan.timing == Timing::Optimal {
                    let tr = &self.plan.trajectory;
                    let d = tr.duration();
                    let n = 300;
                    for j in 0..3 {
                        let pts = (0..=n)
                            .map(|i| {
                                let t = d * i as f64 / n as f64;
                                (t, tr.at(t).vel[j].to_degrees())
                            })
                            .collect();
                        series.push(
                            Series::new(
                                format!("{} constant λ ({d:.2} s)", JOINT_NAMES[j]),
                                palette::JOINTS[j],
                                1,
                                pts,
                            )
                            .dashed(),
                        );
                    }
                }
                "joint velocity (deg/s)"
            }
            PlotKind::Gauges => "",
        };
        if let Some(t) = self.at {
            let (lo, hi) = y_bounds(&series, top);
            series.push(Series::new(
                format!("t = {t:.2} s"),
                palette::CURSOR,
                2,
                vec![(t, lo), (t, hi)],
            ));
        }
        (series, y_desc, top)
    }

    /// The gauges at the figure's instant as four panels of bars; returns the legend's entries.
    fn gauges<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<Vec<Key>, DrawingAreaErrorKind<DB::ErrorType>> {
        let t = self.at.unwrap_or(0.0);
        let s = self.plan.sample_at(t);
        let h = &s.hydraulics;
        let q = s.q_desired.map(lpm);
        let avail = lpm(h.q_available);
        let relief = mpa(self.machine.hydraulics.main_relief);
        let panels = area.split_evenly((2, 2));
        let [a, b, c, d] = panels.as_slice() else {
            return Ok(Vec::new());
        };

        // Pumps: each line's demand stacked per actuator against the flow available.
        let demand = [vec![(1usize, q[1])], vec![(0usize, q[0]), (2, q[2])]];
        let total: Vec<f64> = demand.iter().map(|d| d.iter().map(|x| x.1.max(0.0)).sum()).collect();
        let flow_max = total.iter().copied().fold(avail, f64::max).max(1.0) * 1.1;
        let rows = [
            Row::stacked(
                "pump 1",
                demand[0].iter().map(|&(j, v)| (palette::JOINTS[j], v)).collect(),
                format!("boom {:.0} of {avail:.0} L/min", total[0]),
            ),
            Row::stacked(
                "pump 2",
                demand[1].iter().map(|&(j, v)| (palette::JOINTS[j], v)).collect(),
                format!(
                    "swing {:.0} + stick {:.0} = {:.0} of {avail:.0} L/min",
                    q[0], q[2], total[1]
                ),
            ),
        ];
        bar_panel(
            a,
            "Pump flow",
            "flow (L/min)",
            (0.0, flow_max),
            &rows,
            &[Marker::solid(avail, palette::AVAILABLE, None)],
        )?;

        let p = [mpa(h.p1), mpa(h.p2)];
        let p_max = p.iter().copied().fold(relief, f64::max) * 1.1;
        let rows = [
            Row::bar("P1 (pump 1)", palette::PRESSURE, p[0], format!("{:.1} MPa", p[0])),
            Row::bar("P2 (pump 2)", palette::PRESSURE, p[1], format!("{:.1} MPa", p[1])),
        ];
        bar_panel(
            b,
            "Pump pressure",
            "pressure (MPa)",
            (0.0, p_max),
            &rows,
            &[Marker::dashed(relief, palette::LIMIT, None)],
        )?;

        let rows: Vec<Row> = (0..3)
            .map(|j| {
                let v = h.valves[j].spool;
                Row::bar(JOINT_NAMES[j], palette::JOINTS[j], v, format!("{v:.2}"))
            })
            .collect();
        bar_panel(
            c,
            "Spool displacement",
            "spool (0 closed, 1 fully open)",
            (0.0, 1.15),
            &rows,
            &[],
        )?;

        let min_tip = self.plan.options.min_tip_margin;
        let rows = [
            Row::bar("k1 availability", palette::K1, h.k1, format!("{:.3}", h.k1)),
            Row::bar("k2 priority", palette::K2, h.k2, format!("{:.3}", h.k2)),
            Row::bar("k = k1 k2", palette::AVAILABLE, h.k, format!("{:.3}", h.k)),
            Row::bar("tip margin", palette::TIP, s.tip_margin, format!("{:.2}", s.tip_margin)),
        ];
        let lo = s.tip_margin.min(0.0);
        let markers: Vec<Marker> = min_tip
            .map(|m| Marker::dashed(m, palette::LIMIT, Some(3)))
            .into_iter()
            .collect();
        bar_panel(
            d,
            "Scaling factors, tip margin",
            "dimensionless",
            (lo, 1.15),
            &rows,
            &markers,
        )?;

        let mut keys: Vec<Key> = (0..3)
            .map(|j| Key {
                name: JOINT_NAMES[j].to_string(),
                color: palette::JOINTS[j],
                mark: Mark::Bar,
            })
            .collect();
        keys.push(Key {
            name: "available pump flow".into(),
            color: palette::AVAILABLE,
            mark: Mark::Line(3),
        });
        keys.push(Key {
            name: format!("main relief ({relief:.1} MPa)"),
            color: palette::LIMIT,
            mark: Mark::Dashed,
        });
        keys.push(Key {
            name: "pressure P1, P2".into(),
            color: palette::PRESSURE,
            mark: Mark::Bar,
        });
        for (name, color) in [
            ("k1", palette::K1),
            ("k2", palette::K2),
            ("k", palette::AVAILABLE),
            ("tip margin", palette::TIP),
        ] {
            keys.push(Key {
                name: name.into(),
                color,
                mark: Mark::Bar,
            });
        }
        if let Some(m) = min_tip {
            keys.push(Key {
                name: format!("least tip margin ({m:.2})"),
                color: palette::LIMIT,
                mark: Mark::Dashed,
            });
        }
        Ok(keys)
    }
}

/// The least and greatest value of the curves, with a margin, 0 and `top` included.
fn y_bounds(series: &[Series], top: f64) -> (f64, f64) {
    let (lo, hi) = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (if lo < 0.0 { lo - pad } else { 0.0 }, (hi + pad).max(top))
}

fn label_style() -> TextStyle<'static> {
    (FONT, 17).into_font().color(&BLACK)
}

/// Tick labels with as many decimals as a span of `span` needs: 0 above 20, 1 above 1, else 2.
fn ticks(span: f64) -> impl Fn(&f64) -> String {
    let decimals = if span > 20.0 {
        0
    } else if span > 1.0 {
        1
    } else {
        2
    };
    move |v: &f64| format!("{v:.decimals$}")
}

/// Curves over time with axes: t (s) and `y_desc` (up to at least `top`).
fn time_plot<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    series: &[Series],
    y_desc: &str,
    top: f64,
) -> DrawResult<DB> {
    let (lo, hi) = y_bounds(series, top);
    // The longest curve sets the time axis: the constant scaling can outlast the motion shown.
    let end = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .filter(|t| t.is_finite())
        .fold(1e-6, f64::max);
    let mut chart = ChartBuilder::on(area)
        .margin_top(10)
        .margin_bottom(12)
        .margin_left(10)
        .margin_right(20)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..end, lo..hi)?;
    let (x_ticks, y_ticks) = (ticks(end), ticks(hi - lo));
    chart
        .configure_mesh()
        .x_label_formatter(&x_ticks)
        .y_label_formatter(&y_ticks)
        .max_light_lines(4)
        .x_desc("t (s)")
        .y_desc(y_desc)
        .label_style(label_style())
        .axis_desc_style(label_style())
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(210, 210, 210))
        .draw()?;
    for s in series {
        let style = s.color.stroke_width(s.width);
        if s.dashed {
            chart.draw_series(DashedLineSeries::new(s.points.iter().copied(), 8, 6, style))?;
        } else {
            chart.draw_series(LineSeries::new(s.points.iter().copied(), style))?;
        }
    }
    Ok(())
}

/// One row of a bar panel: a name, its bar segments (colour, value, stacked), and a caption.
struct Row {
    name: String,
    segments: Vec<(RGBColor, f64)>,
    caption: String,
}

impl Row {
    fn bar(name: &str, color: RGBColor, value: f64, caption: String) -> Self {
        Row {
            name: name.to_string(),
            segments: vec![(color, value)],
            caption,
        }
    }

    fn stacked(name: &str, segments: Vec<(RGBColor, f64)>, caption: String) -> Self {
        Row {
            name: name.to_string(),
            segments,
            caption,
        }
    }
}

/// A vertical line across the bars of a panel (a limit): at `x`, dashed or solid, on every row or one.
struct Marker {
    x: f64,
    color: RGBColor,
    dashed: bool,
    row: Option<usize>,
}

impl Marker {
    fn solid(x: f64, color: RGBColor, row: Option<usize>) -> Self {
        Marker {
            x,
            color,
            dashed: false,
            row,
        }
    }

    fn dashed(x: f64, color: RGBColor, row: Option<usize>) -> Self {
        Marker {
            x,
            color,
            dashed: true,
            row,
        }
    }
}

/// Horizontal bars, one row each (first at the top), on an x axis `x_desc` from `x.0` to `x.1`;
/// above each bar its name and caption, as the app's gauges write them.
fn bar_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    (x0, x1): (f64, f64),
    rows: &[Row],
    markers: &[Marker],
) -> DrawResult<DB> {
    let n = rows.len();
    // Row i sits at y = n - 1 - i, so the first row is at the top.
    let y_of = |i: usize| (n - 1 - i) as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 18).into_font().color(&BLACK))
        .margin(12)
        .margin_right(24)
        .x_label_area_size(45)
        .y_label_area_size(8)
        .build_cartesian_2d(x0..x1, -0.5..n as f64 - 0.2)?;
    let x_ticks = ticks(x1 - x0);
    chart
        .configure_mesh()
        .disable_y_mesh()
        .x_label_formatter(&x_ticks)
        .max_light_lines(1)
        .y_labels(0)
        .x_desc(x_desc)
        .label_style(label_style())
        .axis_desc_style(label_style())
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()?;
    let half = 0.17;
    for (i, row) in rows.iter().enumerate() {
        let y = y_of(i);
        // The track the bar fills, as the app's gauges draw it.
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x0, y - half), (x1, y + half)],
            RGBColor(232, 232, 232).filled(),
        )))?;
        let mut left = 0.0f64.max(x0);
        for &(color, v) in &row.segments {
            let right = (left + v.max(0.0)).min(x1);
            if v < 0.0 {
                // A negative value (a tip margin past a tipping line) runs left of 0.
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(v.max(x0), y - half), (0.0, y + half)],
                    color.filled(),
                )))?;
            } else if right > left {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(left, y - half), (right, y + half)],
                    color.filled(),
                )))?;
            }
            left = right;
        }
        chart.draw_series(std::iter::once(Text::new(
            format!("{}: {}", row.name, row.caption),
            (x0, y + half + 0.04),
            label_style().pos(Pos::new(HPos::Left, VPos::Bottom)),
        )))?;
    }
    // Each marker across its row's bar (or every row's), clear of the captions above them.
    for m in markers {
        for i in (0..n).filter(|i| m.row.is_none_or(|r| r == *i)) {
            let pts = [(m.x, y_of(i) - half - 0.06), (m.x, y_of(i) + half + 0.02)];
            let style = m.color.stroke_width(3);
            if m.dashed {
                chart.draw_series(DashedLineSeries::new(pts, 5, 3, style))?;
            } else {
                chart.draw_series(LineSeries::new(pts, style))?;
            }
        }
    }
    Ok(())
}

/// The legend: one entry a line, in a column of its own beside the plot, so it covers no data.
fn legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, keys: &[Key]) -> DrawResult<DB> {
    let step = 28;
    let (x0, mut y) = (8, 24);
    for k in keys {
        let mid = y;
        match k.mark {
            Mark::Line(w) => {
                area.draw(&PathElement::new(
                    vec![(x0, mid), (x0 + 34, mid)],
                    k.color.stroke_width(w),
                ))?;
            }
            Mark::Dashed => {
                for dx in [0, 14, 28] {
                    area.draw(&PathElement::new(
                        vec![(x0 + dx, mid), (x0 + dx + 7, mid)],
                        k.color.stroke_width(2),
                    ))?;
                }
            }
            Mark::Bar => {
                area.draw(&Rectangle::new([(x0, mid - 7), (x0 + 34, mid + 7)], k.color.filled()))?;
            }
        }
        area.draw(&Text::new(
            k.name.clone(),
            (x0 + 44, mid),
            label_style().pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
        y += step;
    }
    Ok(())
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

    #[test]
    fn an_atomic_write_that_fails_leaves_no_file_behind() {
        let dir = std::env::temp_dir().join(format!("hydroplan-figure-unit-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("taken.png")).unwrap();
        // A directory stands where the file would go: the rename fails.
        let err = write_atomically(&dir.join("taken.png"), b"x").unwrap_err();
        assert!(err.to_string().contains("taken.png"), "{err}");
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left, vec![std::ffi::OsString::from("taken.png")]);
        // A good write replaces the file whole.
        write_atomically(&dir.join("ok.svg"), b"old").unwrap();
        write_atomically(&dir.join("ok.svg"), b"new").unwrap();
        assert_eq!(std::fs::read(dir.join("ok.svg")).unwrap(), b"new");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

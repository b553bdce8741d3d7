//! What each plot shows: the title, the curves of the time plots (flows, scaling, velocities)
//! and the four bar panels of the gauges, from a plan's samples.

use hydroplan_core::{Machine, Plan, Sample, Timing};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::PlotKind;
use super::chart::{DrawResult, bar_panel, legend, time_plot};
use super::font::FONT;
use super::series::{Key, Mark, Marker, Row, Series, y_bounds};
use crate::palette;
use crate::units::{lpm, mpa};

const JOINT_NAMES: [&str; 3] = ["swing", "boom", "stick"];
/// Width of the legend column at the right of every figure (pixels).
const LEGEND_WIDTH: u32 = 300;

/// A figure being drawn: the plot, the plan and what the title names.
pub(super) struct Figure<'a> {
    pub(super) plot: PlotKind,
    pub(super) plan: &'a Plan,
    pub(super) machine: &'a Machine,
    pub(super) preset: &'a str,
    pub(super) at: Option<f64>,
    pub(super) busiest: bool,
}

impl Figure<'_> {
    /// Draws the whole figure on `root`: the title, the plot and its legend.
    pub(super) fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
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

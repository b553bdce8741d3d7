//! Drawing with plotters: a time plot of curves, a panel of horizontal bars, and the legend column.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::font::{FONT, label_style};
use super::series::{Key, Mark, Marker, Row, Series, y_bounds};
use crate::palette::Rgb;

/// What drawing on a plotters backend returns.
pub(super) type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A palette colour as plotters'.
fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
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
pub(super) fn time_plot<DB: DrawingBackend>(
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
        let style = rgb(s.color).stroke_width(s.width);
        if s.dashed {
            chart.draw_series(DashedLineSeries::new(s.points.iter().copied(), 8, 6, style))?;
        } else {
            chart.draw_series(LineSeries::new(s.points.iter().copied(), style))?;
        }
    }
    Ok(())
}

/// Horizontal bars, one row each (first at the top), on an x axis `x_desc` from `x.0` to `x.1`;
/// above each bar its name and caption, as the app's gauges write them.
pub(super) fn bar_panel<DB: DrawingBackend>(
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
                    rgb(color).filled(),
                )))?;
            } else if right > left {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(left, y - half), (right, y + half)],
                    rgb(color).filled(),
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
            let style = rgb(m.color).stroke_width(3);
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
pub(super) fn legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, keys: &[Key]) -> DrawResult<DB> {
    let step = 28;
    let (x0, mut y) = (8, 24);
    for k in keys {
        let mid = y;
        match k.mark {
            Mark::Line(w) => {
                area.draw(&PathElement::new(
                    vec![(x0, mid), (x0 + 34, mid)],
                    rgb(k.color).stroke_width(w),
                ))?;
            }
            Mark::Dashed => {
                for dx in [0, 14, 28] {
                    area.draw(&PathElement::new(
                        vec![(x0 + dx, mid), (x0 + dx + 7, mid)],
                        rgb(k.color).stroke_width(2),
                    ))?;
                }
            }
            Mark::Bar => {
                area.draw(&Rectangle::new(
                    [(x0, mid - 7), (x0 + 34, mid + 7)],
                    rgb(k.color).filled(),
                ))?;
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

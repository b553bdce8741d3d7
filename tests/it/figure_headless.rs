//! `hydroplan figure`: each plot drawn to PNG (decodes, the stated size, not blank, its series'
//! colours present) and to SVG (parses, axis labels and a line per series), the errors a user
//! can make named, and the file written whole or not at all. Run as a user runs it.

use std::path::Path;
use std::process::Output;

use hydroplan::figure::SIZE;
use hydroplan::palette::{self, Rgb};

use crate::common::{Scratch, bin, example1, ok, refused};

/// `hydroplan figure example1 --plot PLOT --out OUT EXTRA…`.
fn figure(plot: &str, out: &Path, extra: &[&str]) -> Output {
    bin()
        .arg("figure")
        .arg(example1())
        .args(["--plot", plot, "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// The RGB pixels of a PNG, with its size.
fn decode(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    let px = buf[..info.buffer_size()]
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, px)
}

/// The share of pixels exactly of colour `c`.
fn share(px: &[[u8; 3]], c: Rgb) -> f64 {
    px.iter().filter(|p| **p == [c.0, c.1, c.2]).count() as f64 / px.len() as f64
}

/// Draws `plot` to PNG and checks: the stated size, many colours (text, anti-aliased), and each
/// of `colours` in at least `least` of the pixels.
fn png_check(plot: &str, colours: &[(&str, Rgb)], least: f64) {
    let d = Scratch::new(&format!("figure-png-{plot}"));
    let out = d.join(format!("{plot}.png"));
    let text = ok(&figure(plot, &out, &[]));
    assert!(text.contains(&out.display().to_string()), "{text}");
    let (w, h, px) = decode(&out);
    assert_eq!((w, h), SIZE);
    let mut distinct: Vec<[u8; 3]> = px.clone();
    distinct.sort_unstable();
    distinct.dedup();
    assert!(distinct.len() >= 50, "{plot}: only {} colours", distinct.len());
    let white = share(&px, Rgb(255, 255, 255));
    assert!((0.3..0.98).contains(&white), "{plot}: {white:.3} of the pixels white");
    for (name, c) in colours {
        let s = share(&px, *c);
        assert!(s >= least, "{plot}: {name} in {s:.5} of the pixels, fewer than {least}");
    }
}

const JOINTS: [(&str, Rgb); 3] = [
    ("swing", palette::JOINTS[0]),
    ("boom", palette::JOINTS[1]),
    ("stick", palette::JOINTS[2]),
];

#[test]
fn the_flows_png_shows_every_flow_and_the_pump_flow() {
    let mut c = JOINTS.to_vec();
    c.push(("available", palette::AVAILABLE));
    png_check("flows", &c, 5e-4);
}

#[test]
fn the_scaling_png_shows_k1_k2_k_and_the_tip_margin() {
    png_check(
        "scaling",
        &[
            ("k1", palette::K1),
            ("k2", palette::K2),
            ("k", palette::AVAILABLE),
            ("tip margin", palette::TIP),
        ],
        3e-4,
    );
}

#[test]
fn the_velocities_png_shows_every_joint() {
    png_check("velocities", &JOINTS, 5e-4);
}

#[test]
fn the_gauges_png_shows_the_bars_at_the_busiest_instant() {
    let mut c = JOINTS.to_vec();
    c.extend([
        ("pressure", palette::PRESSURE),
        ("k1", palette::K1),
        ("tip margin", palette::TIP),
    ]);
    png_check("gauges", &c, 1e-3);
}

/// The SVG's elements, the words of its texts, and the strokes of its lines.
struct Svg {
    texts: Vec<String>,
    /// (stroke colour, number of points) of every polyline and line.
    lines: Vec<(String, usize)>,
    /// Fill colours of its rectangles.
    fills: Vec<String>,
    size: (String, String),
}

fn svg(path: &Path) -> Svg {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{} does not parse: {e}", path.display()));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    let mut s = Svg {
        texts: Vec::new(),
        lines: Vec::new(),
        fills: Vec::new(),
        size: (
            root.attribute("width").unwrap_or("").into(),
            root.attribute("height").unwrap_or("").into(),
        ),
    };
    for n in doc.descendants().filter(|n| n.is_element()) {
        match n.tag_name().name() {
            "text" => s.texts.push(n.text().unwrap_or("").trim().to_string()),
            "polyline" => s.lines.push((
                n.attribute("stroke").unwrap_or("").to_uppercase(),
                n.attribute("points").unwrap_or("").split_whitespace().count(),
            )),
            "line" => s.lines.push((n.attribute("stroke").unwrap_or("").to_uppercase(), 2)),
            "rect" => s.fills.push(n.attribute("fill").unwrap_or("").to_uppercase()),
            _ => {}
        }
    }
    s
}

fn hex(c: Rgb) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// Draws `plot` to SVG and checks: it parses, has the figure's size, every one of `labels` is
/// a text of it (or a gauge's name before its value, `name: value`), and each of `series` is
/// drawn as a line of many points in its colour.
fn svg_check(plot: &str, labels: &[&str], series: &[(&str, Rgb)]) -> Svg {
    let d = Scratch::new(&format!("figure-svg-{plot}"));
    let out = d.join(format!("{plot}.svg"));
    ok(&figure(plot, &out, &[]));
    let s = svg(&out);
    assert_eq!(s.size, (SIZE.0.to_string(), SIZE.1.to_string()));
    let title = s.texts.first().cloned().unwrap_or_default();
    assert!(
        title.contains("Example 1") && title.contains("payload"),
        "{plot}: title {title:?}"
    );
    for l in labels {
        assert!(
            s.texts.iter().any(|t| t == l || t.starts_with(&format!("{l}: "))),
            "{plot}: no text {l:?} among {:?}",
            s.texts
        );
    }
    for (name, c) in series {
        let most = s
            .lines
            .iter()
            .filter(|(stroke, _)| *stroke == hex(*c))
            .map(|l| l.1)
            .max()
            .unwrap_or(0);
        assert!(
            most >= 50,
            "{plot}: {name}'s longest line in {} has {most} points",
            hex(*c)
        );
    }
    s
}

#[test]
fn the_flows_svg_parses_with_its_axes_legend_and_a_line_per_series() {
    let mut c = JOINTS.to_vec();
    c.push(("available", palette::AVAILABLE));
    let s = svg_check(
        "flows",
        &[
            "t (s)",
            "flow (L/min)",
            "Q swing",
            "Q boom",
            "Q stick",
            "line 2 = swing + stick",
            "available Q (each pump)",
        ],
        &c,
    );
    // Line 2's sum is dashed: many short strokes of its colour.
    let dashes = s.lines.iter().filter(|l| l.0 == hex(palette::LINE2)).count();
    assert!(dashes >= 20, "line 2 drawn in {dashes} strokes");
}

#[test]
fn the_scaling_svg_parses_with_its_axes_and_a_line_per_factor() {
    let s = svg_check(
        "scaling",
        &["t (s)", "k1 availability", "k2 priority", "k = k1 k2", "tip margin"],
        &[("k1", palette::K1), ("k2", palette::K2), ("k", palette::AVAILABLE)],
    );
    assert!(
        s.texts.iter().any(|t| t.starts_with("λ = 1 / min k = ")),
        "no λ among {:?}",
        s.texts
    );
}

#[test]
fn the_velocities_svg_parses_with_its_axes_and_a_line_per_joint() {
    svg_check(
        "velocities",
        &["t (s)", "joint velocity (deg/s)", "swing", "boom", "stick"],
        &JOINTS,
    );
}

#[test]
fn the_gauges_svg_parses_with_a_bar_per_gauge() {
    let s = svg_check(
        "gauges",
        &[
            "Pump flow",
            "flow (L/min)",
            "Pump pressure",
            "pressure (MPa)",
            "Spool displacement",
            "k1 availability",
            "tip margin",
        ],
        &[],
    );
    for c in palette::JOINTS
        .into_iter()
        .chain([palette::PRESSURE, palette::K1, palette::K2, palette::TIP])
    {
        assert!(s.fills.contains(&hex(c)), "no bar in {}", hex(c));
    }
    assert!(
        s.texts.first().is_some_and(|t| t.contains("busiest instant")),
        "{:?}",
        s.texts.first()
    );
}

/// The plan's samples as `plan --csv` writes them.
fn csv_rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

/// The value a gauge writes after `name: `.
fn gauge(s: &Svg, name: &str) -> String {
    let prefix = format!("{name}: ");
    let Some(t) = s.texts.iter().find(|t| t.starts_with(&prefix)) else {
        panic!("no gauge {name:?} among {:?}", s.texts)
    };
    t[prefix.len()..].to_string()
}

#[test]
fn the_gauges_at_a_given_instant_show_the_plans_sample_there_and_the_cursor_stands_there() {
    let d = Scratch::new("figure-at");
    let (out, csv) = (d.join("g.svg"), d.join("plan.csv"));
    let at = 1.5;
    let text = ok(&figure(
        "gauges",
        &out,
        &["--at", &at.to_string(), "--csv", csv.to_str().unwrap()],
    ));
    assert!(text.contains("t = 1.500 s"), "{text}");
    let s = svg(&out);
    assert!(
        s.texts[0].contains("t = 1.50 s") && !s.texts[0].contains("busiest"),
        "{:?}",
        s.texts[0]
    );
    // The sample at or just before --at, as the app's gauges take it: spools (CSV columns
    // 22–24), P1 and P2 (20, 21), the tip margin (28).
    let rows = csv_rows(&csv);
    let row = rows.iter().rev().find(|r| r[0] <= at).unwrap();
    for (j, name) in ["swing", "boom", "stick"].iter().enumerate() {
        assert_eq!(gauge(&s, name), format!("{:.2}", row[22 + j]), "{name}'s spool");
    }
    assert_eq!(gauge(&s, "P1 (pump 1)"), format!("{:.1} MPa", row[20]));
    assert_eq!(gauge(&s, "P2 (pump 2)"), format!("{:.1} MPa", row[21]));
    assert_eq!(gauge(&s, "tip margin"), format!("{:.2}", row[28]));
    let out = d.join("f.svg");
    ok(&figure("flows", &out, &["--at", "1.5"]));
    let s = svg(&out);
    assert!(s.texts.iter().any(|t| t == "t = 1.50 s"), "{:?}", s.texts);
    assert!(s.lines.iter().any(|l| l.0 == hex(palette::CURSOR)));
}

#[test]
fn the_gauges_default_to_the_instant_demanding_the_most_of_one_pump() {
    let d = Scratch::new("figure-busiest");
    let (out, csv) = (d.join("g.svg"), d.join("plan.csv"));
    let text = ok(&figure("gauges", &out, &["--csv", csv.to_str().unwrap()]));
    assert!(text.contains("busiest instant"), "{text}");
    let t: f64 = text
        .split("t = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no instant in {text:?}"));
    // Pump 1 feeds the boom, pump 2 swing + stick (CSV columns 16–18, L/min).
    let need = |r: &Vec<f64>| r[17].max(r[16] + r[18]);
    let rows = csv_rows(&csv);
    let most = rows.iter().map(need).fold(f64::NEG_INFINITY, f64::max);
    let row = rows.iter().find(|r| (r[0] - t).abs() < 5e-4).unwrap();
    assert!(
        need(row) >= most - 1e-3 * most.abs(),
        "{} L/min at {t} s, {most} at most",
        need(row)
    );
}

#[test]
fn plan_flags_reach_the_figure() {
    let d = Scratch::new("figure-flags");
    let out = d.join("v.svg");
    ok(&figure(
        "velocities",
        &out,
        &["--payload", "2500", "--timing", "constant"],
    ));
    let s = svg(&out);
    assert!(
        s.texts[0].contains("payload 2500 kg") && s.texts[0].contains("constant timing"),
        "{:?}",
        s.texts[0]
    );
    // The constant scaling is the motion shown: no second, dashed timing.
    assert!(!s.texts.iter().any(|t| t.contains("constant λ")), "{:?}", s.texts);
}

#[test]
fn an_unknown_plot_is_refused_naming_it_and_the_plots() {
    let d = Scratch::new("figure-bad-plot");
    let out = d.join("x.png");
    let e = refused(&figure("pressure", &out, &[]));
    assert!(
        e.contains("pressure") && e.contains("flows") && e.contains("gauges"),
        "{e}"
    );
    assert!(!out.exists());
}

#[test]
fn an_unknown_extension_is_refused_naming_it() {
    let d = Scratch::new("figure-bad-ext");
    for (name, ext) in [("x.jpg", ".jpg"), ("x", "none")] {
        let out = d.join(name);
        let e = refused(&figure("flows", &out, &[]));
        assert!(e.contains(ext) && e.contains(".png") && e.contains(".svg"), "{e}");
        assert!(!out.exists());
    }
}

#[test]
fn an_instant_outside_the_plan_is_refused_and_the_old_file_kept() {
    let d = Scratch::new("figure-bad-at");
    let out = d.join("g.png");
    std::fs::write(&out, b"the old figure").unwrap();
    for at in ["999", "-0.5", "NaN"] {
        let e = refused(&figure("gauges", &out, &["--at", at]));
        assert!(
            e.contains(&format!("--at {at}")) && e.contains("outside the plan"),
            "{e}"
        );
    }
    assert_eq!(std::fs::read(&out).unwrap(), b"the old figure");
    let names: Vec<_> = std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, vec![std::ffi::OsString::from("g.png")]);
}

#[test]
fn a_figure_that_cannot_be_written_leaves_no_part_of_a_file() {
    let d = Scratch::new("figure-unwritable");
    // A folder stands where the file would go: the rename over it fails.
    let out = d.join("taken.svg");
    std::fs::create_dir(&out).unwrap();
    let e = refused(&figure("flows", &out, &[]));
    // Named once, with the file system's reason once.
    assert!(e.contains("taken.svg") && e.matches("os error").count() == 1, "{e}");
    let names: Vec<_> = std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, vec![std::ffi::OsString::from("taken.svg")]);
    // A folder that does not exist.
    let out = d.join("missing/f.png");
    let e = refused(&figure("flows", &out, &[]));
    assert!(e.contains("missing/f.png"), "{e}");
}

#[test]
fn a_preset_named_with_xml_characters_still_gives_an_svg_that_parses() {
    let d = Scratch::new("figure-xml-name");
    let text = std::fs::read_to_string(example1()).unwrap();
    let renamed: String = text
        .lines()
        .map(|l| {
            if l.starts_with("name = ") {
                r#"name = "Cell <A> & \"B\"""#.to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let file = d.join("named.toml");
    std::fs::write(&file, renamed).unwrap();
    let out = d.join("f.svg");
    let run = bin()
        .arg("figure")
        .arg(&file)
        .args(["--plot", "flows", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    ok(&run);
    let s = svg(&out);
    assert!(s.texts[0].contains(r#"Cell <A> & "B""#), "{:?}", s.texts[0]);
}

//! The headless command line: `hydroplan plan` and `hydroplan study`, their exports and their
//! errors, run as a user runs them (the real binary).

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{self, Scratch, bin, example1, ok, preset, refused};

const COLUMNS: &str = "t_s,swing_deg,boom_deg,stick_deg,swing_vel_deg_s,boom_vel_deg_s,stick_vel_deg_s,swing_acc_deg_s2,boom_acc_deg_s2,stick_acc_deg_s2,swing_torque_nm,boom_torque_nm,stick_torque_nm,x_m,y_m,z_m,q_swing_lpm,q_boom_lpm,q_stick_lpm,q_pump_lpm,p1_mpa,p2_mpa,spool_swing,spool_boom,spool_stick,k1,k2,k,tip_margin,clearance_m,x_vel_m_s,y_vel_m_s,z_vel_m_s,swing_voltage_v,boom_voltage_v,stick_voltage_v,swing_out_mpa,boom_out_mpa,stick_out_mpa,makeup_lpm";

#[test]
fn plan_prints_a_summary_and_writes_csv_and_json_that_agree() {
    let scratch = Scratch::new("cli");
    let (csv, json) = (scratch.join("ex1.csv"), scratch.join("ex1.json"));
    let out = bin()
        .args(["plan"])
        .arg(example1())
        .arg("--csv")
        .arg(&csv)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let text = ok(&out);
    let csv_text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = csv_text.lines();
    let header = lines.next().unwrap();
    assert_eq!(header, COLUMNS);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() >= 500);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let motion = v["motion_time_s"].as_f64().unwrap();
    // t = 0 first, T last, every knot time present, k = 1 (feasible) everywhere.
    assert_eq!(rows[0][0], 0.0);
    assert!((rows.last().unwrap()[0] - motion).abs() < 1e-6);
    for kt in v["knot_times_s"].as_array().unwrap() {
        let kt = kt.as_f64().unwrap();
        assert!(
            rows.iter().any(|r| (r[0] - kt).abs() < 1e-6),
            "no row at knot time {kt}"
        );
    }
    assert!(rows.iter().all(|r| r[27] >= 1.0 - 1e-6));
    // The grapple's velocity columns (30–32) integrate to its position columns (13–15): between
    // neighbouring samples the mean velocity is the difference quotient of the position.
    for w in rows.windows(2) {
        let dt = w[1][0] - w[0][0];
        for i in 0..3 {
            let quotient = (w[1][13 + i] - w[0][13 + i]) / dt;
            let mean = 0.5 * (w[0][30 + i] + w[1][30 + i]);
            assert!(
                (quotient - mean).abs() < 1e-2 * (1.0 + mean.abs()),
                "t = {}: axis {i}: Δp/Δt = {quotient} m/s, mean velocity {mean} m/s",
                w[0][0]
            );
        }
    }
    // The valves' input voltages (columns 33–35) are finite and are the first-order model's
    // u = (x_s + τ ẋ_s) / K of the spool columns (22–24), signed with the joint velocity (4–6),
    // ẋ_s the central difference over the neighbouring rows: x_s / K where a spool stands still.
    let input = hydroplan_core::Machine::parse(&hydroplan_core::MachineSources::bundled())
        .unwrap()
        .hydraulics
        .valve_input;
    assert!(rows.iter().all(|r| r[33..36].iter().all(|u| u.is_finite())));
    let mut checked = 0;
    for w in rows.windows(3) {
        for j in 0..3 {
            if w.iter().any(|r| r[4 + j].abs() < 1e-6) {
                continue;
            }
            let x: Vec<f64> = w.iter().map(|r| r[4 + j].signum() * r[22 + j]).collect();
            let rate = (x[2] - x[0]) / (w[2][0] - w[0][0]);
            let want = (x[1] + input.time_constant_s * rate) / input.gain_per_volt;
            assert!(
                (w[1][33 + j] - want).abs() < 1e-5 * (1.0 + want.abs()),
                "t = {}: joint {j}: {} V, want {want} V",
                w[1][0],
                w[1][33 + j]
            );
            checked += 1;
        }
    }
    assert!(checked > rows.len(), "only {checked} voltages checked");
    for key in [
        "start_time_s",
        "v0_lower_bound_s",
        "intervals_s",
        "payload_kg",
        "knots_xyz_m",
        "knots_joint_deg",
        "runs",
        "lambda_method",
        "planning_ms",
        "samples",
        "one_shot_start_time_s",
        "pump_power_kw",
    ] {
        assert!(!v[key].is_null(), "JSON lacks {key}");
    }
    // The exact converter's first vertex is never slower than the thesis's one-shot one.
    assert!(v["start_time_s"].as_f64().unwrap() <= v["one_shot_start_time_s"].as_f64().unwrap());
    assert!(v["pump_power_kw"].as_f64().unwrap() > 0.0);
    // The intervals are the best spline's at its constant scaling; the optimal timing of that
    // spline is never slower.
    let sum: f64 = v["intervals_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h.as_f64().unwrap())
        .sum();
    let constant = v["constant_scaling_time_s"].as_f64().unwrap();
    assert!((sum - constant).abs() < 1e-9);
    assert!(
        motion <= constant + 1e-9,
        "optimal {motion} slower than constant {constant}"
    );
    assert_eq!(v["timing"], "optimal");
    // JSON samples are the CSV columns by name.
    let k_col = v["samples"]["k"].as_array().unwrap();
    assert_eq!(k_col.len(), rows.len());
    assert_eq!(v["samples"]["t_s"].as_array().unwrap().len(), rows.len());
    let runs = v["runs"].as_array().unwrap();
    assert!(runs.len() >= 2);
    // The summary prints the JSON's figures, rounded as it prints them (3 decimals in s, none in
    // ms, 1 in kJ and g): the same plan, not another run's.
    let num = |x: &serde_json::Value| x.as_f64().unwrap();
    let close = |printed: f64, exact: f64, half_unit: f64, what: &str| {
        assert!(
            (printed - exact).abs() <= half_unit + 1e-12,
            "{what}: printed {printed}, exported {exact}\n{text}"
        );
    };
    let line = figures(&text, "motion time:");
    close(line[0], motion, 5e-4, "motion time");
    close(line[1], constant, 5e-4, "constant scaling");
    assert_eq!(line[2], num(&v["grid"]), "grid\n{text}");
    let line = figures(&text, "first feasible vertex:");
    close(line[0], num(&v["start_time_s"]), 5e-4, "first vertex");
    close(line[1], num(&v["lambda_v0"]), 5e-4, "λ");
    let mut evaluations = 0.0;
    for (i, r) in runs.iter().enumerate() {
        let line = figures(&text, &format!("run {}:", i + 1));
        close(line[0], num(&r["start_time_s"]), 5e-4, "run start");
        close(line[1], num(&r["final_time_s"]), 5e-4, "run final");
        assert_eq!(line[2], num(&r["evaluations"]), "run {}\n{text}", i + 1);
        evaluations += line[2];
    }
    let line = figures(&text, "planning time:");
    close(line[0], num(&v["planning_ms"]), 0.5, "planning time");
    assert_eq!(line[1], evaluations, "evaluations of all runs\n{text}");
    let line = figures(&text, "pump energy:");
    close(line[0], num(&v["energy_kj"]), 0.05, "pump energy");
    close(line[1], num(&v["fuel_g"]), 0.05, "fuel");
    let line = figures(&text, &format!("wrote {}", csv.display()));
    assert_eq!(line, [rows.len() as f64], "{text}");
}

/// The numbers on the line of `text` that starts (after its indent) with `label`, in order: each
/// word after the label that parses as a number once its punctuation is trimmed.
fn figures(text: &str, label: &str) -> Vec<f64> {
    let line = text
        .lines()
        .map(str::trim_start)
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no line '{label}' in:\n{text}"));
    line[label.len()..]
        .split_whitespace()
        .filter_map(|w| w.trim_matches(|c: char| "(),;:=%".contains(c)).parse().ok())
        .collect()
}

#[test]
fn one_shot_lambda_and_knot_resampling_options_work() {
    let scratch = Scratch::new("cli");
    let json = scratch.join("one-shot.json");
    let out = bin()
        .args(["plan"])
        .arg(example1())
        .args(["--one-shot-lambda", "--knots", "4", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    let text = ok(&out);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // Four knots planned, the first vertex scaled by the thesis's one-shot λ, and the summary says
    // so in figures.
    assert_eq!(v["knots_joint_deg"].as_array().unwrap().len(), 4);
    assert_eq!(v["lambda_method"], "one-shot");
    let (start, one_shot) = (
        v["start_time_s"].as_f64().unwrap(),
        v["one_shot_start_time_s"].as_f64().unwrap(),
    );
    assert_eq!(start, one_shot);
    let head = text.lines().find(|l| l.contains("knots, payload")).unwrap_or_default();
    assert_eq!(figures(head, ""), [4.0, 0.0], "knots and payload: {text}");
    let vertex = figures(&text, "first feasible vertex:");
    assert!((vertex[0] - start).abs() <= 5e-4 + 1e-12, "{text}");
}

#[test]
fn study_knots_gives_rows_3_5_7_9_and_csv() {
    let scratch = Scratch::new("cli");
    let csv = scratch.join("knots.csv");
    let out = bin()
        .args(["study", "knots"])
        .arg(example1())
        .args(["--counts", "4,6,8,10"])
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let firsts: Vec<&str> = text.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(firsts, ["3", "5", "7", "9"]);
    for l in text.lines().skip(1) {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        // run 1 final ≤ run 1 start, run 2 starts where run 1 ended, run 2 final ≤ its start
        assert!(
            v[2] <= v[1] + 1e-9 && (v[3] - v[2]).abs() < 1e-9 && v[4] <= v[3] + 1e-9,
            "{l}"
        );
    }
}

#[test]
fn study_payload_is_slower_with_more_payload() {
    let out = bin().args(["study", "payload"]).arg(example1()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let finals: Vec<f64> = text
        .lines()
        .skip(1)
        .filter(|l| l.contains('|'))
        .map(|l| l.split('|').nth(4).unwrap().trim().parse().unwrap())
        .collect();
    assert_eq!(finals.len(), 3, "{text}");
    assert!(finals[0] < finals[1] && finals[1] < finals[2], "{finals:?}");
}

#[test]
fn study_payload_from_the_optimum_restarts_each_payload_at_its_converted_what_if() {
    let scratch = Scratch::new("cli");
    let run = |from_optimum: bool| -> serde_json::Value {
        let json = scratch.join(format!("payload-{from_optimum}.json"));
        let mut c = bin();
        c.args(["study", "payload"]).arg(example1()).arg("--json").arg(&json);
        if from_optimum {
            c.arg("--from-optimum");
        }
        let out = c.output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
    };
    let (plain, from) = (run(false), run(true));
    for (v, what_if) in [(&plain, false), (&from, true)] {
        let rows = v["rows"].as_array().unwrap();
        let kg: Vec<f64> = rows.iter().map(|r| r["payload_kg"].as_f64().unwrap()).collect();
        assert_eq!(kg, [0.0, 500.0, 5000.0]);
        for r in rows {
            for key in ["start_time_s", "final_time_s", "evaluations"] {
                assert!(r[key].is_number(), "row lacks {key}: {r}");
            }
            assert_eq!(r.get("what_if_time_s").is_some(), what_if, "{r}");
            let (start, end) = (r["start_time_s"].as_f64().unwrap(), r["final_time_s"].as_f64().unwrap());
            assert!(end <= start + 1e-9, "{r}");
        }
    }
    // Above 0 kg the search starts at the converted 0 kg optimum: its what-if time.
    for r in &from["rows"].as_array().unwrap()[1..] {
        let (start, what_if) = (
            r["start_time_s"].as_f64().unwrap(),
            r["what_if_time_s"].as_f64().unwrap(),
        );
        assert!((start - what_if).abs() < 1e-6 * what_if, "{r}");
    }
}

#[test]
fn study_path_error_gives_one_row_per_count_in_order() {
    let scratch = Scratch::new("cli");
    let (json, csv) = (scratch.join("path-error.json"), scratch.join("path-error.csv"));
    let out = bin()
        .args(["study", "path-error"])
        .arg(preset("example2_straight_line.toml"))
        .args(["--counts", "8,2,4"])
        .arg("--json")
        .arg(&json)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let knots: Vec<u64> = rows.iter().map(|r| r["knots"].as_u64().unwrap()).collect();
    assert_eq!(knots, [8, 2, 4]);
    for r in rows {
        let (max, mean, time) = (
            r["max_error_m"].as_f64().unwrap(),
            r["mean_error_m"].as_f64().unwrap(),
            r["motion_time_s"].as_f64().unwrap(),
        );
        assert!(mean >= 0.0 && mean <= max && time > 0.0, "{r}");
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(
        text.lines().next(),
        Some("knots,max_error_m,mean_error_m,motion_time_s")
    );
    assert_eq!(text.lines().count(), 4);
}

fn fails_with(args: &[&str], needle: &str) {
    let out = bin().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{args:?} should fail");
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.trim().lines().count(), 1, "one line expected: {err}");
    assert!(err.contains(needle), "{args:?}: '{err}' lacks '{needle}'");
}

/// The payload and cross-over studies set each row's payload and plan the preset's own knots:
/// the knot study's flags are refused naming them, not ignored.
#[test]
fn studies_refuse_the_flags_they_would_ignore() {
    let e1 = example1();
    let e1 = e1.to_str().unwrap();
    fails_with(&["study", "payload", e1, "--payload", "500"], "--payload");
    fails_with(&["study", "crossover", e1, "--payload", "500"], "--payload");
    fails_with(&["study", "crossover", e1, "--counts", "4,6"], "--counts");
    fails_with(&["study", "payload", e1, "--counts", "4"], "--counts");
}

/// `study crossover --json` writes the rows the table and the CSV print.
#[test]
fn study_crossover_writes_json_rows_that_agree_with_its_csv() {
    let scratch = Scratch::new("cli-crossover");
    let (csv, json) = (scratch.join("crossover.csv"), scratch.join("crossover.json"));
    let out = bin()
        .args(["study", "crossover"])
        .arg(example1())
        .arg("--csv")
        .arg(&csv)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    ok(&out);
    let rows: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = rows["rows"].as_array().expect("rows");
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 3);
    assert_eq!(lines.len(), rows.len());
    for (row, line) in rows.iter().zip(lines) {
        let csv: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        // The CSV prints the payload as given and the times to 1e-6 s.
        assert_eq!(row["payload_kg"].as_f64(), Some(csv[0]));
        for (key, v) in [("without_s", csv[1]), ("with_s", csv[2])] {
            let j = row[key].as_f64().unwrap_or_else(|| panic!("{key} in {row}"));
            assert!((j - v).abs() <= 5e-7, "{key}: JSON {j} against CSV {v}");
        }
    }
}

#[test]
fn bad_input_gives_one_clear_line_and_exit_code_1() {
    let scratch = Scratch::new("cli");
    fails_with(&["plan", "/nonexistent/preset.toml"], "No such file");
    let unknown = scratch.join("unknown.toml");
    std::fs::write(&unknown, "payload = 3\nknots_xyz_m = [[4, 0, 0], [5, 0, 0]]\n").unwrap();
    fails_with(&["plan", unknown.to_str().unwrap()], "1:1: unknown field `payload`");
    let far = scratch.join("far.toml");
    std::fs::write(&far, "knots_xyz_m = [[4, 0, -1], [25, 0, 0]]\n").unwrap();
    fails_with(&["plan", far.to_str().unwrap()], "knot 1");
    let p = example1();
    let p = p.to_str().unwrap();
    fails_with(&["plan", p, "--payload", "-5"], "negative");
    fails_with(&["plan", p, "--payload", "30000"], "payload too heavy");
    fails_with(&["plan", p, "--payload", "nan"], "not a finite number");
    fails_with(&["plan", p, "--knots", "1"], "at least 2 knots");
}

#[test]
fn bad_app_options_are_refused_before_a_window_opens() {
    for (args, needle) in [
        (vec!["--levers", "2,0,0"], "--levers needs three numbers from -1 to 1"),
        (vec!["--levers", "0.5,0"], "--levers needs three numbers from -1 to 1"),
        (
            vec!["--levers", "-1.5,0,0"],
            "--levers needs three numbers from -1 to 1",
        ),
        (vec!["--mode", "fly"], "invalid value 'fly'"),
    ] {
        // Without the app the window options parse (clap's `--mode` check still runs) and the
        // run is refused for the missing feature instead.
        let needle = if cfg!(feature = "gui") || args[0] == "--mode" {
            needle
        } else {
            "needs the `gui` feature"
        };
        let out = bin().args(&args).output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(if args[0] == "--mode" { 2 } else { 1 }),
            "{args:?}"
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

/// The binary placed alone into an empty folder: no source tree, no assets beside it.
fn lone_binary(name: &str) -> (common::Scratch, PathBuf) {
    let dir = common::Scratch::new(&format!("lone-{name}"));
    let exe = dir.lone_binary();
    (dir, exe)
}

#[test]
fn a_binary_copied_to_an_empty_folder_plans_a_bundled_preset_by_name() {
    let (dir, exe) = lone_binary("plan");
    let run = |args: &[&str]| {
        Command::new(&exe)
            .current_dir(&dir)
            .args(args)
            .env("HYDROPLAN_STATE_DIR", dir.join("state"))
            .output()
            .unwrap()
    };
    let out = run(&["presets"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let list = String::from_utf8(out.stdout).unwrap();
    for name in ["example1_pick_and_place", "example1_4_knots", "example2_straight_line"] {
        assert!(
            list.lines().any(|l| l.starts_with(name)),
            "`presets` lacks {name}:\n{list}"
        );
    }
    let out = run(&["plan", "example1_pick_and_place", "--csv", "ex1.csv"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    // The same plan as from the source tree.
    let reference = bin().args(["plan"]).arg(example1()).output().unwrap();
    let line = |t: &str| t.lines().find(|l| l.contains("motion time")).map(str::to_string);
    assert_eq!(
        line(&text),
        line(&String::from_utf8(reference.stdout).unwrap()),
        "{text}"
    );
    assert!(std::fs::read_to_string(dir.join("ex1.csv")).unwrap().lines().count() > 500);
    // An unknown name lists what there is.
    let out = run(&["plan", "example9"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("example9") && err.contains("example1_pick_and_place"),
        "{err}"
    );
}

#[test]
fn machine_and_presets_folders_override_the_bundled_ones() {
    let (dir, exe) = lone_binary("override");
    // A machine folder that is a copy of the bundled one, and one with a broken hydraulics file.
    let good = dir.join("machine");
    std::fs::create_dir_all(&good).unwrap();
    for f in std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/cat215b")).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, good.join(f.file_name().unwrap())).unwrap();
    }
    let bad = dir.join("bad_machine");
    std::fs::create_dir_all(&bad).unwrap();
    for f in std::fs::read_dir(&good).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, bad.join(f.file_name().unwrap())).unwrap();
    }
    std::fs::write(bad.join("hydraulics.toml"), "this is = = not toml").unwrap();
    let presets = dir.join("presets");
    std::fs::create_dir_all(&presets).unwrap();
    std::fs::write(
        presets.join("short_swing.toml"),
        "name = \"a short swing\"\nknots_joint_deg = [[0, -10, -100], [30, -5, -90]]\n",
    )
    .unwrap();
    let run = |args: &[&str]| Command::new(&exe).current_dir(&dir).args(args).output().unwrap();
    let out = run(&["plan", "short_swing", "--presets", "presets", "--machine", "machine"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8(out.stdout).unwrap().contains("a short swing"));
    let out = run(&["presets", "--presets", "presets"]);
    assert!(
        String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .any(|l| l.starts_with("short_swing"))
    );
    let out = run(&["plan", "example1_pick_and_place", "--machine", "bad_machine"]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("bad_machine") && err.contains("hydraulics.toml"), "{err}");
}

#[test]
fn check_reports_a_clean_work_cell_and_names_a_box_across_the_path() {
    let scratch = Scratch::new("cli");
    let out = bin().args(["check", "truck_loading"]).output().unwrap();
    let text = ok(&out);
    // "no collision: least clearance D m over N samples": a positive clearance over the samples.
    let clear = figures(&text, "no collision: least clearance");
    assert!(clear.len() == 2 && clear[0] > 0.0 && clear[1] >= 2.0, "{text}");
    assert!(text.lines().any(|l| l.trim() == "clean"), "{text}");
    // Example 1 with a crate where its knot 4 is.
    let ex1 = std::fs::read_to_string(example1()).unwrap();
    let boxed = scratch.join("boxed.toml");
    std::fs::write(&boxed, format!("{ex1}\nobstacles = [{{ name = \"crate\", box = {{ center_m = [4.012367, 4.595066, -0.622189], size_m = [1.0, 1.0, 1.0], yaw_deg = 0.0 }} }}]\n")).unwrap();
    let out = bin().arg("check").arg(&boxed).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stdout));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("collision") && text.contains("crate"), "{text}");
}

#[test]
fn verbose_is_accepted_on_either_side_of_the_command_and_keeps_stdout_the_summary() {
    // The summary without -v; its planning time is a wall-clock figure, the one line that may
    // differ between runs.
    let summary = |before: &[&str], after: &[&str]| {
        let out = bin()
            .args(before)
            .arg("plan")
            .arg(preset("example2_straight_line.toml"))
            .args(["--timing", "constant"])
            .args(after)
            .output()
            .unwrap();
        let text = ok(&out);
        let kept: Vec<String> = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("planning time:"))
            .map(str::to_string)
            .collect();
        (kept, String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (quiet, quiet_err) = summary(&[], &[]);
    assert!(quiet.iter().any(|l| l.contains("motion time:")), "{quiet:?}");
    // An event line: its level first, after any colour codes (ESC [ … m).
    let level = |l: &str| -> Option<&'static str> {
        let mut l = l.trim_start();
        while let Some(rest) = l.strip_prefix("\u{1b}[") {
            l = rest.split_once('m').map_or("", |(_, after)| after);
        }
        ["ERROR", "WARN", "INFO", "DEBUG", "TRACE"]
            .into_iter()
            .find(|level| l.trim_start().starts_with(level))
    };
    let is_event = |l: &str| level(l).is_some();
    assert!(quiet_err.lines().all(is_event), "stderr without -v: {quiet_err}");
    for (before, after) in [(&["-v"][..], &[][..]), (&[][..], &["-vv"][..])] {
        let (text, err) = summary(before, after);
        // stdout is the summary, word for word; stderr holds the planner's events and nothing else.
        assert_eq!(text, quiet, "{before:?} {after:?}");
        assert!(
            err.lines().filter(|l| !l.trim().is_empty()).all(is_event),
            "{before:?} {after:?}: stderr holds more than events:\n{err}"
        );
        // -vv shows the planner's debug events there; without -v none are shown.
        if after == ["-vv"] {
            assert!(
                err.lines().any(|l| level(l) == Some("DEBUG")),
                "-vv shows no debug event:\n{err}"
            );
        }
    }
    assert!(quiet_err.lines().all(|l| level(l) != Some("DEBUG")), "{quiet_err}");
}

#[test]
fn plan_with_a_knot_tolerance_moves_a_blocked_path_out_of_the_way() {
    let scratch = Scratch::new("cli");
    // Example 1 with a 0.4 m crate where its grapple hangs at knot 4 (1.15 m below the tip along
    // the stick's z).
    let m = hydroplan_core::Machine::bundled().unwrap();
    let ex1 = std::fs::read_to_string(example1()).unwrap();
    let p = hydroplan_core::Preset::load(&example1()).unwrap();
    let req = hydroplan_core::PlanRequest {
        knots: p.knots.clone(),
        ..hydroplan_core::PlanRequest::default()
    };
    let q = hydroplan_core::validate(&m, &req).unwrap().joints[4];
    let c = m.chain.world_from_moving(&q)[2] * nalgebra::Point3::new(m.kinematics.a3, 0.0, -1.15);
    let blocked = scratch.join("blocked.toml");
    std::fs::write(
        &blocked,
        format!(
            "{ex1}\nobstacles = [{{ name = \"crate\", box = {{ center_m = [{}, {}, {}], size_m = [0.4, 0.4, 0.4], yaw_deg = 20.0 }} }}]\n",
            c.x, c.y, c.z
        ),
    )
    .unwrap();
    let b = blocked.to_str().unwrap();
    fails_with(&["plan", b], "crate");
    fails_with(&["plan", b], "knot 4");
    let json = scratch.join("freed.json");
    let out = bin()
        .args(["plan", b, "--knot-tolerance", "1.0", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let least = v["samples"]["clearance_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(least >= 0.2, "least clearance {least} m");
    let xyz = |key: &str| -> Vec<Vec<f64>> {
        v[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|k| k.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect())
            .collect()
    };
    let (moved, taught) = (xyz("knots_xyz_m"), xyz("taught_knots_xyz_m"));
    let n = moved.len();
    for (k, (a, t)) in moved.iter().zip(&taught).enumerate() {
        let d = a.iter().zip(t).map(|(a, t)| (a - t).powi(2)).sum::<f64>().sqrt();
        let tol = if k == 0 || k + 1 == n { 0.0 } else { 1.0 };
        assert!(d <= tol + 1e-6, "knot {k} moved {d} m");
    }
}

#[test]
fn route_writes_plan_json_with_the_route_keys_and_csv_with_plan_columns() {
    let scratch = Scratch::new("cli");
    let (csv, json) = (scratch.join("walled.csv"), scratch.join("walled.json"));
    let out = bin()
        .args(["route", "walled_cell", "--resolution", "20", "--time-budget", "2"])
        .arg("--csv")
        .arg(&csv)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("taught path:             infeasible"), "{text}");
    // The plan's columns, in their order; columns added later come after them.
    let header = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert_eq!(header, COLUMNS);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for key in [
        "motion_time_s",
        "knots_xyz_m",
        "intervals_s",
        "knot_times_s",
        "samples",
        "route_knots_xyz_m",
        "taught_time_s",
        "lower_bound_s",
        "candidates_planned",
        "proved_best_on_roadmap",
        "search_time_s",
    ] {
        assert!(v.get(key).is_some(), "the route JSON lacks '{key}'");
    }
    assert!(v["taught_time_s"].is_null());
    assert!(v["proved_best_on_roadmap"].is_boolean());
    assert!(v["candidates_planned"].as_u64().unwrap() >= 1);
    assert!(v["lower_bound_s"].as_f64().unwrap() <= v["motion_time_s"].as_f64().unwrap() + 0.5);
    // Every key of plan's JSON is there too, `flight` with every key of a flown plan's.
    let plan_json = scratch.join("walled_plan.json");
    let _ = bin()
        .args(["plan", "example1_pick_and_place", "--fly", "--json"])
        .arg(&plan_json)
        .output()
        .unwrap();
    let p: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan_json).unwrap()).unwrap();
    for key in p.as_object().unwrap().keys() {
        assert!(v.get(key).is_some(), "the route JSON lacks plan's '{key}'");
    }
    let flight = &v["flight"];
    let keys = |x: &serde_json::Value| x.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
    assert_eq!(keys(flight), keys(&p["flight"]));
    // The flight is the winner's, after the polish: its motion time is the route plan's.
    let motion = v["motion_time_s"].as_f64().unwrap();
    assert!(
        (flight["motion_time_s"].as_f64().unwrap() - motion).abs() < 1e-12,
        "{flight}"
    );
    assert_eq!(flight["feedback"], "track");
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("flown (track):"))
        .unwrap_or_else(|| panic!("no flight line in {text}"));
    let contour = format!("{:.0} mm", flight["max_contour_mm"].as_f64().unwrap());
    assert!(line.contains(&contour), "{line} lacks {contour}");
    match flight["arrival_time_s"].as_f64() {
        Some(t) if flight["settled_at_s"].is_number() => assert!(line.contains(&format!("({t:.2} s)")), "{line}"),
        _ => assert!(line.contains("--reserve"), "{line}"),
    }
}

#[test]
fn route_to_an_unreachable_goal_or_into_a_box_is_one_line_and_exit_code_1() {
    fails_with(
        &["route", "walled_cell", "--from", "5.8,0,-0.8", "--to", "30,0,0"],
        "unreachable",
    );
    fails_with(
        &[
            "route",
            "walled_cell",
            "--from",
            "5.8,0,-0.8",
            "--to",
            "3.536,3.536,-0.75",
        ],
        "no route: the goal pose itself is blocked",
    );
}

#[test]
fn plan_json_has_the_pump_energy_and_study_energy_rows_have_their_keys() {
    let scratch = Scratch::new("cli");
    let json = scratch.join("ex1_energy.json");
    let out = bin()
        .args(["plan"])
        .arg(example1())
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let (energy, fuel) = (v["energy_kj"].as_f64().unwrap(), v["fuel_g"].as_f64().unwrap());
    // energy_kj is the trapezoid of (P1 + P2) Q over the exported samples (MPa, L/min).
    let col = |name: &str| -> Vec<f64> {
        v["samples"][name]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (t, p1, p2, q) = (col("t_s"), col("p1_mpa"), col("p2_mpa"), col("q_pump_lpm"));
    let power_kw: Vec<f64> = (0..t.len()).map(|i| (p1[i] + p2[i]) * q[i] / 60.0).collect();
    let hand: f64 = (1..t.len())
        .map(|i| 0.5 * (t[i] - t[i - 1]) * (power_kw[i] + power_kw[i - 1]))
        .sum();
    assert!((energy - hand).abs() <= 1e-6 * hand, "{energy} kJ against {hand} kJ");
    assert!(fuel > 0.0 && fuel.is_finite(), "{fuel}");

    let study = scratch.join("ex1_energy_study.json");
    let out = bin()
        .args(["study", "energy"])
        .arg(example1())
        .args(["--stretch", "1,1.25"])
        .arg("--json")
        .arg(&study)
        .output()
        .unwrap();
    let text = ok(&out);
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&study).unwrap()).unwrap();
    let rows = s["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    // The table's rows are the JSON's rows, column by column as printed (3 decimals in s, 1 in
    // kJ, g and %).
    let header = text
        .lines()
        .position(|l| l.trim_start().starts_with("stretch"))
        .unwrap();
    let table: Vec<Vec<f64>> = text
        .lines()
        .skip(header + 1)
        .take(rows.len())
        .map(|l| {
            l.split('|')
                .map(|c| c.trim().trim_end_matches('%').trim().parse().unwrap())
                .collect()
        })
        .collect();
    for (printed, r) in table.iter().zip(rows) {
        let num = |k: &str| r[k].as_f64().unwrap();
        let want = [
            (num("stretch"), 5e-4),
            (num("baseline_motion_time_s"), 5e-4),
            (num("motion_time_s"), 5e-4),
            (num("baseline_energy_kj"), 0.05),
            (num("baseline_fuel_g"), 0.05),
            (100.0 * num("baseline_share_open_centre"), 0.05),
            (num("energy_kj"), 0.05),
            (num("fuel_g"), 0.05),
            (100.0 * (num("energy_kj") / num("baseline_energy_kj") - 1.0), 0.05),
            (100.0 * num("share_open_centre"), 0.05),
        ];
        assert_eq!(printed.len(), want.len(), "{text}");
        for (i, (p, (w, half))) in printed.iter().zip(want).enumerate() {
            assert!(
                (p - w).abs() <= half + 1e-9,
                "column {i}: printed {p}, JSON {w}\n{text}"
            );
        }
    }
    let t_min = v["motion_time_s"].as_f64().unwrap();
    for (r, stretch) in rows.iter().zip([1.0, 1.25]) {
        for key in ["stretch", "motion_time_s", "energy_kj", "fuel_g"] {
            assert!(r[key].as_f64().is_some_and(f64::is_finite), "row lacks {key}: {r}");
        }
        assert_eq!(r["stretch"].as_f64(), Some(stretch));
        let t = r["motion_time_s"].as_f64().unwrap();
        assert!(
            (t - stretch * t_min).abs() <= 0.01 * t_min,
            "{t} s at stretch {stretch}"
        );
    }
    // The uniform stretch by 1 is the plan itself.
    let base = rows[0]["baseline_energy_kj"].as_f64().unwrap();
    assert!((base - energy).abs() <= 1e-6 * energy, "{base} against {energy}");

    let out = bin()
        .args(["study", "energy"])
        .arg(example1())
        .args(["--stretch", "0.5"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--stretch 0.5"));
}

/// A records file with two trainees' runs, stored through the library as the app stores them.
fn seed_records(file: &Path) {
    use hydroplan::records::{NewRun, Records};
    use hydroplan_core::{Optimum, RecordedRun, RunSample, ScoreOptions, score};
    let optimum = Optimum {
        knots_xyz: vec![[4.0, 0.0, -1.0], [5.0, 1.0, -1.0]],
        knot_times: vec![0.0, 2.0],
        grapple_path: vec![[4.0, 0.0, -1.0], [5.0, 1.0, -1.0]],
        flown_arrival_s: None,
    };
    let mut r = Records::open(file).unwrap();
    for (name, times) in [("Ada Lovelace", [3.0, 2.5]), ("Bo", [4.0, 2.2])] {
        let t = r.add_trainee(name).unwrap();
        let s = r.start_session(t).unwrap();
        for (i, time) in times.iter().enumerate() {
            let at = |t: f64, xyz: [f64; 3]| RunSample {
                t,
                xyz,
                ..RunSample::default()
            };
            let run = RecordedRun {
                samples: vec![
                    at(0.0, [4.0, 0.0, -1.0]),
                    at(time / 2.0, [4.5, 0.5, -0.9]),
                    at(*time, [5.0, 1.0, -1.0]),
                ],
                fence_breaches: i,
            };
            let score = score(&run, &optimum, &ScoreOptions::default()).unwrap();
            r.add_run(
                s,
                &NewRun {
                    preset: "example1_pick_and_place".into(),
                    payload_kg: 500.0,
                    knots_xyz: optimum.knots_xyz.clone(),
                    started_at: Some(format!("2026-03-0{}T09:00:00Z", i + 1)),
                    score,
                },
            )
            .unwrap();
        }
    }
}

#[test]
fn records_list_and_export_write_the_promised_json_keys_and_a_table_with_units() {
    let scratch = Scratch::new("cli");
    let (file, json) = (scratch.join("records.sqlite"), scratch.join("records.json"));
    let _ = std::fs::remove_file(&file);
    seed_records(&file);
    let out = bin()
        .args(["records", "list", "--records"])
        .arg(&file)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 4);
    for run in runs {
        for key in [
            "trainee",
            "started_at",
            "preset",
            "payload_kg",
            "time_s",
            "optimal_time_s",
            "ratio",
            "max_deviation_m",
            "fence_breaches",
        ] {
            assert!(run.get(key).is_some(), "a run lacks '{key}': {run}");
        }
        let ratio = run["time_s"].as_f64().unwrap() / run["optimal_time_s"].as_f64().unwrap();
        assert!((run["ratio"].as_f64().unwrap() - ratio).abs() < 1e-12);
        // The middle sample is 0.1 m above the straight planned path.
        assert!((run["max_deviation_m"].as_f64().unwrap() - 0.1).abs() < 1e-9);
        let started = run["started_at"].as_str().unwrap();
        assert!(
            started.len() == 24 && started.as_bytes()[10] == b'T' && started.ends_with('Z'),
            "not RFC 3339 UTC: {started}"
        );
        assert!(run["payload_kg"].is_f64() && run["fence_breaches"].is_u64());
        assert_eq!(run["knots_xyz_m"].as_array().unwrap().len(), 2);
        assert!(run["score"]["segments"].is_array());
    }

    let out = bin()
        .args(["records", "export", "Ada Lovelace", "--records"])
        .arg(&file)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    assert!(runs.iter().all(|r| r["trainee"] == "Ada Lovelace"));
    assert_eq!(runs[1]["fence_breaches"], 1);
    assert!((runs[0]["ratio"].as_f64().unwrap() - 1.5).abs() < 1e-12);

    // Without --json: a table whose header gives the units.
    let out = bin()
        .args(["records", "list", "--records"])
        .arg(&file)
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    let (head, units) = (lines.next().unwrap(), lines.next().unwrap());
    for word in ["trainee", "payload", "time", "optimum", "ratio", "max dev", "fences"] {
        assert!(head.contains(word), "header lacks {word}: {head}");
    }
    for unit in ["kg", "s", "m"] {
        assert!(
            units.split_whitespace().any(|u| u == unit),
            "units lack {unit}: {units}"
        );
    }
    assert_eq!(lines.count(), 4);
}

#[test]
fn a_run_scored_against_a_flown_optimum_lists_the_flown_arrival_as_its_optimum() {
    use hydroplan::records::{NewRun, Records};
    use hydroplan_core::{Optimum, RecordedRun, RunSample, ScoreOptions, score};
    let scratch = Scratch::new("cli");
    let (file, json) = (scratch.join("records.sqlite"), scratch.join("records.json"));
    let _ = std::fs::remove_file(&file);
    // A 2 s plan whose flight arrives at 2.5 s, and a 3 s run.
    let knots = vec![[4.0, 0.0, -1.0], [5.0, 1.0, -1.0]];
    let optimum = Optimum {
        knots_xyz: knots.clone(),
        knot_times: vec![0.0, 2.0],
        grapple_path: knots.clone(),
        flown_arrival_s: None,
    }
    .with_flown_arrival(Some(2.5));
    let at = |t: f64, xyz: [f64; 3]| RunSample {
        t,
        xyz,
        ..RunSample::default()
    };
    let run = RecordedRun {
        samples: vec![at(0.0, knots[0]), at(3.0, knots[1])],
        fence_breaches: 0,
    };
    let card = score(&run, &optimum, &ScoreOptions::default()).unwrap();
    let mut r = Records::open(&file).unwrap();
    let session = r.start_session(r.add_trainee("Ada").unwrap()).unwrap();
    let new = NewRun {
        preset: "example1_pick_and_place".into(),
        payload_kg: 0.0,
        knots_xyz: knots,
        started_at: None,
        score: card,
    };
    r.add_run(session, &new).unwrap();
    drop(r);
    let out = bin()
        .args(["records", "list", "--records"])
        .arg(&file)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    ok(&out);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let listed = &v["runs"][0];
    let num = |x: &serde_json::Value| x.as_f64().unwrap();
    // The optimum is the flown arrival, the plan's time beside it: 3 s is 1.2 × what the machine
    // reaches, not 1.5 × the plan.
    assert!((num(&listed["optimal_time_s"]) - 2.5).abs() < 1e-12, "{listed}");
    assert!((num(&listed["ratio"]) - 1.2).abs() < 1e-12, "{listed}");
    assert!(
        (num(&listed["score"]["optimum_flown_s"]) - 2.5).abs() < 1e-12,
        "{listed}"
    );
    assert!(
        (num(&listed["score"]["optimum_planned_s"]) - 2.0).abs() < 1e-12,
        "{listed}"
    );
    assert!((num(&listed["score"]["segments"][0]["optimal_time_s"]) - 2.0).abs() < 1e-12);
}

#[test]
fn records_errors_name_the_trainee_or_the_file() {
    let scratch = Scratch::new("cli");
    let file = scratch.join("records_err.sqlite");
    let _ = std::fs::remove_file(&file);
    seed_records(&file);
    let f = file.to_str().unwrap();
    fails_with(&["records", "export", "Cy", "--records", f], "no trainee named 'Cy'");
    let missing = scratch.join("no_records_here.sqlite");
    let m = missing.to_str().unwrap();
    fails_with(&["records", "list", "--records", m], "no records file at");
    assert!(!missing.exists(), "list must not create the file");
    let junk = scratch.join("junk.sqlite");
    std::fs::write(&junk, "knots_xyz_m = [[4, 0, 0], [5, 0, 0]]\n".repeat(40)).unwrap();
    let j = junk.to_str().unwrap();
    fails_with(&["records", "list", "--records", j], "is not a records database");
    fails_with(&["records", "list", "--records", j], j);
}

/// Runs the binary with its stdout a pipe whose reader has gone, as `hydroplan … | head` leaves
/// it once `head` has read its lines.
fn into_a_closed_pipe(args: &[&str]) -> std::process::Output {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    bin().args(args).stdout(writer).output().unwrap()
}

#[test]
fn a_closed_stdout_ends_a_command_quietly_with_exit_code_0() {
    let scratch = Scratch::new("cli-pipe");
    let file = scratch.join("records_pipe.sqlite");
    let _ = std::fs::remove_file(&file);
    seed_records(&file);
    let f = file.to_str().unwrap();
    for args in [
        &["presets"][..],
        &["records", "list", "--records", f],
        &["plan", "example1_pick_and_place"],
        &["plan", "example1_pick_and_place", "--csv", "/dev/stdout"],
    ] {
        let out = into_a_closed_pipe(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(stderr.is_empty(), "{args:?} wrote to stderr: {stderr}");
    }
}

#[test]
fn simulate_writes_the_promised_csv_columns_and_json_keys_that_agree() {
    let scratch = Scratch::new("cli");
    let (csv, json) = (scratch.join("sim.csv"), scratch.join("sim.json"));
    let out = bin()
        .args(["simulate", "--feedback", "pi", "--payload", "500"])
        .arg(example1())
        .arg("--csv")
        .arg(&csv)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let stdout = ok(&out);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for c in [
        "t_s",
        "swing_deg",
        "boom_deg",
        "stick_deg",
        "x_m",
        "y_m",
        "z_m",
        "deviation_mm",
        "p1_mpa",
        "p2_mpa",
        "q_pump_lpm",
        "relief_lpm",
    ] {
        assert!(header.contains(&c), "{c} missing from {header:?}");
    }
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for k in [
        "motion_time_s",
        "max_deviation_mm",
        "rms_deviation_mm",
        "end_deviation_mm",
        "max_pressure_mpa",
        "energy_kj",
        "fuel_g",
        "feedback",
    ] {
        assert!(v.get(k).is_some(), "{k} missing from {v}");
    }
    assert_eq!(v["feedback"], "pi");
    // The deviation is the motion's; the rows run on past its end while the grapple settles.
    let dev = col("deviation_mm");
    let motion_time = v["motion_time_s"].as_f64().unwrap();
    let motion: Vec<&Vec<f64>> = rows.iter().filter(|r| r[col("t_s")] <= motion_time + 1e-6).collect();
    let max_dev = motion.iter().map(|r| r[dev]).fold(0.0, f64::max);
    assert!((max_dev - v["max_deviation_mm"].as_f64().unwrap()).abs() < 1e-3);
    let last = motion.last().unwrap();
    assert!((last[col("t_s")] - motion_time).abs() < 1e-6);
    assert!((last[dev] - v["end_deviation_mm"].as_f64().unwrap()).abs() < 1e-3);
    assert!(rows.last().unwrap()[col("t_s")] <= motion_time + 3.0 + 1e-6);
    let p_max = rows
        .iter()
        .map(|r| r[col("p1_mpa")].max(r[col("p2_mpa")]))
        .fold(0.0, f64::max);
    assert!(v["max_pressure_mpa"].as_f64().unwrap() >= p_max - 1e-6);
    assert!(v["energy_kj"].as_f64().unwrap() > 0.0 && v["fuel_g"].as_f64().unwrap() > 0.0);
    // The summary prints the JSON's figures, rounded as printed (1 decimal in mm, kJ and g, 2 in
    // MPa).
    let num = |k: &str| v[k].as_f64().unwrap();
    let printed = figures(&stdout, "grapple deviation:");
    let want = [
        num("max_deviation_mm"),
        num("rms_deviation_mm"),
        num("end_deviation_mm"),
    ];
    assert_eq!(printed.len(), 3, "{stdout}");
    for (p, w) in printed.iter().zip(want) {
        assert!(
            (p - w).abs() <= 0.05 + 1e-9,
            "deviation printed {p} mm, JSON {w} mm\n{stdout}"
        );
    }
    let printed = figures(&stdout, "highest pressure:");
    assert!((printed[0] - num("max_pressure_mpa")).abs() <= 0.005 + 1e-9, "{stdout}");
    let printed = figures(&stdout, "pump energy:");
    assert!((printed[0] - num("energy_kj")).abs() <= 0.05 + 1e-9, "{stdout}");
    assert!((printed[1] - num("fuel_g")).abs() <= 0.05 + 1e-9, "{stdout}");
    let bad = bin()
        .args(["simulate", "example1_pick_and_place", "--feedback", "pd"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8(bad.stderr).unwrap();
    assert!(err.contains("--feedback") && err.contains("pd"), "{err}");
}

#[test]
fn simulate_tracks_by_default_and_reports_the_contour_arrival_and_settling() {
    let scratch = Scratch::new("cli");
    let (csv, json) = (scratch.join("track.csv"), scratch.join("track.json"));
    let out = bin()
        .arg("simulate")
        .arg(example1())
        .arg("--csv")
        .arg(&csv)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    let stdout = ok(&out);
    assert!(stdout.contains("flown with feedback track"), "{stdout}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["feedback"], "track");
    for k in [
        "max_contour_mm",
        "rms_contour_mm",
        "arrival_time_s",
        "end_error_mm",
        "swing_overrun_deg",
        "makeup_samples",
        "port_relief_samples",
        "makeup_s",
        "port_relief_s",
    ] {
        assert!(v.get(k).is_some(), "{k} missing from {v}");
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    // Today's columns first, in their order; the new ones after them.
    assert_eq!(&header[..26], &hydroplan_cli_columns()[..]);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    assert!(col("contour_mm") >= 26);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let num = |k: &str| v[k].as_f64().unwrap();
    // The contour in mm: the JSON's largest is the column's, and never above the distance to
    // the planned point of the same instant where that instant is within the window around the
    // reference's progress.
    let max_contour = rows.iter().map(|r| r[col("contour_mm")]).fold(0.0, f64::max);
    assert!((max_contour - num("max_contour_mm")).abs() < 1e-3);
    let window = hydroplan_core::twin::metrics::CONTOUR_WINDOW_S;
    for r in rows
        .iter()
        .filter(|r| r[col("t_s")].min(num("motion_time_s")) - r[col("progress_s")] <= window)
    {
        assert!(r[col("contour_mm")] <= r[col("deviation_mm")] + 1e-3, "{r:?}");
    }
    // The end error in mm: once settled, the flight ends, and its last row's distance to the
    // last knot (the planned position held there) is the end error.
    let last = rows.last().unwrap();
    let gap = ((last[col("x_m")] - last[col("planned_x_m")]).powi(2)
        + (last[col("y_m")] - last[col("planned_y_m")]).powi(2)
        + (last[col("z_m")] - last[col("planned_z_m")]).powi(2))
    .sqrt();
    if v["settled_at_s"].is_number() {
        assert!((gap * 1e3 - num("end_error_mm")).abs() < 1e-2, "{gap} m against {v}");
        assert!((last[col("t_s")] - num("settled_at_s")).abs() < 1e-6);
    }
    // Arrival in s: a time of the flight, past most of the motion, or null.
    if let Some(t) = v["arrival_time_s"].as_f64() {
        assert!(t > 0.5 * num("motion_time_s") && t <= last[col("t_s")] + 1e-9, "{v}");
    }
    assert!(num("swing_overrun_deg") >= 0.0);
    assert!(num("makeup_s") >= 0.0 && num("makeup_s") <= last[col("t_s")] + 1e-9);
    assert!(num("port_relief_s") >= 0.0 && num("port_relief_s") <= last[col("t_s")] + 1e-9);
    assert!(v["makeup_samples"].as_u64().unwrap() <= rows.len() as u64);
}

/// `a` and `b` agree: the same keys, numbers within 1e-9 of each other (relative above 1), the
/// same text, nulls and booleans; `path` names where in the object a disagreement is.
fn assert_same_json(a: &serde_json::Value, b: &serde_json::Value, path: &str) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let (kx, ky): (Vec<&String>, Vec<&String>) = (x.keys().collect(), y.keys().collect());
            assert_eq!(kx, ky, "the keys of {path}");
            for (k, v) in x {
                assert_same_json(v, &y[k], &format!("{path}.{k}"));
            }
        }
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{path}: {x} against {y}");
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

#[test]
fn plan_fly_writes_the_flight_simulate_writes_and_says_it_in_words() {
    let scratch = Scratch::new("cli");
    let (planned, simulated) = (scratch.join("plan.json"), scratch.join("sim.json"));
    let out = bin()
        .args(["plan", "--fly", "--payload", "500"])
        .arg(example1())
        .arg("--json")
        .arg(&planned)
        .output()
        .unwrap();
    let stdout = ok(&out);
    let sim = bin()
        .args(["simulate", "--payload", "500"])
        .arg(example1())
        .arg("--json")
        .arg(&simulated)
        .output()
        .unwrap();
    ok(&sim);
    let read = |p: &Path| -> serde_json::Value { serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap() };
    let (plan, mut simulate) = (read(&planned), read(&simulated));
    let mut flight = plan["flight"].clone();
    // The same computation on the same plan: every key and figure of simulate's, but the wall
    // clock of the simulation.
    for v in [&mut flight, &mut simulate] {
        let ms = v.as_object_mut().unwrap().remove("simulation_ms").unwrap();
        assert!(ms.as_f64().unwrap() > 0.0, "{ms}");
    }
    assert_same_json(&flight, &simulate, "flight");
    assert_eq!(flight["feedback"], "track");
    let motion = plan["motion_time_s"].as_f64().unwrap();
    assert!((flight["motion_time_s"].as_f64().unwrap() - motion).abs() < 1e-12);
    // The words line: the largest contour deviation in mm, and the arrival against the plan's
    // time, or why it never arrives.
    let line = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("flown (track):"))
        .unwrap_or_else(|| panic!("no flight line in {stdout}"));
    let contour = format!("{:.0} mm", flight["max_contour_mm"].as_f64().unwrap());
    assert!(line.contains(&contour), "{line} lacks {contour}");
    match (flight["arrival_time_s"].as_f64(), flight["settled_at_s"].as_f64()) {
        (Some(t), Some(_)) => {
            assert!(line.contains(&format!("({t:.2} s)")), "{line}");
            if t - motion >= 0.005 {
                assert!(line.contains(&format!("{:.2} s late", t - motion)), "{line}");
            }
        }
        (None, _) => assert!(line.contains("never arrives") && line.contains("--reserve"), "{line}"),
        (Some(_), None) => assert!(line.contains("does not settle") && line.contains("--reserve"), "{line}"),
    }
    // Without --fly, neither the line nor the key.
    let bare = scratch.join("bare.json");
    let out = bin()
        .arg("plan")
        .arg(example1())
        .arg("--json")
        .arg(&bare)
        .output()
        .unwrap();
    assert!(!ok(&out).contains("flown"));
    assert!(read(&bare).get("flight").is_none());
}

/// Today's first 26 CSV columns of `simulate`, as the contract names them.
fn hydroplan_cli_columns() -> [&'static str; 26] {
    [
        "t_s",
        "swing_deg",
        "boom_deg",
        "stick_deg",
        "x_m",
        "y_m",
        "z_m",
        "deviation_mm",
        "p1_mpa",
        "p2_mpa",
        "q_pump_lpm",
        "relief_lpm",
        "planned_x_m",
        "planned_y_m",
        "planned_z_m",
        "pump_power_kw",
        "max_pressure_mpa",
        "swing_spool",
        "boom_spool",
        "stick_spool",
        "swing_a_mpa",
        "swing_b_mpa",
        "boom_cap_mpa",
        "boom_rod_mpa",
        "stick_cap_mpa",
        "stick_rod_mpa",
    ]
}

/// A scripted teleop run flown headless by `replay` and stored under its trainee: a swing-only
/// path whose last knot is where full swing for N frames then release comes to rest (N found by
/// the same drive steps the app takes), so the run arrives; `records list` then has it.
#[cfg(feature = "gui")]
#[test]
fn replay_flies_a_scripted_teleop_run_and_stores_its_score_card() {
    let scratch = Scratch::new("cli");
    use hydroplan::app::teleop::{REST_SPEED_RAD_S, substeps};
    use hydroplan_core::Machine;
    use hydroplan_core::teleop::{TeleopState, teleop_step};
    let m = Machine::bundled().unwrap();
    let chain = m.chain_with_payload(0.0);
    let frame = 1.0 / 60.0;
    let q0 = [0.0, 0.1, -1.4];
    let fly = |levers: [f64; 3], state: TeleopState| {
        let steps = substeps(frame);
        let dt = frame / steps as f64;
        (0..steps).fold(state, |s, _| {
            teleop_step(&m.hydraulics, &m.kinematics, &chain, &s, levers, dt).state
        })
    };
    // Full swing for 40 frames, then release until at rest: where the run will stop.
    let mut s = TeleopState { q: q0, qd: [0.0; 3] };
    for _ in 0..40 {
        s = fly([1.0, 0.0, 0.0], s);
    }
    let mut coast = 0;
    while s.qd.iter().any(|v| v.abs() >= REST_SPEED_RAD_S) {
        s = fly([0.0; 3], s);
        coast += 1;
        assert!(coast < 2000, "the swing never came to rest");
    }
    let (a, b) = (m.forward(&q0), m.forward(&s.q));
    let dir = scratch.join("replay_run");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let preset = dir.join("swing.toml");
    std::fs::write(
        &preset,
        format!(
            "name = \"swing only\"\npayload_kg = 0.0\nknots_xyz_m = [[{}, {}, {}], [{}, {}, {}]]\n",
            a[0], a[1], a[2], b[0], b[1], b[2]
        ),
    )
    .unwrap();
    let script = dir.join("run.txt");
    std::fs::write(
        &script,
        "trainee Ada Lovelace\nplan\nwait-plan\nmode teleop\nrecord\nlevers 1 0 0\nframes 39\nlevers 0 0 0\nwait-stop\n",
    )
    .unwrap();
    let records = dir.join("records.sqlite");
    let out = bin()
        .env("HYDROPLAN_STATE_DIR", &dir)
        .arg("replay")
        .arg(&script)
        .arg("--preset")
        .arg(&preset)
        .arg("--records")
        .arg(&records)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("arrived in"), "{stdout}");
    let json = dir.join("runs.json");
    let list = bin()
        .args(["records", "list", "--records"])
        .arg(&records)
        .arg("--json")
        .arg(&json)
        .output()
        .unwrap();
    assert!(list.status.success(), "{}", String::from_utf8_lossy(&list.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 1, "{v}");
    assert_eq!(runs[0]["trainee"], "Ada Lovelace");
    assert_eq!(runs[0]["preset"], "swing only");
    let ratio = runs[0]["ratio"].as_f64().unwrap();
    let time = runs[0]["time_s"].as_f64().unwrap();
    assert!((ratio - time / runs[0]["optimal_time_s"].as_f64().unwrap()).abs() < 1e-9);
    // The run's time is the 40 driven frames and the coast to rest, within a frame or two.
    let driven = (40 + coast) as f64 * frame;
    assert!((time - driven).abs() <= 3.0 * frame, "{time} s against {driven} s");
}

#[test]
fn bad_reserves_are_refused_naming_the_flag_and_the_braking_is_reported() {
    // A reserve outside 0 ≤ f < 0.5 (or no number) is refused by every command that takes it,
    // naming --reserve, before anything is planned.
    for args in [
        &["plan", "example1_pick_and_place", "--reserve", "0.5"][..],
        &["plan", "example1_pick_and_place", "--reserve", "-0.1"],
        &["simulate", "example1_pick_and_place", "--reserve", "half"],
        &["route", "walled_cell", "--reserve", "0.9"],
        &["study", "reserve", "example1_pick_and_place", "--reserve", "0,0.6"],
    ] {
        let out = bin().args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = refused(&out);
        assert!(
            err.contains("--reserve") && err.contains("below 0.5"),
            "{args:?}: {err}"
        );
    }
    // The plan's JSON says how it braked and what it held back.
    let s = Scratch::new("braking-json");
    let json = s.join("p.json");
    ok(&bin()
        .args([
            "plan",
            "example1_pick_and_place",
            "--braking",
            "free",
            "--reserve",
            "0.05",
            "--json",
        ])
        .arg(&json)
        .output()
        .unwrap());
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["braking"], "free");
    assert_eq!(v["reserve"], 0.05);
}

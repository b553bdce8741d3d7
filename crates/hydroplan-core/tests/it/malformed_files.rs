//! Malformed files never panic: random and mutated bytes fed to the preset parser and the machine
//! loader (URDF + hydraulics file) always give `Ok` or a typed error, and a syntax error names a
//! line and column inside the file. A machine that still loads after a mutation must also plan
//! (or refuse with a typed error) without a panic. Cases: `PROPTEST_CASES` (default 256) per
//! property; run with `--nocapture` to see how many cases ended in which outcome.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;

use hydroplan_core::machine::{BUNDLED_FILES, HYDRAULICS_FILE, MachineSources, URDF_FILE};
use hydroplan_core::{Error, Knots, Machine, PlanOptions, PlanRequest, Preset, Progress, plan, preset};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

/// One edit of a file's bytes.
#[derive(Debug, Clone)]
enum Mutation {
    /// Flip one bit of the byte at (fraction of the length).
    FlipBit(f64, u8),
    /// Keep only the first (fraction) of the bytes.
    Truncate(f64),
    /// Delete the line at (fraction of the line count).
    DeleteLine(f64),
    /// Write the line at (fraction) twice.
    DuplicateLine(f64),
    /// Replace the n-th number (modulo their count) by this text.
    Number(usize, String),
    /// Insert these bytes at (fraction).
    Insert(f64, Vec<u8>),
}

fn replacement_number() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v}")),
        (-1e4f64..1e4).prop_map(|v| format!("{v}")),
        Just("0".to_string()),
        Just("0.0".to_string()),
        Just("-1".to_string()),
        Just("nan".to_string()),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
        Just("99999999999999999999".to_string()),
        Just("".to_string()),
        Just("-".to_string()),
        Just("1.".to_string()),
    ]
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0.0f64..1.0, 0u8..8).prop_map(|(a, b)| Mutation::FlipBit(a, b)),
        (0.0f64..1.0).prop_map(Mutation::Truncate),
        (0.0f64..1.0).prop_map(Mutation::DeleteLine),
        (0.0f64..1.0).prop_map(Mutation::DuplicateLine),
        (any::<usize>(), replacement_number()).prop_map(|(n, s)| Mutation::Number(n, s)),
        (0.0f64..1.0, prop::collection::vec(any::<u8>(), 1..8)).prop_map(|(a, b)| Mutation::Insert(a, b)),
    ]
}

fn at(frac: f64, len: usize) -> usize {
    ((frac * len as f64) as usize).min(len.saturating_sub(1))
}

/// Byte ranges of the numbers in `text` (digits with sign, point and exponent).
fn numbers(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i].is_ascii_digit() {
            let mut s = i;
            if s > 0 && bytes[s - 1] == b'-' {
                s -= 1;
            }
            let mut e = i;
            while e < bytes.len() && (bytes[e].is_ascii_digit() || matches!(bytes[e], b'.' | b'e' | b'E')) {
                e += 1;
            }
            out.push((s, e));
            i = e;
        } else {
            i += 1;
        }
    }
    out
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let lines = |b: &Vec<u8>| -> Vec<(usize, usize)> {
        let mut v = Vec::new();
        let mut s = 0;
        for (i, c) in b.iter().enumerate() {
            if *c == b'\n' {
                v.push((s, i + 1));
                s = i + 1;
            }
        }
        if s < b.len() {
            v.push((s, b.len()));
        }
        v
    };
    match m {
        Mutation::FlipBit(f, bit) if !bytes.is_empty() => {
            let i = at(*f, bytes.len());
            bytes[i] ^= 1 << bit;
        }
        Mutation::Truncate(f) => bytes.truncate(at(*f, bytes.len())),
        Mutation::DeleteLine(f) => {
            let l = lines(bytes);
            if !l.is_empty() {
                let (s, e) = l[at(*f, l.len())];
                bytes.drain(s..e);
            }
        }
        Mutation::DuplicateLine(f) => {
            let l = lines(bytes);
            if !l.is_empty() {
                let (s, e) = l[at(*f, l.len())];
                let copy = bytes[s..e].to_vec();
                bytes.splice(e..e, copy);
            }
        }
        Mutation::Number(n, text) => {
            let nums = numbers(bytes);
            if !nums.is_empty() {
                let (s, e) = nums[n % nums.len()];
                bytes.splice(s..e, text.bytes());
            }
        }
        Mutation::Insert(f, ins) => {
            let i = at(*f, bytes.len() + 1).min(bytes.len());
            bytes.splice(i..i, ins.iter().copied());
        }
        Mutation::FlipBit(..) => {}
    }
}

/// Outcome of one case, for the summary: "ok" or the error's variant name.
fn kind(r: &Result<(), Error>) -> String {
    match r {
        Ok(()) => "ok".into(),
        // urdf-rs gives no position for an error in the URDF's contents that we cannot place.
        Err(Error::Machine { msg, .. }) if msg.starts_with("URDF:") => format!(
            "Machine, URDF without position ({})",
            msg.split(':')
                .nth(1)
                .unwrap_or("")
                .trim()
                .split(' ')
                .take(2)
                .collect::<Vec<_>>()
                .join(" ")
        ),
        Err(e) => format!("{e:?}")
            .split([' ', '{', '('])
            .next()
            .unwrap_or("?")
            .to_string(),
    }
}

/// A syntax error must point inside the file: 1 ≤ line ≤ lines + 1, column ≥ 1.
fn check_position(e: &Error, text_lines: usize) -> Result<(), TestCaseError> {
    if let Error::Preset { line, column, .. } | Error::MachineSyntax { line, column, .. } = e {
        prop_assert!(
            *line >= 1 && *line <= text_lines + 1 && *column >= 1,
            "position {line}:{column} outside a {text_lines}-line file: {e}"
        );
    }
    Ok(())
}

fn line_count(b: &[u8]) -> usize {
    b.iter().filter(|c| **c == b'\n').count() + 1
}

/// Runs `cases` (PROPTEST_CASES, default 256) of `test` over `strategy` and prints the outcomes.
fn run<S: Strategy>(name: &str, strategy: S, test: impl Fn(S::Value) -> Result<String, TestCaseError>) {
    let config = Config {
        failure_persistence: None,
        ..Config::default()
    };
    let cases = config.cases;
    let seen = Mutex::new(BTreeMap::<String, usize>::new());
    let mut runner = TestRunner::new(config);
    let result = runner.run(&strategy, |v| {
        let k = test(v)?;
        *seen.lock().unwrap().entry(k).or_default() += 1;
        Ok(())
    });
    println!("{name}: {cases} cases, outcomes {:?}", seen.lock().unwrap());
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
}

fn bundled_bytes(name: &str) -> Vec<u8> {
    BUNDLED_FILES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| t.as_bytes().to_vec())
        .unwrap()
}

fn parse_preset(bytes: &[u8]) -> Result<String, TestCaseError> {
    let r = Preset::parse_bytes(bytes, Path::new("fuzz.toml")).map(|_| ());
    if let Err(e) = &r {
        check_position(e, line_count(bytes))?;
        prop_assert!(
            matches!(e, Error::Preset { .. }),
            "a preset gives Error::Preset, got {e:?}"
        );
    }
    Ok(kind(&r))
}

/// Loads the machine with one file replaced; a machine that loads must also plan Example 1
/// (a short search) or refuse with a typed error.
fn load_machine(file: &str, bytes: Vec<u8>) -> Result<String, TestCaseError> {
    let lines = line_count(&bytes);
    let mut files: Vec<(String, Vec<u8>)> = BUNDLED_FILES
        .iter()
        .map(|(n, t)| (n.to_string(), t.as_bytes().to_vec()))
        .collect();
    files.iter_mut().find(|(n, _)| n == file).unwrap().1 = bytes;
    let r = MachineSources::from_bytes(Path::new("fuzz"), files).and_then(|s| Machine::parse(&s));
    match r {
        Err(e) => {
            check_position(&e, lines)?;
            prop_assert!(
                matches!(e, Error::MachineSyntax { .. } | Error::Machine { .. }),
                "unexpected error kind {e:?}"
            );
            Ok(kind(&Err(e)))
        }
        Ok(m) => {
            let p = Preset::open("example1_pick_and_place", None).unwrap();
            let opts = PlanOptions {
                runs: 1,
                max_evaluations: 30,
                output_samples: 60,
                ..PlanOptions::default()
            };
            let r = plan(
                &m,
                &PlanRequest {
                    knots: p.knots,
                    payload_kg: 500.0,
                    options: opts,
                    ..PlanRequest::default()
                },
                &Progress::none(),
            );
            Ok(format!("loads, plan {}", kind(&r.map(|_| ()))))
        }
    }
}

fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec(mutation(), 1..=4)
}

#[test]
fn mutated_presets_give_a_typed_error_or_a_preset() {
    let texts: Vec<Vec<u8>> = preset::bundled().iter().map(|(_, t)| t.as_bytes().to_vec()).collect();
    run("mutated presets", (0..texts.len(), mutations()), |(i, ms)| {
        let mut b = texts[i].clone();
        for m in &ms {
            apply(&mut b, m);
        }
        parse_preset(&b)
    });
}

#[test]
fn random_bytes_as_a_preset_give_a_typed_error() {
    run("random preset bytes", prop::collection::vec(any::<u8>(), 0..400), |b| {
        parse_preset(&b)
    });
}

/// Every file of the machine folder ([`BUNDLED_FILES`], so a file added there is covered too).
#[test]
fn mutated_machine_files_give_a_typed_error_or_a_working_machine() {
    for (name, text) in BUNDLED_FILES {
        let good = text.as_bytes().to_vec();
        run(&format!("mutated {name}"), mutations(), |ms| {
            let mut b = good.clone();
            for m in &ms {
                apply(&mut b, m);
            }
            load_machine(name, b)
        });
    }
}

#[test]
fn random_bytes_as_machine_files_give_a_typed_error() {
    for (name, _) in BUNDLED_FILES {
        run(
            &format!("random bytes as {name}"),
            prop::collection::vec(any::<u8>(), 0..400),
            |b| load_machine(name, b),
        );
    }
}

/// The numbers of a TOML file that are values, each with its field: byte range, the key on the
/// line of its `=` (the rows of a multi-line array belong to the key above them) and the table
/// it is in (`a.b` of a `[a.b]` header). Numbers in comments, table headers and key names are
/// left out.
fn value_numbers(bytes: &[u8]) -> Vec<(usize, usize, String, String)> {
    let mut out = Vec::new();
    let (mut start, mut key, mut table, mut depth) = (0, String::new(), String::new(), 0i32);
    for line in bytes.split_inclusive(|c| *c == b'\n') {
        let code = &line[..line.iter().position(|c| *c == b'#').unwrap_or(line.len())];
        let text = String::from_utf8_lossy(code);
        let value_from = if depth > 0 {
            0
        } else if let Some(eq) = text.find('=') {
            key = text[..eq].trim().to_string();
            eq + 1
        } else {
            // A table header or a blank line.
            let t = text.trim();
            if let Some(name) = t.strip_prefix('[').and_then(|t| t.strip_suffix(']')) {
                table = name.trim_matches(['[', ']']).trim().to_string();
            }
            code.len()
        };
        let value = &code[value_from..];
        depth += value.iter().filter(|c| **c == b'[').count() as i32;
        depth -= value.iter().filter(|c| **c == b']').count() as i32;
        for (s, e) in numbers(value) {
            out.push((
                start + value_from + s,
                start + value_from + e,
                key.clone(),
                table.clone(),
            ));
        }
        start += line.len();
    }
    out
}

/// Only values replaced by numbers or number-like words (the file still parses as TOML, or is a
/// syntax error with its position): where validation rejects it, it names the field, by the key
/// of one of the values replaced or, for a check across the fields of one table (a valve's
/// areas), by that table.
#[test]
fn substituted_numbers_in_the_hydraulics_file_are_validated() {
    let good = bundled_bytes(HYDRAULICS_FILE);
    run(
        "hydraulics numbers substituted",
        prop::collection::vec((any::<usize>(), replacement_number()), 1..=3),
        |subs| {
            let mut b = good.clone();
            let mut fields = Vec::new();
            for (n, t) in &subs {
                let values = value_numbers(&b);
                let (s, e, key, table) = values[n % values.len()].clone();
                b.splice(s..e, t.bytes());
                fields.push((key, table));
            }
            let text = String::from_utf8(b.clone()).unwrap();
            if let Err(e @ Error::Machine { .. }) =
                Machine::parse(&MachineSources::bundled().with(HYDRAULICS_FILE, text))
            {
                let e = e.to_string();
                prop_assert!(
                    fields
                        .iter()
                        .any(|(k, t)| e.contains(k.as_str()) || (!t.is_empty() && e.contains(&format!("{t}:")))),
                    "{e}\nnames none of the replaced fields {fields:?}"
                );
            }
            load_machine(HYDRAULICS_FILE, b)
        },
    );
}

#[test]
fn value_numbers_are_the_values_with_their_keys() {
    let b = b"# 1 comment\n[table2]\na1 = 5 # 7\nrows = [\n  [1, 2.5],\n]\nb = -3\n";
    let found: Vec<(String, String, String)> = value_numbers(b)
        .into_iter()
        .map(|(s, e, k, t)| (String::from_utf8_lossy(&b[s..e]).into_owned(), k, t))
        .collect();
    let want = [("5", "a1"), ("1", "rows"), ("2.5", "rows"), ("-3", "b")];
    let want = want.map(|(v, k)| (v.to_string(), k.to_string(), "table2".to_string()));
    assert_eq!(found, want.to_vec());
}

fn with_hydraulics(from: &str, to: &str) -> Result<Machine, Error> {
    let text = BUNDLED_FILES.iter().find(|(n, _)| *n == HYDRAULICS_FILE).unwrap().1;
    assert!(text.contains(from), "{from}");
    Machine::parse(&MachineSources::bundled().with(HYDRAULICS_FILE, text.replacen(from, to, 1)))
}

fn with_urdf(from: &str, to: &str) -> Result<Machine, Error> {
    let text = BUNDLED_FILES.iter().find(|(n, _)| *n == URDF_FILE).unwrap().1;
    assert!(text.contains(from), "{from}");
    Machine::parse(&MachineSources::bundled().with(URDF_FILE, text.replacen(from, to, 1)))
}

fn names_field(r: Result<Machine, Error>, field: &str) {
    match r {
        Err(e @ Error::Machine { .. }) => assert!(e.to_string().contains(field), "{e} should name {field}"),
        other => panic!("expected Error::Machine naming {field}, got {other:?}"),
    }
}

#[test]
fn nonsensical_machines_are_typed_errors_naming_the_field() {
    names_field(with_hydraulics("bore_mm = ", "bore_mm = 0.0 #"), "bore_mm");
    names_field(with_hydraulics("bore_mm = ", "bore_mm = -120.0 #"), "bore_mm");
    names_field(with_hydraulics("bore_mm = ", "bore_mm = nan #"), "bore_mm");
    names_field(
        with_hydraulics("gravity_m_s2 = 9.80665", "gravity_m_s2 = nan"),
        "gravity_m_s2",
    );
    names_field(
        with_hydraulics("orifice_coefficient = 0.02973", "orifice_coefficient = -0.02973"),
        "orifice_coefficient",
    );
    names_field(
        with_hydraulics("tank_pressure_mpa = 0.3", "tank_pressure_mpa = inf"),
        "tank_pressure_mpa",
    );
    names_field(
        with_hydraulics("main_relief_mpa = 35.0", "main_relief_mpa = 0.0"),
        "main_relief_mpa",
    );
    names_field(
        with_hydraulics("gain_per_volt = 0.1", "gain_per_volt = 0.0"),
        "valve_input.gain_per_volt",
    );
    names_field(
        with_hydraulics("time_constant_s = 0.05", "time_constant_s = inf"),
        "valve_input.time_constant_s",
    );
    names_field(with_hydraulics("delta1_deg = ", "delta1_deg = nan #"), "delta1_deg");
    names_field(with_hydraulics("count = ", "count = 0 #"), "count");
    names_field(
        with_hydraulics("[18.94, 200.0],", "[18.94, 250.0],"),
        "flow_vs_pressure_sum",
    );
    names_field(
        with_hydraulics("[20.8, 182.2],", "[17.0, 182.2],"),
        "flow_vs_pressure_sum",
    );
    names_field(with_hydraulics("[0.6, 60.0]", "[0.6, -60.0]"), "inlet_area_mm2");
    names_field(
        with_hydraulics("[0.6, 60.0], [1.0, 120.0]", "[0.6, 160.0], [1.0, 120.0]"),
        "valves.default",
    );
    names_field(with_urdf("<mass value=\"1899\"/>", "<mass value=\"-1899\"/>"), "mass");
    names_field(with_urdf("<mass value=\"1899\"/>", "<mass value=\"NaN\"/>"), "mass");
    names_field(with_urdf("lower=\"-0.471239\"", "lower=\"0.9\""), "limit");
    names_field(with_urdf("<joint name=\"stick\"", "<joint name=\"stik\""), "stick");
    // A missing joint: the stick joint and its link removed.
    let text = BUNDLED_FILES.iter().find(|(n, _)| *n == URDF_FILE).unwrap().1;
    let (s, e) = (
        text.find("<joint name=\"stick\"").unwrap(),
        text.find("<joint name=\"end_effector_mount\"").unwrap(),
    );
    let cut = format!("{}{}", &text[..s], &text[e..]).replace("<parent link=\"stick\"/>", "<parent link=\"boom\"/>");
    names_field(
        Machine::parse(&MachineSources::bundled().with(URDF_FILE, cut)),
        "moving joints",
    );
    // A file missing from the folder.
    let mut src = MachineSources::bundled();
    src.files.remove(HYDRAULICS_FILE);
    assert!(matches!(Machine::parse(&src), Err(Error::Io { .. })));
}

#[test]
fn mutation_operators_do_what_they_say() {
    let mut b = b"a = 1\nb = 22\nc = -3.5e2\n".to_vec();
    assert_eq!(numbers(&b), vec![(4, 5), (10, 12), (17, 23)]);
    apply(&mut b, &Mutation::Number(2, "nan".into()));
    assert_eq!(b, b"a = 1\nb = 22\nc = nan\n");
    apply(&mut b, &Mutation::DeleteLine(0.0));
    assert_eq!(b, b"b = 22\nc = nan\n");
    apply(&mut b, &Mutation::DuplicateLine(0.9));
    assert_eq!(b, b"b = 22\nc = nan\nc = nan\n");
    apply(&mut b, &Mutation::Truncate(0.5));
    assert_eq!(b.len(), 11);
    apply(&mut b, &Mutation::FlipBit(0.0, 0));
    assert_eq!(b[0], b'c');
    let k: Knots = Preset::parse_bytes(b"knots_xyz_m = [[4, 0, 0], [5, 0, 0]]\n", Path::new("x"))
        .unwrap()
        .knots;
    assert_eq!(k.len(), 2);
}

//! One build for `cargo run` and `cargo test --workspace`: every dependency the app's normal build
//! compiles must be resolved with the same features when the tests' dev-dependencies join in, or
//! the second command recompiles Bevy and everything under it (a 25-minute build here). Asked of
//! `cargo tree`, which resolves features exactly as the build does.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// `package version` → the features `cargo tree` resolves for it.
fn features(args: &[&str]) -> BTreeMap<String, BTreeSet<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["tree", "--locked", "--prefix", "none", "--format", "{p}|{f}"])
        .args(args)
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut map: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8(out.stdout).unwrap().lines() {
        // A repeated package ends in " (*)"; that marker is no feature.
        let line = line.trim_end().trim_end_matches("(*)").trim_end();
        let Some((pkg, feats)) = line.split_once('|') else {
            continue;
        };
        // "name v1.2.3 (/path)" or "name v1.2.3": the name and version identify the build.
        let key = pkg.split_whitespace().take(2).collect::<Vec<_>>().join(" ");
        map.entry(key).or_default().extend(
            feats
                .split(',')
                .map(str::trim)
                .filter(|f| !f.is_empty())
                .map(String::from),
        );
    }
    map
}

#[test]
fn cargo_run_and_cargo_test_resolve_the_same_features() {
    let run = features(&["-p", "hydroplan", "-e", "normal,build"]);
    let test = features(&["--workspace", "-e", "normal,build,dev"]);
    assert!(run.len() > 300, "cargo tree listed only {} packages", run.len());
    let drift: Vec<String> = run
        .iter()
        .filter_map(|(pkg, f)| {
            test.get(pkg)
                .filter(|g| *g != f)
                .map(|g| format!("{pkg}: run {f:?}, test {g:?}"))
        })
        .collect();
    assert!(
        drift.is_empty(),
        "these dependencies would be built twice; switch the features on in the normal build too (Cargo.toml):\n{}",
        drift.join("\n")
    );
}

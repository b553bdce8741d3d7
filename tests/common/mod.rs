//! Harnesses shared by the root crate's integration tests: the program as a user runs it, the
//! bundled Example 1, scratch folders, the app's logic without a window, and a child process
//! killed in the middle of its output.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

use hydroplan_core::{Knots, Preset};

/// The program binary, started in the source tree as a user runs it there.
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_hydroplan"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// The stdout of a run that must succeed (its stderr is the failure message).
pub fn ok(out: &Output) -> String {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The stderr of a run that must fail (its stdout is the failure message).
pub fn refused(out: &Output) -> String {
    assert!(
        !out.status.success(),
        "succeeded: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The bundled preset file `presets/NAME`.
pub fn preset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("presets").join(name)
}

/// Example 1's preset file (the thesis's pick and place, Table 4.2).
pub fn example1() -> PathBuf {
    preset("example1_pick_and_place.toml")
}

/// Example 1's knots (m), as its preset gives them.
pub fn example1_xyz() -> Vec<[f64; 3]> {
    let Knots::Cartesian(k) = Preset::load(&example1()).unwrap().knots else {
        panic!("example 1 is Cartesian")
    };
    k
}

/// A fresh folder under the system temp dir, removed when the test passes and kept when it fails
/// (to look at what the program left there).
pub struct Scratch(PathBuf);

impl Scratch {
    /// Empties and creates `hydroplan-NAME-PID-N` under the temp dir: N counts the folders of this
    /// process, so tests running side by side in one binary never share one.
    pub fn new(name: &str) -> Self {
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let d = std::env::temp_dir().join(format!("hydroplan-{name}-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Self(d)
    }

    /// The program binary placed alone in this folder: a hard link where the file system allows
    /// (a debug build is over 1 GB), else a copy.
    pub fn lone_binary(&self) -> PathBuf {
        let exe = self.0.join("hydroplan");
        let built = env!("CARGO_BIN_EXE_hydroplan");
        if std::fs::hard_link(built, &exe).is_err() {
            std::fs::copy(built, &exe).unwrap();
        }
        exe
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// The next number of a xorshift64 generator (Marsaglia 2003): the kill tests' seeded choice of
/// when to kill, the same every run.
pub fn xorshift(state: &mut u64) -> u64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    *state
}

/// Starts `cmd` with its stdout piped and kills it (SIGKILL on Unix) once `after` lines of its
/// output satisfy `count`; returns how many did (fewer when the child ended first).
pub fn run_and_kill(mut cmd: Command, after: usize, count: impl Fn(&str) -> bool) -> usize {
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::null()).spawn().unwrap();
    let out = child.stdout.take().unwrap();
    let mut seen = 0;
    for line in BufReader::new(out).lines() {
        let Ok(line) = line else { break };
        if count(&line) {
            seen += 1;
            if seen >= after {
                break;
            }
        }
    }
    child.kill().unwrap();
    child.wait().unwrap();
    seen
}

/// The app's logic under `MinimalPlugins`, without a window.
#[cfg(feature = "gui")]
pub mod app {
    use std::time::Duration;

    use bevy::input::InputPlugin;
    use bevy::prelude::*;
    use bevy::time::TimeUpdateStrategy;
    use hydroplan::app::LogicPlugin;

    /// The frame every headless app steps by (s).
    pub const FRAME_S: f64 = 0.05;

    /// An app of `MinimalPlugins` and `logic` (with Bevy's input plugin where `input`, for
    /// gamepad and keyboard events) whose clock steps [`FRAME_S`] per update; not updated yet, so
    /// a test may insert what the first frame reads.
    pub fn logic_app(logic: LogicPlugin, input: bool) -> App {
        let mut app = App::new();
        app.add_plugins(MinimalPlugins);
        if input {
            app.add_plugins(InputPlugin);
        }
        app.add_plugins(logic);
        app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(FRAME_S)));
        app
    }

    /// Writes a message and runs one frame.
    pub fn send<M: Message>(app: &mut App, m: M) {
        app.world_mut().write_message(m);
        app.update();
    }
}

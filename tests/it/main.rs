//! The root crate's integration tests in one binary, each file a module: a binary per file would
//! link the whole app once per file. Run one file's tests with `cargo test --test it cli_headless`,
//! one test with `cargo test --test it cli_headless::plan_prints`, the whole lot with
//! `cargo test --test it`; `--no-default-features` leaves out the modules that need the app.
//!
//! The modules share one process and run side by side on the test threads: none may set an
//! environment variable or the current directory of this process (a child gets them through its
//! `Command`), and each writes only to folders of its own (`common::Scratch`).

#[path = "../common/mod.rs"]
mod common;

mod app_headless;
mod cli_headless;
mod figure_headless;
mod gamepad_headless;
mod kill_safety;
mod one_build;
mod records_kill;
mod screenshot_smoke;

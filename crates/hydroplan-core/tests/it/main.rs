//! The core's integration tests in one binary, each file a module: one link of the planner and
//! its dependencies instead of one per file. Run one file's tests with
//! `cargo test -p hydroplan-core --test it optimal_timing`, one test with
//! `cargo test -p hydroplan-core --test it optimal_timing::box_limits_agree_with_toppra`.
//!
//! The modules share one process and run side by side on the test threads: none may set an
//! environment variable or the current directory of this process.

#[path = "../common/mod.rs"]
mod common;

mod bad_input;
mod braking;
mod calibration_matches_thesis;
mod least_energy_timing;
mod malformed_files;
mod module_graph;
mod never_slower;
mod optimal_timing;
mod planning_feasible;
mod random_paths;
mod route_search;
mod stability_constraint;
mod swept_check;
mod urdf_geometries;
mod virtual_fences;
mod work_cell;

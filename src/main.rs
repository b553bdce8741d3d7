//! `hydroplan`: the app window, or `hydroplan plan|study …` headless.

fn main() -> std::process::ExitCode {
    hydroplan::cli::main()
}

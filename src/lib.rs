//! Hydroplan, the app: the Bevy front end ([`app`]) and the headless command line ([`cli`]) on
//! top of the planner library `hydroplan-core`.

pub mod app;
pub mod cli;

//! The interactive Bevy app (being built: see issue 3).

use std::path::PathBuf;

/// How the window is opened.
#[derive(Debug, Clone, Default)]
pub struct GuiOptions {
    /// Preset to open instead of the last saved path.
    pub preset: Option<PathBuf>,
    /// Save a screenshot here and exit.
    pub screenshot: Option<PathBuf>,
    /// Playback time of the screenshot (s).
    pub at: Option<f64>,
}

/// Opens the app window.
pub fn run_gui(_opts: GuiOptions) -> anyhow::Result<()> {
    anyhow::bail!("the interactive app is not built yet")
}

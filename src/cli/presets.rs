//! `hydroplan presets`: the presets that open by name, one a line.

use anyhow::{Result, bail};
use hydroplan_core::Preset;

use super::plan_flags::Files;

/// `hydroplan presets`: the bundled presets and those in `--presets DIR`, with their knots and payload.
pub(super) fn list_presets(files: &Files) -> Result<()> {
    if let Some(d) = &files.presets
        && !d.is_dir()
    {
        bail!("--presets {}: no such folder", d.display());
    }
    for name in hydroplan_core::preset::names(files.presets.as_deref()) {
        let p = Preset::open(&name, files.presets.as_deref())?;
        let what = p.name.unwrap_or_default();
        outln!("{name:<28} {:>2} knots  {:>6} kg  {what}", p.knots.len(), p.payload_kg)?;
    }
    Ok(())
}

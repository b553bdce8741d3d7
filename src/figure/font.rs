//! The one font every figure's text is measured and drawn with: DejaVu Sans, committed under
//! `assets/fonts/`, so nothing depends on the system's fonts.

use std::sync::OnceLock;

use plotters::prelude::*;

const FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// The family name the font is registered under and every text style asks for.
pub(super) const FONT: &str = "sans-serif";

/// Registers the committed DejaVu Sans as plotters' sans-serif, once per process.
pub(super) fn register_font() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
            .map_err(|_| "the bundled font assets/fonts/DejaVuSans.ttf does not load".to_string())
    })
    .clone()
}

/// The style of axis labels, tick labels and captions.
pub(super) fn label_style() -> TextStyle<'static> {
    (FONT, 17).into_font().color(&BLACK)
}

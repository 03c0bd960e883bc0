//! The one font of every picture isopile draws.

use super::WriteError;
use plotters::style::FontStyle;

/// Register the embedded DejaVu Sans (`assets/DejaVuSans.ttf`) as plotters'
/// `sans-serif`, once per process: no system fonts, no fontconfig, so a
/// picture looks the same on every machine. Every drawing routine calls it
/// before it measures or draws text.
pub fn register_font() -> Result<(), WriteError> {
    static ONCE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *ONCE.get_or_init(|| {
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../../assets/DejaVuSans.ttf"),
        )
        .is_ok()
    });
    if ok { Ok(()) } else { Err(WriteError::Font) }
}

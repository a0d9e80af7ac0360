//! The editor's fonts: egui's defaults cut down to what the UI shows.
//!
//! egui's default fonts (Ubuntu Light and Hack, 0.67 MB) were an eighth of the web build. We
//! bundle instead (`assets/fonts/`, written by `scripts/subset-fonts.py`):
//!
//! - **Ubuntu Light derivative VAP Studio**: Ubuntu Light with Latin (Basic, Latin-1,
//!   Extended-A), Greek, punctuation and the math symbols, hinting kept, so glyphs look exactly
//!   as egui's default; renamed as the Ubuntu Font Licence 1.0 asks (`assets/fonts/UFL.txt`).
//! - **Hack Symbols**: the arrows, math and geometric symbols Ubuntu lacks, from Hack
//!   (`assets/fonts/Hack-Regular.txt`), as a fallback.
//!
//! egui's icon font (five brand logos, `egui::special_emojis`) is left out: the editor shows none.
//!
//! Both families use the same faces: Ubuntu's digits are tabular (all 564 units wide), so
//! numbers in the monospace readouts still line up. Text outside these ranges (a Cyrillic or CJK
//! file name) is drawn in the browser by the browser's own fonts (eframe's canvas glyph
//! fallback); natively it draws as boxes.

use std::sync::Arc;

use egui::{FontData, FontDefinitions, FontFamily};

const UBUNTU: &[u8] = include_bytes!("../assets/fonts/UbuntuLight-derivative-VAPStudio.ttf");
const SYMBOLS: &[u8] = include_bytes!("../assets/fonts/Hack-Symbols.ttf");

/// The font definitions of the editor.
pub fn definitions() -> FontDefinitions {
    let mut defs = FontDefinitions::empty();
    let faces = [
        ("Ubuntu Light derivative VAP Studio", UBUNTU),
        ("Hack Symbols", SYMBOLS),
    ];
    for (name, bytes) in faces {
        defs.font_data
            .insert(name.to_owned(), Arc::new(FontData::from_static(bytes)));
    }
    let chain: Vec<String> = faces.iter().map(|(name, _)| (*name).to_owned()).collect();
    defs.families
        .insert(FontFamily::Proportional, chain.clone());
    defs.families.insert(FontFamily::Monospace, chain);
    defs
}

/// Installs [`definitions`] (from the next pass on).
pub fn install(ctx: &egui::Context) {
    ctx.set_fonts(definitions());
}

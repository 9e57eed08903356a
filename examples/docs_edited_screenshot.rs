//! Writes the README's picture of an edited design (`docs/explorer-edited.png`): the explorer
//! at 1280 × 800 on the HCR design with its pressure angle edited to 20°, beside the paper's
//! two, at 3,000 rpm, once every design's speed sweep is done. Offscreen (no window, no X
//! server).
//!
//! ```text
//! cargo run --release --example docs_edited_screenshot [-- OUT.png]
//! ```

use std::path::PathBuf;

use hcr_explorer::app::{headless, App, Intent};
use hcr_explorer::study::Study;

fn main() -> anyhow::Result<()> {
    let out = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("docs/explorer-edited.png"), PathBuf::from);
    let mut app = App::new(Study::embedded_default()?, Some("HCR"), 3000.0, None)?;
    app.editor.params.pressure_angle_deg = 20.0;
    let _ = app.apply(Intent::DesignEdited { restart: true });
    headless::screenshot(app, 1280, 800, &out, true)?;
    eprintln!("wrote {}", out.display());
    Ok(())
}

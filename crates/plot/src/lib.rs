//! slipmap-plot: the pictures. Phase diagrams like the paper's ([`diagram`]), figure 5's example
//! signals, a classified signal with its reasons ([`signal`]), a snapshot of the cell with its force
//! chains ([`snapshot`]) and the studies' plots ([`studies`]). The only crate that links plotters;
//! a font is embedded, so no system font is needed.
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let d = slipmap_sweep::diagram::read_diagram("results/fig1".as_ref())?;
//! // results/fig1/fig1.png and .svg, without the springs-in-series overlay.
//! slipmap_plot::diagram::plot_diagram(&d, "results/fig1/fig1".as_ref(), None)?;
//! # Ok(())
//! # }
//! ```

pub mod axes;
pub mod diagram;
pub mod signal;
pub mod snapshot;
pub mod studies;

use std::path::PathBuf;

use plotters::prelude::*;

/// A picture that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("{0}")]
    Draw(String),
    #[error("cannot write {}: {reason}", path.display())]
    Write { path: PathBuf, reason: String },
}

impl<E: std::error::Error + Send + Sync + 'static> From<DrawingAreaErrorKind<E>> for PlotError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        PlotError::Draw(e.to_string())
    }
}

/// A plotters error as a [`PlotError`] (`.map_err(drawing_error)`).
pub fn drawing_error<E: std::fmt::Debug>(x: E) -> PlotError {
    PlotError::Draw(format!("drawing: {x:?}"))
}

/// Register the embedded font (once).
pub fn font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // DejaVu Sans, embedded (assets/DejaVuSans.LICENSE): plots need no system font.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, include_bytes!("../assets/DejaVuSans.ttf"));
    });
}


//! `slipmap plot`: draw a sweep's diagram as PNG and SVG.

use std::path::{Path, PathBuf};

use clap::Args;

use crate::{input_error, Failure};

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// A sweep output folder (or a diagram.json).
    pub dir: PathBuf,
    /// Draw the springs-in-series estimate with this K_d (g/s²); 0 = none.
    #[arg(long, value_name = "K_D")]
    pub overlay: Option<f64>,
    /// Draw the majorities of this signal instead of the diagram's own (grains, grains-lowpass,
    /// spring): DIR/<name>-<signal>.png and .svg.
    #[arg(long, value_name = "SIGNAL")]
    pub signal: Option<String>,
}

pub fn plot(a: PlotArgs) -> Result<(), Failure> {
    let d = slipmap_sweep::diagram::read_diagram(&a.dir).map_err(input_error)?;
    let dir = if a.dir.is_dir() { a.dir.clone() } else { a.dir.parent().map(Path::to_path_buf).unwrap_or_default() };
    let overlay = a.overlay.filter(|k| *k > 0.0);
    let (d, stem) = match a.signal.as_deref() {
        None => (d.clone(), dir.join(&d.sweep)),
        Some(s) => {
            let signal = slipmap_sweep::SignalChoice::parse(s).map_err(|e| input_error(anyhow::anyhow!(e)))?;
            (d.for_signal(signal), dir.join(format!("{}-{}", d.sweep, signal.name())))
        }
    };
    slipmap_plot::diagram::plot_diagram(&d, &stem, overlay)?;
    eprintln!("wrote {}.png and .svg", stem.display());
    Ok(())
}


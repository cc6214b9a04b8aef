//! `slipmap accuracy`: the work-precision study (`slipmap_studies::accuracy`).

use std::path::PathBuf;

use clap::Args;
use slipmap_studies::accuracy::{self, AccuracyOptions};

use crate::{input_error, Failure};

#[derive(Args)]
pub struct AccuracyArgs {
    /// Output folder (each run's summary is kept in DIR/runs: a killed study resumes).
    #[arg(long, value_name = "DIR", default_value = "results/accuracy")]
    pub out: PathBuf,
    /// Seeds per cell: the ensemble behind every point (seeds 1 … N).
    #[arg(long, default_value_t = 6)]
    pub seeds: u64,
    /// Simulated shear time of every run (s); the first fifth is discarded as the transient.
    #[arg(long, value_name = "S", default_value_t = 8.0)]
    pub duration: f64,
    /// Runs in parallel.
    #[arg(long, default_value_t = 2, value_parser = crate::at_least_one)]
    pub jobs: usize,
    /// Only redraw OUT/accuracy.png from OUT/accuracy.json (no run).
    #[arg(long)]
    pub replot: bool,
}

pub fn run(a: AccuracyArgs) -> Result<(), Failure> {
    let o = AccuracyOptions { out: a.out.clone(), seeds: a.seeds, duration: a.duration, jobs: a.jobs };
    accuracy::validate(&o).map_err(input_error)?;
    let _lock = crate::lock_folder(&a.out)?;
    let png = a.out.join("accuracy.png");
    if a.replot {
        let points = accuracy::read_points(&a.out).map_err(input_error)?;
        slipmap_plot::studies::accuracy_png(&points, &png)?;
        eprintln!("redrew {}", png.display());
        return Ok(());
    }
    let bar = indicatif::ProgressBar::new(0);
    let study = accuracy::run(&o, &|total| {
        bar.set_length(total as u64);
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    slipmap_plot::studies::accuracy_png(&study.points, &png)?;
    println!("{}", study.markdown);
    Ok(())
}

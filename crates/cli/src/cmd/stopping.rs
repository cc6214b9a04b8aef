//! `slipmap stopping`: how long a run must be before its label stops changing
//! (`slipmap_studies::stopping`).

use std::path::PathBuf;

use clap::Args;
use slipmap_studies::stopping::{self, StoppingOptions};

use crate::{input_error, Failure};

#[derive(Args)]
pub struct StoppingArgs {
    /// Output folder (the long runs' cells are kept there, so a rerun resumes).
    #[arg(long, value_name = "DIR", default_value = "results/stopping")]
    pub out: PathBuf,
    /// Seeds per cell (odd seeds calibrate the rule, even seeds score it).
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    /// Expected stick-slip cycles of the long reference runs.
    #[arg(long, default_value_t = 30.0)]
    pub cycles: f64,
    /// Lower bound on the long runs' simulated shear time (s).
    #[arg(long, value_name = "S", default_value_t = 24.0)]
    pub min_duration: f64,
    /// Upper bound on the long runs' simulated shear time (s).
    #[arg(long, value_name = "S", default_value_t = 72.0)]
    pub max_duration: f64,
    /// Cells run in parallel.
    #[arg(long, default_value_t = 2, value_parser = crate::at_least_one)]
    pub jobs: usize,
    /// Only redraw OUT/stopping.png from OUT/stopping.json (no run).
    #[arg(long)]
    pub replot: bool,
}

pub fn run(a: StoppingArgs) -> Result<(), Failure> {
    let o = StoppingOptions {
        out: a.out.clone(),
        seeds: a.seeds,
        cycles: a.cycles,
        min_duration: a.min_duration,
        max_duration: a.max_duration,
        jobs: a.jobs,
    };
    stopping::validate(&o).map_err(input_error)?;
    let _lock = crate::lock_folder(&a.out)?;
    let png = a.out.join("stopping.png");
    if a.replot {
        let runs = stopping::read_runs(&a.out).map_err(input_error)?;
        slipmap_plot::studies::stopping_png(&runs, &png)?;
        eprintln!("redrew {}", png.display());
        return Ok(());
    }
    let study = stopping::run(&o, &|m| eprintln!("{m}"), &crate::progress::CellBar::new(false))?;
    slipmap_plot::studies::stopping_png(&study.runs, &png)?;
    println!("{}", study.markdown);
    Ok(())
}

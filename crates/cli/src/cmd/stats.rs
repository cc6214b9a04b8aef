//! `slipmap stats`: the statistics compared with the LAMMPS twin (`slipmap_studies::stats`).

use std::path::PathBuf;

use clap::Args;
use slipmap_studies::stats;

use crate::{input_error, Failure};

#[derive(Args, Debug)]
pub struct StatsArgs {
    /// A slipmap signal.csv, or a LAMMPS force_<tag>.dat of the twin (then give --lammps-dt).
    pub file: PathBuf,
    /// The file is the LAMMPS twin's output; its rows are steps of this dt (s).
    #[arg(long, value_name = "DT_S")]
    pub lammps_dt: Option<f64>,
    /// Disk diameter (cm), to express the cover's rise in d.
    #[arg(long, default_value_t = 0.02)]
    pub diameter: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn stats(a: StatsArgs) -> Result<(), Failure> {
    let (t, f, fy, y) = stats::read(&a.file, a.lammps_dt).map_err(input_error)?;
    let s = stats::compute(&t, &f, &fy, &y, a.diameter).map_err(input_error)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        println!("{}", serde_json::to_string(&s)?);
    }
    Ok(())
}

//! `slipmap slurm`: write (and submit) a Slurm array job for a sweep and a merge job after it.

use std::fs;
use std::path::{Path, PathBuf};

use clap::Args;
use slipmap_sweep::slurm::SlurmJob;

use crate::cmd::sweep::{load_plan, GridArgs};
use crate::Failure;

#[derive(Args, Debug)]
pub struct SlurmArgs {
    /// Sweep file or built-in name.
    pub sweep: String,
    /// Where the merged diagram.json appears (shards go to DIR/shards/K).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Array tasks (shards), >= 1.
    #[arg(long, default_value_t = 4, value_parser = crate::at_least_one)]
    pub tasks: usize,
    /// CPUs (and --jobs) per task, >= 1.
    #[arg(long, default_value_t = 1, value_parser = crate::at_least_one)]
    pub cpus: usize,
    /// Only write the scripts.
    #[arg(long)]
    pub dry_run: bool,
    #[command(flatten)]
    pub grid: GridArgs,
}

pub fn slurm(a: SlurmArgs) -> Result<(), Failure> {
    let _ = load_plan(&a.sweep, &a.grid)?; // validate before writing anything
    fs::create_dir_all(&a.out)?;
    let out = fs::canonicalize(&a.out)?;
    let exe = std::env::current_exe()?;
    let sweep_arg = if Path::new(&a.sweep).exists() { fs::canonicalize(&a.sweep)?.display().to_string() } else { a.sweep.clone() };
    let grid = a.grid.flags();
    let job = SlurmJob { exe, sweep: sweep_arg, dir: out, tasks: a.tasks, cpus: a.cpus, grid_flags: grid };
    job.write_scripts()?;
    let dir = job.dir.display();
    if a.dry_run {
        println!("wrote {dir}/array.sbatch and {dir}/merge.sbatch");
        return Ok(());
    }
    let (array_id, merge_id) = job.submit()?;
    println!("array job {array_id}, merge job {merge_id}; the diagram will be {dir}/diagram.json");
    Ok(())
}

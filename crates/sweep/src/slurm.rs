//! Slurm: an array job whose task K runs shard K of a sweep, and a merge job after it.

use std::path::{Path, PathBuf};

use crate::error::{IoPath, Result};

/// A sweep split over a Slurm array.
#[derive(Clone, Debug)]
pub struct SlurmJob {
    /// The `slipmap` binary the jobs run.
    pub exe: PathBuf,
    /// The sweep file (absolute) or built-in name.
    pub sweep: String,
    /// Where the merged diagram.json appears; shards go to DIR/shards/K, logs to DIR/logs/.
    pub dir: PathBuf,
    /// Array tasks (shards), >= 1.
    pub tasks: usize,
    /// CPUs (and --jobs) per task, >= 1.
    pub cpus: usize,
    /// The grid flags both jobs pass on (`--fidelity quick --kc …`).
    pub grid_flags: String,
}

/// Why `sbatch` did not take a job.
#[derive(Debug, thiserror::Error)]
pub enum SubmitError {
    #[error("cannot run sbatch (is Slurm installed and SLURM_CONF set?)")]
    NotRunnable(#[source] std::io::Error),
    #[error("sbatch {args}: {stderr}")]
    Refused { args: String, stderr: String },
}

impl SlurmJob {
    /// `array.sbatch`: task K runs shard K/N.
    pub fn array_script(&self) -> String {
        let (exe, dir, sweep, grid) = (self.exe.display(), self.dir.display(), &self.sweep, &self.grid_flags);
        format!(
            "#!/bin/bash\n#SBATCH --job-name=slipmap-sweep\n#SBATCH --array=0-{last}\n#SBATCH --cpus-per-task={cpus}\n#SBATCH --chdir={dir}\n#SBATCH --output={dir}/logs/shard-%a.out\n\
             set -euo pipefail\n\
             {exe} sweep {sweep} --out {dir}/shards/$SLURM_ARRAY_TASK_ID --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT --jobs {cpus} {grid} --quiet\n",
            last = self.tasks - 1,
            cpus = self.cpus,
        )
    }

    /// `merge.sbatch`: joins the shards into DIR/diagram.json and draws it.
    pub fn merge_script(&self) -> String {
        let (exe, dir, sweep, grid) = (self.exe.display(), self.dir.display(), &self.sweep, &self.grid_flags);
        let shards: Vec<String> = (0..self.tasks).map(|k| format!("{dir}/shards/{k}")).collect();
        format!(
            "#!/bin/bash\n#SBATCH --job-name=slipmap-merge\n#SBATCH --chdir={dir}\n#SBATCH --output={dir}/logs/merge.out\n\
             set -euo pipefail\n\
             {exe} merge --out {dir} --sweep {sweep} {grid} --plot {}\n",
            shards.join(" ")
        )
    }

    fn script_path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Write DIR/array.sbatch and DIR/merge.sbatch (and DIR/logs/).
    pub fn write_scripts(&self) -> Result<()> {
        let logs = self.dir.join("logs");
        std::fs::create_dir_all(&logs).creating(&logs)?;
        for (name, text) in [("array.sbatch", self.array_script()), ("merge.sbatch", self.merge_script())] {
            let p = self.script_path(name);
            std::fs::write(&p, text).writing(&p)?;
        }
        Ok(())
    }

    /// Submit both (the merge after the array has succeeded); returns (array job id, merge job id).
    pub fn submit(&self) -> Result<(String, String), SubmitError> {
        let array = self.script_path("array.sbatch");
        let merge = self.script_path("merge.sbatch");
        let array_id = sbatch(&["--parsable".into(), path_arg(&array)])?;
        let merge_id = sbatch(&["--parsable".into(), format!("--dependency=afterok:{array_id}"), path_arg(&merge)])?;
        Ok((array_id, merge_id))
    }
}

fn path_arg(p: &Path) -> String {
    p.display().to_string()
}

fn sbatch(args: &[String]) -> Result<String, SubmitError> {
    let o = std::process::Command::new("sbatch").args(args).output().map_err(SubmitError::NotRunnable)?;
    if !o.status.success() {
        return Err(SubmitError::Refused { args: args.join(" "), stderr: String::from_utf8_lossy(&o.stderr).trim().to_string() });
    }
    Ok(String::from_utf8_lossy(&o.stdout).trim().split(';').next().unwrap_or("").to_string())
}

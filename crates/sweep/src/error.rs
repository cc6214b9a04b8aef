//! The sweep library's errors: each names the file or folder, the value and what is accepted.

use std::path::PathBuf;

pub use crate::sweep_plan::SweepError;

/// Everything that can go wrong while running, storing or reading a sweep.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A sweep file or plan that is not accepted.
    #[error(transparent)]
    Plan(#[from] SweepError),
    #[error("cannot create {}", path.display())]
    Create { path: PathBuf, #[source] source: std::io::Error },
    #[error("cannot read {}", path.display())]
    Read { path: PathBuf, #[source] source: std::io::Error },
    #[error("cannot write {}", path.display())]
    Write { path: PathBuf, #[source] source: std::io::Error },
    #[error("cannot rename to {}", path.display())]
    Rename { path: PathBuf, #[source] source: std::io::Error },
    #[error("cannot copy {} to {}", from.display(), to.display())]
    Copy { from: PathBuf, to: PathBuf, #[source] source: std::io::Error },
    /// A file that is not the JSON it should be (`what`: "a slipmap diagram", "a sweep's plan.json").
    #[error("{} is not {what}", path.display())]
    NotJson { path: PathBuf, what: &'static str, #[source] source: serde_json::Error },
    /// The output folder already holds the cells of another sweep.
    #[error("{} holds the cells of sweep {found}, not {wanted}: choose another --out or remove it", dir.display())]
    OtherSweep { dir: PathBuf, found: String, wanted: String },
    /// The engine refused a cell's scene or stopped while preparing its packing.
    #[error("{0}")]
    Engine(String),
    /// One cell failed; `source` says how.
    #[error("cell K_c = {kc}, rate = {rate} d/s, seed {seed}")]
    Cell { kc: String, rate: f64, seed: u64, #[source] source: Box<Error> },
    /// A folder whose plan needs cells it does not hold (or holds from another engine), e.g. a seed
    /// that new labels make an ensemble want.
    #[error("{}: the ensembles of {missing} of {points} point(s) of its plan.json need cells that are missing or from another engine version: rerun the sweep (it relabels as it goes and runs only the missing seeds)", dir.display())]
    Incomplete { dir: PathBuf, missing: usize, points: usize },
    #[error("cell {0} missing after the run")]
    MissingAfterRun(String),
    #[error("cannot start the worker threads: {0}")]
    Threads(String),
    #[error("cannot serialise {what}: {source}")]
    Serialise { what: &'static str, #[source] source: serde_json::Error },
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// `io::Error` → [`Error`] with the path it was about.
pub(crate) trait IoPath<T> {
    fn reading(self, path: &std::path::Path) -> Result<T>;
    fn writing(self, path: &std::path::Path) -> Result<T>;
    fn creating(self, path: &std::path::Path) -> Result<T>;
}

impl<T> IoPath<T> for std::io::Result<T> {
    fn reading(self, path: &std::path::Path) -> Result<T> {
        self.map_err(|source| Error::Read { path: path.into(), source })
    }
    fn writing(self, path: &std::path::Path) -> Result<T> {
        self.map_err(|source| Error::Write { path: path.into(), source })
    }
    fn creating(self, path: &std::path::Path) -> Result<T> {
        self.map_err(|source| Error::Create { path: path.into(), source })
    }
}

//! slipmap-studies: the studies that check and calibrate the simulation and its sweeps.
//!
//! - [`accuracy`]: what accuracy costs, one numerical knob at a time (a work-precision study);
//! - [`stopping`]: how long a run must be before its label stops changing; calibrates
//!   [`slipmap_sweep::SWEEP_HOLD`] on odd seeds and scores it on even ones;
//! - [`claims`]: the paper's claims checked against the figures' diagrams;
//! - [`stats`]: the signal statistics compared with the LAMMPS twin (statistics, not trajectories).
//!
//! Each study takes plain options, writes its JSON and Markdown, and returns what its plot needs
//! (the `slipmap-plot` crate draws it); nothing here prints.
//!
//! ```
//! use slipmap_studies::stats;
//! // A sawtooth: rises for 0.9 s, drops by 1 dyn in 0.1 s; 20 cycles at 100 rows/s.
//! let t: Vec<f64> = (0..2000).map(|k| k as f64 * 0.01).collect();
//! let f: Vec<f64> = t.iter().map(|t| { let p = t % 1.0; if p < 0.9 { p / 0.9 } else { (1.0 - p) / 0.1 } }).collect();
//! let fy = vec![10.0; t.len()];
//! let y = vec![1.0; t.len()];
//! let s = stats::compute(&t, &f, &fy, &y, 0.02).unwrap();
//! assert!((s.psd_peak_period_s - 1.0).abs() < 0.1);
//! assert!((s.median_interval_s - 1.0).abs() < 0.05);
//! ```

use std::path::Path;

pub mod accuracy;
pub mod claims;
pub mod stats;
pub mod stopping;

/// What a study can fail on.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// Options or an input file that is not accepted (the message names it and what would be).
    #[error("{0}")]
    Invalid(String),
    /// A scene the study builds that the engine refuses.
    #[error(transparent)]
    Scene(#[from] slipmap_engine::SceneError),
    /// The sweep runner or its store.
    #[error(transparent)]
    Sweep(#[from] slipmap_sweep::Error),
    /// A run that could not be set up.
    #[error("{0}")]
    Run(String),
}

/// A study's JSON file (for `--replot`).
fn read_json(path: &Path) -> Result<serde_json::Value, StudyError> {
    let text = std::fs::read_to_string(path).map_err(|e| StudyError::Invalid(format!("{}: cannot read: {e}", path.display())))?;
    serde_json::from_str(&text).map_err(|e| StudyError::Invalid(format!("{}: {e}", path.display())))
}

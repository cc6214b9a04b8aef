//! slipmap-sweep: K_c × shear-rate sweeps of the sheared disk cell, as a library.
//!
//! A sweep file ([`SweepFile`], TOML) becomes a validated [`SweepPlan`]: one [`Point`] per
//! (K_c, rate), whose diagram cell is an [`ensemble`] of seeds, each seed one [`Cell`] (a resolved
//! scene with its content hash). The [`runner`] simulates the cells not yet in the [`Store`] (the
//! content-addressed output folder) in parallel, each stopping early once its streaming label has
//! held if the fidelity asks ([`stopping`]), and grows each point's ensemble seed by seed while its
//! majority is undecided. A cell's [`CellRecord`] carries the labels of both forces and its two
//! [`key`]s: what the signal depends on (its hash names the cell) and what the labels depend on,
//! so a classifier change relabels and never re-simulates. The [`Diagram`] is one cell per point
//! in canonical order (majority, agreement, every seed's labels), byte-identical whatever the
//! thread count or shard split. [`slurm`] writes the array and merge jobs; [`lock`] keeps two
//! processes out of one folder. Nothing here prints: progress goes through [`runner::Progress`],
//! errors are typed ([`Error`]) and name the file, field, value and what is accepted.
//!
//! ```no_run
//! use slipmap_sweep::{diagram, lock, runner, GridOverride, Labeller, Store, SweepFile, SweepPlan, BUILTIN};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // Plan: the built-in figure 1 sweep at quick fidelity, on two K_c values only.
//! let text = BUILTIN.iter().find(|(name, _)| *name == "fig1").unwrap().1;
//! let file = SweepFile::from_str(text, "fig1")?;
//! let grid = GridOverride { kc: Some(vec!["10".parse()?, "inf".parse()?]), ..Default::default() };
//! let plan = SweepPlan::new(file, "fig1", "quick", &grid)?;
//!
//! // Store and lock: one process per folder.
//! let store = Store::new("results/fig1-small");
//! let _lock = lock::lock_folder(&store.dir)?;
//!
//! // Ensembles of seeds per point, two threads, the default classifier, no progress shown. A
//! // rerun simulates nothing; after a classifier change it only relabels the stored signals.
//! let labeller = Labeller::default();
//! let run = runner::run_ensembles(&plan, &plan.points, &store, 2, &labeller, &())?;
//!
//! // Diagram: diagram.json beside the cells.
//! let d = diagram::diagram(&plan, &run.ensembles, &labeller);
//! diagram::write_diagram(&store.dir, &d)?;
//!
//! // Slurm: the same sweep as an 8-task array job and its merge.
//! let job = slipmap_sweep::slurm::SlurmJob {
//!     exe: "/usr/local/bin/slipmap".into(),
//!     sweep: "fig1".into(),
//!     dir: "/scratch/fig1".into(),
//!     tasks: 8,
//!     cpus: 4,
//!     grid_flags: "--fidelity quick".into(),
//! };
//! assert!(job.array_script().contains("--array=0-7"));
//! # Ok(())
//! # }
//! ```

pub mod atomic;
pub mod cell;
pub mod diagram;
pub mod ensemble;
pub mod error;
pub mod key;
pub mod lock;
pub mod runner;
pub mod slurm;
pub mod stopping;
pub mod store;
pub mod sweep_plan;

pub use cell::{CellRecord, GuardStop, RunStatus};
pub use diagram::{Diagram, DiagramCell, DiagramHead, SeedLabel};
pub use ensemble::{CellRegion, EnsembleRule, Tally};
pub use runner::{Ensemble, EnsemblesRun};
pub use error::{Error, Result};
pub use key::{Bandwidth, CellKey, ClassifierId, LabelKey, Labeller, SimulationKey, SENSOR_BANDWIDTH};
pub use stopping::{HoldRule, SWEEP_HOLD};
pub use store::{relabel, PlanFile, PlanPoint, Store};
pub use sweep_plan::{Cell, Fidelity, GridOverride, Point, SignalChoice, SweepError, SweepFile, SweepPlan, BUILTIN};

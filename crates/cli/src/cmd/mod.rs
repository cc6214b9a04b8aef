//! One module per subcommand.

pub mod accuracy;
pub mod classify;
pub mod diff;
pub mod export_lammps;
pub mod figures;
pub mod merge;
pub mod plot;
pub mod preflight;
pub mod preset;
pub mod relabel;
pub mod run;
pub mod slurm;
pub mod stats;
pub mod stopping;
pub mod sweep;

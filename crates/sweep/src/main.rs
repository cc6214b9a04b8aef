//! `slipmap`: simulate the sheared disk cell of Pozo & Olivi-Tran, classify its signal, sweep.
//!
//! Exit codes: 0 success; 1 a run failed while stepping (the guard stopped it); 2 bad input
//! (unreadable or invalid scene, sweep or signal, refused by the pre-flight, bad flag); 3 `diff`
//! found cells whose region changed.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod accuracy;
mod atomic;
mod claims;
mod cli_classify;
mod cli_run;
mod cli_sweep;
mod frames;
mod plan;
mod plot;
mod runner;
mod scene_args;
mod stats;
mod stopping;

#[derive(Parser)]
#[command(name = "slipmap", version, about = "Stick-slip phase diagrams of a sheared 2D disk cell (Pozo & Olivi-Tran)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Prepare a packing and shear it; writes DIR/signal.csv and DIR/run.json.
    Run(cli_run::RunArgs),
    /// Classify one saved signal into the paper's regions I-V (or undetermined), with the reasons.
    Classify(cli_classify::ClassifyArgs),
    /// Run a sweep (K_c × rate × seed cells) in parallel, resumably: DIR/cells/, DIR/diagram.json.
    Sweep(cli_sweep::SweepArgs),
    /// Join shard outputs into one diagram.json, identical to an unsharded run.
    Merge(cli_sweep::MergeArgs),
    /// Draw a sweep's diagram as PNG and SVG.
    Plot(cli_sweep::PlotArgs),
    /// Run the four built-in sweeps and draw figures 1-5 and the claims table.
    Figures(cli_sweep::FiguresArgs),
    /// Report cells whose region changed between two diagrams (exit code 3 when any did).
    Diff(cli_sweep::DiffArgs),
    /// Write (and submit) a Slurm array job for a sweep and a merge job after it.
    Slurm(cli_sweep::SlurmArgs),
    /// Print the pre-flight of a scene (overlaps, contact time, dt, steps, cost) without running.
    Preflight(cli_run::PreflightArgs),
    /// Print a built-in preset as a complete, commented scene file.
    Preset(cli_run::PresetArgs),
    /// Write a LAMMPS input for a scene (no blades, no cohesion) to run the same cell there.
    ExportLammps(cli_run::ExportArgs),
    /// Statistics of a signal (slipmap signal.csv or the LAMMPS twin's force file), for comparisons.
    Stats(stats::StatsArgs),
    /// Work-precision study: error of μ_eff, σ, event statistics and label against wall time, per knob.
    Accuracy(accuracy::AccuracyArgs),
    /// How long a run must be before its label stops changing; calibrates the sweeps' stopping rule.
    Stopping(stopping::StoppingArgs),
}

/// An error with the exit code it should give.
pub struct Failure {
    pub code: u8,
    pub error: anyhow::Error,
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure { code: 1, error: e.into() }
    }
}

/// Bad input: exit code 2.
pub fn input_error(e: impl Into<anyhow::Error>) -> Failure {
    Failure { code: 2, error: e.into() }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Run(a) => cli_run::run(a),
        Command::Classify(a) => cli_classify::run(a),
        Command::Sweep(a) => cli_sweep::sweep(a),
        Command::Merge(a) => cli_sweep::merge(a),
        Command::Plot(a) => cli_sweep::plot(a),
        Command::Figures(a) => cli_sweep::figures(a),
        Command::Diff(a) => cli_sweep::diff(a),
        Command::Slurm(a) => cli_sweep::slurm(a),
        Command::Preflight(a) => cli_run::preflight(a),
        Command::Preset(a) => cli_run::preset(a),
        Command::ExportLammps(a) => cli_run::export_lammps(a),
        Command::Stats(a) => stats::stats(a),
        Command::Accuracy(a) => accuracy::run(a),
        Command::Stopping(a) => stopping::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {:#}", f.error);
            ExitCode::from(f.code)
        }
    }
}

//! `slipmap`: simulate the sheared disk cell of Pozo & Olivi-Tran, classify its signal, sweep.
//!
//! Exit codes: 0 success; 1 a run failed while stepping (the guard stopped it); 2 bad input
//! (unreadable or invalid scene, refused by the pre-flight, bad flag).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cli_classify;
mod cli_run;
mod frames;
mod scene_args;
mod stats;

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
    /// Print the pre-flight of a scene (overlaps, contact time, dt, steps, cost) without running.
    Preflight(cli_run::PreflightArgs),
    /// Print a built-in preset as a complete, commented scene file.
    Preset(cli_run::PresetArgs),
    /// Write a LAMMPS input for a scene (no blades, no cohesion) to run the same cell there.
    ExportLammps(cli_run::ExportArgs),
    /// Statistics of a signal (slipmap signal.csv or the LAMMPS twin's force file), for comparisons.
    Stats(stats::StatsArgs),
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
        Command::Preflight(a) => cli_run::preflight(a),
        Command::Preset(a) => cli_run::preset(a),
        Command::ExportLammps(a) => cli_run::export_lammps(a),
        Command::Stats(a) => stats::stats(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {:#}", f.error);
            ExitCode::from(f.code)
        }
    }
}

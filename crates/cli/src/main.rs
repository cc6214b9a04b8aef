//! `slipmap`: simulate the sheared disk cell of Pozo & Olivi-Tran, classify its signal, sweep.
//!
//! Exit codes: 0 success; 1 a run failed while stepping (the guard stopped it); 2 bad input
//! (unreadable or invalid scene, sweep or signal, refused by the pre-flight, bad flag, output
//! folder in use or not writable); 3 `diff` found cells whose region changed.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// The exit codes, shown under every subcommand's help (a macro so `concat!` can use it).
macro_rules! exit_codes {
    () => {
        "Exit codes: 0 success; 1 a run failed while stepping (the guard stopped it); 2 bad input or \
         usage (unreadable or invalid scene, sweep or signal, refused by the pre-flight, bad flag, output \
         folder in use or not writable); 3 `diff` found cells whose region changed."
    };
}

/// One example per subcommand, then the exit codes.
macro_rules! example {
    ($e:literal) => {
        concat!("Example:\n  ", $e, "\n\n", exit_codes!())
    };
}

mod cmd;
mod frames;
mod progress;
mod provenance;
mod scene_args;

use cmd::*;

#[derive(Parser)]
#[command(name = "slipmap", version, about = "Stick-slip phase diagrams of a sheared 2D disk cell (Pozo & Olivi-Tran)", after_help = exit_codes!())]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Prepare a packing and shear it; writes DIR/signal.csv and DIR/run.json.
    #[command(after_help = example!("slipmap run --kc 10 --rate 2 --duration 5 --out runs/k10"))]
    Run(run::RunArgs),
    /// Classify saved signals into the paper's regions I-V (or undetermined), with the reasons.
    #[command(after_help = example!("slipmap classify runs/k10/signal.csv --plot runs/k10/why.png"))]
    Classify(classify::ClassifyArgs),
    /// Run a sweep (K_c × rate × seed cells) in parallel, resumably: DIR/cells/, DIR/diagram.json.
    #[command(after_help = example!("slipmap sweep fig1 --out results/fig1 --jobs 2 --plot"))]
    Sweep(sweep::SweepArgs),
    /// Join shard outputs into one diagram.json, identical to an unsharded run.
    #[command(after_help = example!("slipmap merge --out big big/shards/0 big/shards/1 --plot"))]
    Merge(merge::MergeArgs),
    /// Reclassify a sweep folder's stored signals with the current classifier; rewrite labels and diagram.json.
    #[command(after_help = example!("slipmap relabel results/fig1"))]
    Relabel(relabel::RelabelArgs),
    /// Draw a sweep's diagram as PNG and SVG.
    #[command(after_help = example!("slipmap plot results/fig1"))]
    Plot(plot::PlotArgs),
    /// Run the four built-in sweeps and draw figures 1-5 and the claims table.
    #[command(after_help = example!("slipmap figures --fidelity quick --out results --jobs 2"))]
    Figures(figures::FiguresArgs),
    /// Report cells whose region changed between two diagrams (exit code 3 when any did).
    #[command(after_help = example!("slipmap diff results/nightly/2026-01-01 results/nightly/2026-01-02"))]
    Diff(diff::DiffArgs),
    /// Write (and submit) a Slurm array job for a sweep and a merge job after it.
    #[command(after_help = example!("slipmap slurm nightly --out /scratch/nightly --tasks 8 --cpus 4 --dry-run"))]
    Slurm(slurm::SlurmArgs),
    /// Print the pre-flight of a scene (overlaps, contact time, dt, steps, cost) without running.
    #[command(after_help = example!("slipmap preflight --preset paper --kc 1000 --duration 60"))]
    Preflight(preflight::PreflightArgs),
    /// Print a built-in preset as a complete scene file, every key with its unit and meaning.
    #[command(after_help = example!("slipmap preset anchor > my-scene.toml"))]
    Preset(preset::PresetArgs),
    /// Write a LAMMPS input for a scene (no blades, no cohesion) to run the same cell there.
    #[command(after_help = example!("slipmap export-lammps --preset anchor --kc 10 --rate 2 --out cell.in"))]
    ExportLammps(export_lammps::ExportArgs),
    /// Statistics of a signal (slipmap signal.csv or the LAMMPS twin's force file), for comparisons.
    #[command(after_help = example!("slipmap stats runs/k10/signal.csv --json"))]
    Stats(stats::StatsArgs),
    /// Work-precision study: error of μ_eff, σ, event statistics and label against wall time, per knob.
    #[command(after_help = example!("slipmap accuracy --seeds 3 --duration 8 --out results/accuracy"))]
    Accuracy(accuracy::AccuracyArgs),
    /// How long a run must be before its label stops changing; calibrates the sweeps' stopping rule.
    #[command(after_help = example!("slipmap stopping --seeds 10 --out results/stopping"))]
    Stopping(stopping::StoppingArgs),
}

/// A count flag that must be at least 1 (`--jobs`, `--cpus`, `--tasks`): 0 is refused by clap
/// (exit code 2) rather than silently meaning something else.
pub fn at_least_one(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("expected a whole number >= 1 (0 would run nothing)".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("expected a whole number >= 1: {e}")),
    }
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

/// Lock an output folder (`slipmap_sweep::lock`); a folder in use or unusable is bad input, and a
/// stale lock taken over is told.
pub fn lock_folder(dir: &std::path::Path) -> Result<slipmap_sweep::lock::FolderLock, Failure> {
    let lock = slipmap_sweep::lock::lock_folder(dir).map_err(input_error)?;
    if let Some((pid, cmd)) = lock.stale() {
        eprintln!("note: {}: taking over a stale lock left by process {pid} ({cmd}), which ended without releasing it", dir.display());
    }
    Ok(lock)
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
        Command::Run(a) => run::run(a),
        Command::Classify(a) => classify::run(a),
        Command::Sweep(a) => sweep::sweep(a),
        Command::Merge(a) => merge::merge(a),
        Command::Relabel(a) => relabel::relabel(a),
        Command::Plot(a) => plot::plot(a),
        Command::Figures(a) => figures::figures(a),
        Command::Diff(a) => diff::diff(a),
        Command::Slurm(a) => slurm::slurm(a),
        Command::Preflight(a) => preflight::preflight(a),
        Command::Preset(a) => preset::preset(a),
        Command::ExportLammps(a) => export_lammps::export_lammps(a),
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

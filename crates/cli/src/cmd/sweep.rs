//! `slipmap sweep`: run a sweep's cells (resumably) into DIR/cells/ and write DIR/diagram.json;
//! also the grid flags and sweep loading the other sweep commands share.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::anyhow;
use clap::Args;
use slipmap_sweep::sweep_plan::parse_shard;
use slipmap_sweep::{diagram, runner, Cell, GridOverride, Labeller, PlanFile, Point, SignalChoice, Store, SweepFile, SweepPlan, BUILTIN};

use crate::{input_error, Failure};

#[derive(Args, Debug, Clone)]
pub struct GridArgs {
    /// Fidelity level defined in the sweep file: quick or full.
    #[arg(long, default_value = "quick")]
    pub fidelity: String,
    /// Replace the grid's K_c values (g/s², comma-separated, `inf` allowed).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub kc: Option<Vec<String>>,
    /// Replace the grid's shear rates (d/s, comma-separated).
    #[arg(long, value_name = "LIST", value_delimiter = ',', allow_negative_numbers = true)]
    pub rates: Option<Vec<f64>>,
    #[command(flatten)]
    pub seeds: SeedArgs,
    /// Which signal the diagram classifies: grains (the grains' force, the paper's), grains-lowpass
    /// (it through the sensor's bandwidth) or spring; every cell keeps all three labels.
    #[arg(long, value_name = "grains|grains-lowpass|spring")]
    pub signal: Option<String>,
}

/// How many seeds a cell runs, from which base (crate `slipmap_sweep::ensemble`).
#[derive(Args, Debug, Clone, Default)]
pub struct SeedArgs {
    /// Seeds every cell runs (n₀, overrides the fidelity's): seeds B+1 … B+N.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub seeds: Option<u64>,
    /// Seeds a cell may grow to while its majority is undecided (overrides the fidelity's; at
    /// least --seeds; equal to it for a fixed ensemble).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub max_seeds: Option<u64>,
    /// Seeds are B+1, B+2, … (default 0: seed 1 first); two runs whose B differ by at least the
    /// cap use disjoint seed sets.
    #[arg(long, value_name = "B")]
    pub seed_base: Option<u64>,
}

impl GridArgs {
    pub fn overrides(&self) -> Result<GridOverride, Failure> {
        let kc = match &self.kc {
            None => None,
            Some(v) => Some(
                v.iter().map(|s| crate::scene_args::parse_kc(s)).collect::<Result<Vec<_>, _>>()?,
            ),
        };
        let signal = self.signal.as_deref().map(SignalChoice::parse).transpose().map_err(|e| input_error(anyhow!(e)))?;
        Ok(GridOverride { kc, rates: self.rates.clone(), seeds: self.seeds.seeds, max_seeds: self.seeds.max_seeds, seed_base: self.seeds.seed_base, signal })
    }

    /// The flags that give the same plan again (for the Slurm jobs).
    pub fn flags(&self) -> String {
        let mut f = format!("--fidelity {}", self.fidelity);
        if let Some(k) = &self.kc {
            f += &format!(" --kc {}", k.join(","));
        }
        if let Some(r) = &self.rates {
            f += &format!(" --rates {}", r.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(","));
        }
        for (flag, v) in [("--seeds", self.seeds.seeds), ("--max-seeds", self.seeds.max_seeds), ("--seed-base", self.seeds.seed_base)] {
            if let Some(v) = v {
                f += &format!(" {flag} {v}");
            }
        }
        if let Some(s) = &self.signal {
            f += &format!(" --signal {s}");
        }
        f
    }
}

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Sweep file (TOML), or the name of a built-in sweep (fig1 … fig4, nightly).
    pub sweep: String,
    /// Output folder: cells/, packings/, diagram.json (not needed with --dry-run, which writes
    /// nothing).
    #[arg(long, value_name = "DIR", required_unless_present = "dry_run")]
    pub out: Option<PathBuf>,
    /// Cells run in parallel (threads), >= 1.
    #[arg(long, default_value_t = 2, value_parser = crate::at_least_one)]
    pub jobs: usize,
    /// Run only shard K of N (K from 0 to N-1): every N-th cell, starting at K.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    #[command(flatten)]
    pub grid: GridArgs,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Also draw DIR/<name>.png and .svg.
    #[arg(long)]
    pub plot: bool,
    /// List the cells with their planned length and the estimated cost (with the adaptive seeds'
    /// and the refinement's worst case), and run nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Rounds of boundary refinement: each adds the log-midpoint rate between neighbouring cells of
    /// a K_c row whose majorities differ (not with --shard: it needs every cell's majority).
    #[arg(long, value_name = "R", default_value_t = 0)]
    pub refine: usize,
}

pub fn load_plan(sweep: &str, grid: &GridArgs) -> Result<SweepPlan, Failure> {
    load_plan_under(sweep, grid, None)
}

/// `load_plan`, with the sweep's scene preset replaced by `preset` when given (`figures --preset`):
/// the same grid and overrides under another reading of the paper's parameters (PHYSICS.md §4).
/// A file named like a built-in sweep is read instead of it (a user's own `fig1`); a folder never
/// is: `slipmap sweep fig1 --out fig1`, run twice from one place, finds its own output folder
/// `fig1` there, which is no sweep file.
pub fn load_plan_under(sweep: &str, grid: &GridArgs, preset: Option<&str>) -> Result<SweepPlan, Failure> {
    let path = Path::new(sweep);
    let builtin = BUILTIN.iter().find(|(n, _)| *n == sweep);
    let names = || BUILTIN.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ");
    let (mut file, origin) = match builtin {
        Some((n, text)) if !path.is_file() => {
            (SweepFile::from_str(text, &format!("built-in sweep {n}")).map_err(input_error)?, format!("built-in sweep {n}"))
        }
        _ if path.is_dir() => {
            return Err(input_error(anyhow!(
                "{sweep}: a folder, not a sweep file (a TOML file such as sweeps/fig1.toml) nor a built-in sweep; built-in: {}",
                names()
            )));
        }
        _ if !path.exists() => {
            return Err(input_error(anyhow!("{sweep}: no such sweep file, and not a built-in sweep; built-in: {}", names())));
        }
        _ => (SweepFile::from_path(path).map_err(input_error)?, sweep.to_string()),
    };
    if let Some(name) = preset {
        let names = slipmap_engine::scene::preset_names();
        if !names.contains(&name) {
            return Err(input_error(anyhow!("--preset {name}: not a built-in preset; built-in: {}", names.join(", "))));
        }
        file.scene.insert("preset".into(), toml::Value::String(name.into()));
        file.title = format!("{} (preset {name})", file.title);
    }
    SweepPlan::new(file, &origin, &grid.fidelity, &grid.overrides()?).map_err(input_error)
}

pub fn sweep(a: SweepArgs) -> Result<(), Failure> {
    let mut plan = load_plan(&a.sweep, &a.grid)?;
    let shard = a.shard.as_deref().map(parse_shard).transpose().map_err(|e| input_error(anyhow!(e)))?;
    if shard.is_some() && a.refine > 0 {
        return Err(input_error(anyhow!(
            "--refine {} with --shard: refinement needs every cell's majority; merge the shards, then run `slipmap sweep … --out MERGED --refine {}` (it reuses every stored cell)",
            a.refine,
            a.refine
        )));
    }
    let points = match shard {
        Some((k, n)) => plan.shard(k, n),
        None => plan.points.clone(),
    };
    if a.dry_run {
        print_dry_run(&plan, &points, a.jobs, a.refine);
        return Ok(());
    }
    // clap asks for --out unless --dry-run; this is the same rule for a caller that skipped it.
    let Some(out) = a.out.clone() else {
        return Err(input_error(anyhow!("--out DIR is required: the folder the cells and diagram.json go to (only --dry-run runs without one)")));
    };
    let store = Store::new(out.clone());
    let estimate: f64 = cells_of(&plan, &points, plan.ensemble.first)?.iter().map(|c| slipmap_engine::preflight(&c.scene, None).estimated_wall_s).sum();
    crate::cmd::run::warn_cost("this sweep (its first seeds, before early stopping)", estimate);
    let _lock = crate::lock_folder(&out)?;
    let t = Instant::now();
    store.claim(&plan).map_err(input_error)?;
    let labeller = Labeller::default();
    let bar = crate::progress::CellBar::new(a.quiet);
    let run = match shard {
        Some(_) => runner::run_ensembles(&plan, &points, &store, a.jobs, &labeller, &bar)?,
        None => runner::run_refined(&mut plan, &store, a.jobs, &labeller, &bar, a.refine)?,
    };
    PlanFile::of(&plan, shard)?.write(&store)?;
    if shard.is_none() {
        let d = diagram::diagram(&plan, &run.ensembles, &labeller);
        diagram::write_diagram(&out, &d)?;
        if a.plot {
            slipmap_plot::diagram::plot_diagram(&d, &out.join(&plan.file.name), Some(kd_of(&plan)))?;
        }
    }
    if !a.quiet {
        summarise(&plan.file.name, &run, t.elapsed().as_secs_f64());
    }
    Ok(())
}

/// The cells of the first `seeds` seeds of `points`.
pub fn cells_of(plan: &SweepPlan, points: &[Point], seeds: u64) -> Result<Vec<Cell>, Failure> {
    let mut cells = Vec::new();
    for p in points {
        for i in 0..seeds {
            cells.push(plan.cell(p.kc, p.rate, plan.ensemble.seed(i)).map_err(input_error)?);
        }
    }
    Ok(cells)
}

/// `--dry-run`: the first seeds' cells with their planned length and estimated cost, and the
/// worst case of the adaptive seeds (every cell grown to its cap) and of the refinement (every
/// neighbouring pair of a row differing, every round).
pub fn print_dry_run(plan: &SweepPlan, points: &[Point], jobs: usize, refine: usize) {
    let e = &plan.ensemble;
    let cost = |c: &Cell| slipmap_engine::preflight(&c.scene, None).estimated_wall_s;
    let Ok(first) = cells_of(plan, points, e.first) else { return };
    println!(
        "{}: {} points × {} seed(s) (seeds {}…{}, up to {} while undecided), {} fidelity",
        plan.file.name,
        points.len(),
        e.first,
        e.seed(0),
        e.seed(e.first - 1),
        e.cap,
        plan.fidelity_name
    );
    println!("{:>10} {:>9} {:>5} {:>10} {:>10} {:>10}", "K_c g/s²", "rate d/s", "seed", "shear s", "discard s", "est. s");
    let mut total = 0.0;
    for c in &first {
        total += cost(c);
        println!("{:>10} {:>9} {:>5} {:>10.1} {:>10.1} {:>10.1}", c.kc.to_string(), c.rate, c.seed, c.scene.run.duration_s, c.discard_s, cost(c));
    }
    // A cell's seeds differ only in the packing: each extra seed costs what its first one does.
    let per_seed: f64 = total / e.first as f64;
    let worst = per_seed * e.cap as f64;
    println!(
        "estimated {total:.0} core-seconds for the first seeds ({:.0} s on {jobs} job(s)); worst case with every cell grown to {} seeds: {worst:.0} core-seconds ({:.0} s); before early stopping; packings are shared, so fewer preparations run",
        total / jobs as f64,
        e.cap,
        worst / jobs as f64
    );
    if refine > 0 {
        // Each round can at most fill every gap of every row: a row of n rates grows to 2n − 1.
        let mut rows: std::collections::BTreeMap<String, usize> = std::collections::BTreeMap::new();
        for p in points {
            *rows.entry(p.kc.to_string()).or_default() += 1;
        }
        let after: usize = rows.values().map(|&n| (0..refine).fold(n, |m, _| 2 * m - 1)).sum();
        let added = after - points.len();
        println!(
            "--refine {refine}: at most {added} refined cells, each at most {} seeds; refined cells cost about what their neighbours do: worst case {:.0} core-seconds more ({:.0} s)",
            e.cap,
            worst / points.len().max(1) as f64 * added as f64,
            worst / points.len().max(1) as f64 * added as f64 / jobs as f64
        );
    }
}

/// The run's one-line summary on stderr.
pub fn summarise(name: &str, run: &slipmap_sweep::EnsemblesRun, wall_s: f64) {
    let records: Vec<&slipmap_sweep::CellRecord> = run.ensembles.iter().flat_map(|e| &e.records).collect();
    let planned: f64 = records.iter().map(|r| r.planned_s).sum();
    let simulated: f64 = records.iter().map(|r| r.sim_time_s).sum();
    if run.relabelled > 0 {
        eprintln!("{name}: {} stored cell(s) relabelled by the current classifier", run.relabelled);
    }
    // Shorter than planned for two reasons that must not be confused: the hold rule's early stop
    // (a saving) and the guard's stop (a failed run, its labels undetermined).
    let held = records.iter().filter(|r| r.stopped_early && r.status == slipmap_sweep::RunStatus::Ok).count();
    let guarded = records.iter().filter(|r| r.status == slipmap_sweep::RunStatus::Failed).count();
    eprintln!(
        "{name}: {} points, {} seed cells ({} simulated now) in {} round(s), {wall_s:.1} s wall; {:.0} s simulated of {:.0} s planned \
         ({held} cell(s) stopped early by the hold rule, {guarded} stopped by the guard)",
        run.ensembles.len(),
        records.len(),
        run.simulated,
        run.rounds,
        simulated,
        planned,
    );
}

/// K_d of the springs-in-series overlay (PHYSICS.md §6): K_b1/(m n), n = 13 with blades.
pub fn kd_of(plan: &SweepPlan) -> f64 {
    let s = &plan.base;
    let y = s.contact.paper.young_g_cm_s2 + if s.cohesion.enabled { s.cohesion.k_g_cm_s2 } else { 0.0 };
    let rows = if s.cover.blades { 13.0 } else { 18.0 };
    y * s.cell.diameter_cm / (s.cell.disks_per_row as f64 * rows)
}


//! `slipmap sweep`: run a sweep's cells (resumably) into DIR/cells/ and write DIR/diagram.json;
//! also the grid flags and sweep loading the other sweep commands share.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::anyhow;
use clap::Args;
use slipmap_sweep::sweep_plan::parse_shard;
use slipmap_sweep::{diagram, runner, GridOverride, Labeller, PlanFile, SignalChoice, Store, SweepFile, SweepPlan, BUILTIN};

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
    /// Packing seeds per cell (overrides the fidelity's).
    #[arg(long, value_name = "N")]
    pub seeds: Option<u64>,
    /// Which force the diagram classifies: grains (default, the paper's) or spring.
    #[arg(long, value_name = "grains|spring")]
    pub signal: Option<String>,
}

impl GridArgs {
    pub fn overrides(&self) -> Result<GridOverride, Failure> {
        let kc = match &self.kc {
            None => None,
            Some(v) => Some(
                v.iter().map(|s| crate::scene_args::parse_kc(s)).collect::<Result<Vec<_>, _>>()?,
            ),
        };
        let signal = match self.signal.as_deref() {
            None => None,
            Some("grains") => Some(SignalChoice::Grains),
            Some("spring") => Some(SignalChoice::Spring),
            Some(o) => return Err(input_error(anyhow!("--signal {o}: expected grains or spring"))),
        };
        Ok(GridOverride { kc, rates: self.rates.clone(), seeds: self.seeds, signal })
    }
}

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Sweep file (TOML), or the name of a built-in sweep (fig1 … fig4, nightly).
    pub sweep: String,
    /// Output folder: cells/, packings/, diagram.json.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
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
    /// List the cells with their planned length and the estimated cost, and run nothing.
    #[arg(long)]
    pub dry_run: bool,
}

pub fn load_plan(sweep: &str, grid: &GridArgs) -> Result<SweepPlan, Failure> {
    load_plan_under(sweep, grid, None)
}

/// `load_plan`, with the sweep's scene preset replaced by `preset` when given (`figures --preset`):
/// the same grid and overrides under another reading of the paper's parameters (PHYSICS.md §4).
pub fn load_plan_under(sweep: &str, grid: &GridArgs, preset: Option<&str>) -> Result<SweepPlan, Failure> {
    let (mut file, origin) = match BUILTIN.iter().find(|(n, _)| *n == sweep) {
        Some((n, text)) if !Path::new(sweep).exists() => {
            (SweepFile::from_str(text, &format!("built-in sweep {n}")).map_err(input_error)?, format!("built-in sweep {n}"))
        }
        _ if !Path::new(sweep).exists() => {
            let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
            return Err(input_error(anyhow!(
                "{sweep}: no such sweep file, and not a built-in sweep; built-in: {}",
                names.join(", ")
            )));
        }
        _ => (SweepFile::from_path(Path::new(sweep)).map_err(input_error)?, sweep.to_string()),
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
    let plan = load_plan(&a.sweep, &a.grid)?;
    let shard = a.shard.as_deref().map(parse_shard).transpose().map_err(|e| input_error(anyhow!(e)))?;
    let store = Store::new(a.out.clone());
    let cells = match shard {
        Some((k, n)) => plan.shard(k, n),
        None => plan.cells.iter().collect(),
    };
    if a.dry_run {
        let mut total = 0.0;
        println!("{}: {} cells ({} fidelity)", plan.file.name, cells.len(), plan.fidelity_name);
        println!("{:>10} {:>9} {:>5} {:>10} {:>10} {:>10}", "K_c g/s²", "rate d/s", "seed", "shear s", "discard s", "est. s");
        for c in &cells {
            let pf = slipmap_engine::preflight(&c.scene, None);
            total += pf.estimated_wall_s;
            println!("{:>10} {:>9} {:>5} {:>10.1} {:>10.1} {:>10.1}", c.kc.to_string(), c.rate, c.seed, c.scene.run.duration_s, c.discard_s, pf.estimated_wall_s);
        }
        println!("estimated {:.0} core-seconds before early stopping ({:.0} s on {} job(s)); packings are shared, so fewer preparations run", total, total / a.jobs.max(1) as f64, a.jobs);
        return Ok(());
    }
    let estimate: f64 = cells.iter().map(|c| slipmap_engine::preflight(&c.scene, None).estimated_wall_s).sum();
    crate::cmd::run::warn_cost("this sweep (before early stopping)", estimate);
    let _lock = crate::lock_folder(&a.out)?;
    let t = Instant::now();
    store.claim(&plan).map_err(input_error)?;
    let labeller = Labeller::default();
    let run = runner::run_cells(&plan, &cells, &store, a.jobs, &labeller, &crate::progress::CellBar::new(a.quiet))?;
    let records = run.records;
    PlanFile::of(&plan, shard).write(&store)?;
    if shard.is_none() {
        let d = diagram::diagram(&plan, &records, &labeller);
        diagram::write_diagram(&a.out, &d)?;
        if a.plot {
            slipmap_plot::diagram::plot_diagram(&d, &a.out.join(&plan.file.name), Some(kd_of(&plan)))?;
        }
    }
    if !a.quiet {
        let planned: f64 = records.iter().map(|r| r.planned_s).sum();
        let simulated: f64 = records.iter().map(|r| r.sim_time_s).sum();
        if run.relabelled > 0 {
            eprintln!("{}: {} stored cell(s) relabelled by the current classifier", plan.file.name, run.relabelled);
        }
        eprintln!(
            "{}: {} cells in {:.1} s wall; {:.0} s simulated of {:.0} s planned ({:.0} % saved by early stopping)",
            plan.file.name,
            records.len(),
            t.elapsed().as_secs_f64(),
            simulated,
            planned,
            100.0 * (1.0 - simulated / planned.max(1e-9))
        );
    }
    Ok(())
}

/// K_d of the springs-in-series overlay (PHYSICS.md §6): K_b1/(m n), n = 13 with blades.
pub fn kd_of(plan: &SweepPlan) -> f64 {
    let s = &plan.cells[0].scene;
    let y = s.contact.paper.young_g_cm_s2 + if s.cohesion.enabled { s.cohesion.k_g_cm_s2 } else { 0.0 };
    let rows = if s.cover.blades { 13.0 } else { 18.0 };
    y * s.cell.diameter_cm / (s.cell.disks_per_row as f64 * rows)
}


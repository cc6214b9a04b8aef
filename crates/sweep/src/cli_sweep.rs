//! `slipmap sweep`, `merge`, `plot`, `figures`, `diff`, `slurm`.

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context};
use clap::Args;
use slipmap_classify::Region;
use slipmap_engine::Stiffness;

use crate::plan::{parse_shard, GridOverride, SignalChoice, SweepFile, SweepPlan, BUILTIN};
use crate::runner::{self, CellRecord, Layout};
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
    fn overrides(&self) -> Result<GridOverride, Failure> {
        let kc = match &self.kc {
            None => None,
            Some(v) => Some(
                v.iter()
                    .map(|s| s.parse::<Stiffness>().map_err(|e| input_error(anyhow!("--kc {s}: {e}"))))
                    .collect::<Result<Vec<_>, _>>()?,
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
    let (file, origin) = match BUILTIN.iter().find(|(n, _)| *n == sweep) {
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
    SweepPlan::new(file, &origin, &grid.fidelity, &grid.overrides()?).map_err(input_error)
}

pub fn sweep(a: SweepArgs) -> Result<(), Failure> {
    let plan = load_plan(&a.sweep, &a.grid)?;
    let shard = a.shard.as_deref().map(parse_shard).transpose().map_err(|e| input_error(anyhow!(e)))?;
    let layout = Layout { dir: a.out.clone() };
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
    crate::cli_run::warn_cost("this sweep (before early stopping)", estimate);
    let _lock = crate::lock::lock_folder(&a.out)?;
    let t = Instant::now();
    runner::claim(&layout, &plan).map_err(input_error)?;
    let records = runner::run_cells(&plan, &cells, &layout, a.jobs, a.quiet)?;
    write_plan(&layout, &plan, shard)?;
    if shard.is_none() {
        let d = runner::diagram(&plan, &records);
        runner::write_diagram(&a.out, &d)?;
        if a.plot {
            crate::plot::plot_diagram(&d, &a.out.join(&plan.file.name), Some(kd_of(&plan)))?;
        }
    }
    if !a.quiet {
        let planned: f64 = records.iter().map(|r| r.planned_s).sum();
        let simulated: f64 = records.iter().map(|r| r.sim_time_s).sum();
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

/// DIR/plan.json: the cell list of this (shard of the) sweep, for `merge`.
fn write_plan(layout: &Layout, plan: &SweepPlan, shard: Option<(usize, usize)>) -> anyhow::Result<()> {
    let v = serde_json::json!({
        "sweep": plan.file.name,
        "title": plan.file.title,
        "fidelity": plan.fidelity_name,
        "fidelity_settings": plan.fidelity,
        "signal": plan.signal,
        "shard": shard.map(|(k, n)| format!("{k}/{n}")),
        "all_cells": plan.cells.iter().map(|c| &c.hash).collect::<Vec<_>>(),
    });
    crate::atomic::write_atomic(&layout.dir.join("plan.json"), serde_json::to_string_pretty(&v)?.as_bytes())
}

/// K_d of the springs-in-series overlay (PHYSICS.md §6): K_b1/(m n), n = 13 with blades.
fn kd_of(plan: &SweepPlan) -> f64 {
    let s = &plan.cells[0].scene;
    let y = s.contact.paper.young_g_cm_s2 + if s.cohesion.enabled { s.cohesion.k_g_cm_s2 } else { 0.0 };
    let rows = if s.cover.blades { 13.0 } else { 18.0 };
    y * s.cell.diameter_cm / (s.cell.disks_per_row as f64 * rows)
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Where the merged diagram.json (and cells) go.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The sweep file (or built-in name) the shards ran, with the same grid options; by default the
    /// cell list recorded in the shards' plan.json.
    #[arg(long)]
    pub sweep: Option<String>,
    #[command(flatten)]
    pub grid: GridArgs,
    /// Shard output folders.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Also draw DIR/<name>.png and .svg.
    #[arg(long)]
    pub plot: bool,
}

/// A merge that fails leaves nothing behind: every shard is checked before anything is written,
/// and an output folder the merge created is removed again if it still fails.
pub fn merge(a: MergeArgs) -> Result<(), Failure> {
    let existed = a.out.exists();
    let lock = crate::lock::lock_folder(&a.out)?;
    let result = merge_into(&a);
    drop(lock);
    if result.is_err() && !existed {
        let _ = fs::remove_dir_all(&a.out);
    }
    result
}

fn merge_into(a: &MergeArgs) -> Result<(), Failure> {
    // The cell list: from the sweep file when given, else from the shards' plan.json (all equal).
    let (head, order, kd) = match &a.sweep {
        Some(sw) => {
            let plan = load_plan(sw, &a.grid)?;
            let order: Vec<String> = plan.cells.iter().map(|c| c.hash.clone()).collect();
            let head = runner::DiagramHead {
                sweep: plan.file.name.clone(),
                title: plan.file.title.clone(),
                fidelity: plan.fidelity_name.clone(),
                signal: plan.signal,
            };
            (head, order, Some(kd_of(&plan)))
        }
        None => {
            let mut found: Option<(serde_json::Value, Vec<String>)> = None;
            for shard in &a.shards {
                let p = shard.join("plan.json");
                let v: serde_json::Value = fs::read(&p)
                    .ok()
                    .and_then(|b| serde_json::from_slice(&b).ok())
                    .ok_or_else(|| input_error(anyhow!("{}: missing or unreadable; give --sweep", p.display())))?;
                let cells: Vec<String> = v["all_cells"].as_array().map(|a| a.iter().filter_map(|h| h.as_str().map(String::from)).collect()).unwrap_or_default();
                match &found {
                    Some((first, c)) if *c != cells || first["sweep"] != v["sweep"] => {
                        return Err(input_error(anyhow!("{}: another sweep or grid than the first shard's", shard.display())))
                    }
                    Some(_) => {}
                    None => found = Some((v, cells)),
                }
            }
            let (v, order) = found.ok_or_else(|| input_error(anyhow!("no shard folders given")))?;
            let signal = if v["signal"] == "spring" { SignalChoice::Spring } else { SignalChoice::Grains };
            let head = runner::DiagramHead {
                sweep: v["sweep"].as_str().unwrap_or("").to_string(),
                title: v["title"].as_str().unwrap_or("").to_string(),
                fidelity: v["fidelity"].as_str().unwrap_or("").to_string(),
                signal,
            };
            (head, order, None)
        }
    };
    let layout = Layout { dir: a.out.clone() };
    // Where each cell of the plan is: already in the output folder, or in a shard.
    let mut sources: Vec<(String, Option<usize>)> = Vec::new();
    let shards: Vec<Layout> = a.shards.iter().map(|d| Layout { dir: d.clone() }).collect();
    for (shard, sl) in a.shards.iter().zip(&shards) {
        if !sl.cells().is_dir() {
            return Err(input_error(anyhow!("{}: no cells/ folder: not a sweep output", shard.display())));
        }
    }
    let mut missing = 0;
    for h in &order {
        match shards.iter().position(|sl| sl.dir != layout.dir && runner::load_cell(sl, h).is_some()) {
            Some(k) => sources.push((h.clone(), Some(k))),
            None if runner::load_cell(&layout, h).is_some() => sources.push((h.clone(), None)),
            None => missing += 1,
        }
    }
    if missing > 0 {
        return Err(anyhow!("{missing} of {} cell(s) missing from the shards: run the missing shards, then merge again", order.len()).into());
    }
    runner::claim_name(&layout, &head.sweep, &head.title).map_err(input_error)?;
    let mut records: Vec<CellRecord> = Vec::new();
    for (h, from) in &sources {
        if let Some(sl) = from.map(|k| &shards[k]) {
            fs::copy(sl.cell_csv(h), layout.cell_csv(h))?;
            fs::copy(sl.cell_json(h), layout.cell_json(h))?;
        }
        records.push(runner::load_cell(&layout, h).ok_or_else(|| anyhow!("{}: cell {h} unreadable after copying", layout.dir.display()))?);
    }
    let name = head.sweep.clone();
    let d = runner::diagram_from(head, &order, &records);
    runner::write_diagram(&a.out, &d)?;
    let v = serde_json::json!({ "sweep": d.sweep, "title": d.title, "fidelity": d.fidelity, "signal": d.signal, "shard": null, "all_cells": order });
    crate::atomic::write_atomic(&layout.dir.join("plan.json"), serde_json::to_string_pretty(&v)?.as_bytes())?;
    if a.plot {
        crate::plot::plot_diagram(&d, &a.out.join(&name), kd)?;
    }
    eprintln!("merged {} cells into {}", records.len(), a.out.join("diagram.json").display());
    Ok(())
}

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// A sweep output folder (or a diagram.json).
    pub dir: PathBuf,
    /// Draw the springs-in-series estimate with this K_d (g/s²); 0 = none.
    #[arg(long, value_name = "K_D")]
    pub overlay: Option<f64>,
}

pub fn plot(a: PlotArgs) -> Result<(), Failure> {
    let d = runner::read_diagram(&a.dir).map_err(input_error)?;
    let dir = if a.dir.is_dir() { a.dir.clone() } else { a.dir.parent().map(Path::to_path_buf).unwrap_or_default() };
    let overlay = a.overlay.filter(|k| *k > 0.0);
    crate::plot::plot_diagram(&d, &dir.join(&d.sweep), overlay)?;
    eprintln!("wrote {}.png and .svg", dir.join(&d.sweep).display());
    Ok(())
}

#[derive(Args, Debug)]
pub struct FiguresArgs {
    /// quick (minutes) or full (hours).
    #[arg(long, default_value = "quick")]
    pub fidelity: String,
    /// Where results/figN/ go.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Cells run in parallel (threads), >= 1.
    #[arg(long, default_value_t = 2, value_parser = crate::at_least_one)]
    pub jobs: usize,
    /// No progress bars and no summary line.
    #[arg(long)]
    pub quiet: bool,
}

/// The four built-in sweeps, then figures 1–5 and the claims table.
pub fn figures(a: FiguresArgs) -> Result<(), Failure> {
    let _lock = crate::lock::lock_folder(&a.out)?;
    let t = Instant::now();
    let grid = GridArgs { fidelity: a.fidelity.clone(), kc: None, rates: None, seeds: None, signal: None };
    let mut diagrams = Vec::new();
    let mut all_records = Vec::new();
    let mut timing = Vec::new();
    for fig in ["fig1", "fig2", "fig3", "fig4"] {
        let t_fig = Instant::now();
        let plan = load_plan(fig, &grid)?;
        let dir = a.out.join(fig);
        // Also locked on its own: a `sweep fig1 --out results/fig1` must not run into it.
        let _fig_lock = crate::lock::lock_folder(&dir)?;
        let layout = Layout { dir: dir.clone() };
        let cells: Vec<_> = plan.cells.iter().collect();
        let records = runner::run_cells(&plan, &cells, &layout, a.jobs, a.quiet)?;
        write_plan(&layout, &plan, None)?;
        let d = runner::diagram(&plan, &records);
        runner::write_diagram(&dir, &d)?;
        crate::plot::plot_diagram(&d, &dir.join(fig), Some(kd_of(&plan)))?;
        timing.push((fig, t_fig.elapsed().as_secs_f64()));
        all_records.extend(records.into_iter().map(|r| (dir.clone(), r)));
        diagrams.push(d);
    }
    figure5(&a.out, &all_records)?;
    let claims = crate::claims::table(&diagrams);
    fs::write(a.out.join("claims.md"), &claims)?;
    let mut summary = format!("# slipmap figures, {} fidelity\n\nwall time on {} job(s): {:.0} s\n\n", a.fidelity, a.jobs, t.elapsed().as_secs_f64());
    for (fig, s) in &timing {
        summary += &format!("- {fig}: {s:.0} s\n");
    }
    fs::write(a.out.join("timing.md"), summary)?;
    if !a.quiet {
        eprintln!("figures 1-5 and claims.md in {} ({:.0} s)", a.out.display(), t.elapsed().as_secs_f64());
    }
    Ok(())
}

/// Figure 5: for regions II, IV and III, the most confident cell across the four sweeps.
fn figure5(out: &Path, records: &[(PathBuf, CellRecord)]) -> anyhow::Result<()> {
    let mut examples = Vec::new();
    let mut missing = Vec::new();
    for region in [Region::II, Region::IV, Region::III] {
        let best = records
            .iter()
            .filter(|(_, r)| r.region_grains == region)
            .max_by(|a, b| a.1.confidence_grains.total_cmp(&b.1.confidence_grains).then(b.1.hash.cmp(&a.1.hash)));
        let Some((dir, r)) = best else {
            missing.push(region);
            continue;
        };
        let csv = Layout { dir: dir.clone() }.cell_csv(&r.hash);
        let text = fs::read_to_string(&csv).with_context(|| format!("cannot read {}", csv.display()))?;
        let (mut t, mut f) = (Vec::new(), Vec::new());
        for line in text.lines().skip(1) {
            let v: Vec<f64> = line.split(',').filter_map(|x| x.parse().ok()).collect();
            if v.len() == 7 && v[0] > r.discarded_s {
                t.push(v[0]);
                f.push(v[1]);
            }
        }
        examples.push(crate::plot::Example {
            region,
            label: format!("region {region}: {} K_c = {} g/s², {} d/s, seed {} (confidence {:.2})", r.sweep, r.kc, r.rate, r.seed, r.confidence_grains),
            t,
            f,
        });
    }
    let dir = out.join("fig5");
    fs::create_dir_all(&dir)?;
    crate::plot::plot_examples(&examples, &missing, &dir.join("fig5"))
}

#[derive(Args, Debug)]
pub struct DiffArgs {
    /// The older sweep output (or diagram.json).
    pub old: PathBuf,
    /// The newer one.
    pub new: PathBuf,
    /// Write the report here (report.md and report.json); default: the newer folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Cells whose region changed; exit code 3 when any did.
pub fn diff(a: DiffArgs) -> Result<(), Failure> {
    let old = runner::read_diagram(&a.old).map_err(input_error)?;
    let new = runner::read_diagram(&a.new).map_err(input_error)?;
    let key = |c: &runner::DiagramCell| format!("{}|{}|{}", c.kc, c.rate, c.seed);
    let olds: std::collections::BTreeMap<String, &runner::DiagramCell> = old.cells.iter().map(|c| (key(c), c)).collect();
    let mut changed = Vec::new();
    let mut added = 0;
    for c in &new.cells {
        match olds.get(&key(c)) {
            Some(o) if o.region != c.region => changed.push(serde_json::json!({
                "kc": c.kc.to_string(), "rate": c.rate, "seed": c.seed,
                "old": o.region, "new": c.region, "old_confidence": o.confidence, "new_confidence": c.confidence,
            })),
            Some(_) => {}
            None => added += 1,
        }
    }
    let out = a.out.clone().unwrap_or_else(|| if a.new.is_dir() { a.new.clone() } else { a.new.parent().map(Path::to_path_buf).unwrap_or_default() });
    fs::create_dir_all(&out)?;
    let mut md = format!(
        "# slipmap diff\n\nold: `{}` ({} cells)\nnew: `{}` ({} cells)\n\n{} cell(s) changed region; {} cell(s) only in the new diagram.\n\n",
        a.old.display(), old.cells.len(), a.new.display(), new.cells.len(), changed.len(), added
    );
    if !changed.is_empty() {
        md += "| K_c (g/s²) | rate (d/s) | seed | old | new | confidence old → new |\n|---|---|---|---|---|---|\n";
        for c in &changed {
            md += &format!("| {} | {} | {} | {} | {} | {:.2} → {:.2} |\n", c["kc"].as_str().unwrap_or(""), c["rate"], c["seed"], c["old"].as_str().unwrap_or(""), c["new"].as_str().unwrap_or(""), c["old_confidence"].as_f64().unwrap_or(0.0), c["new_confidence"].as_f64().unwrap_or(0.0));
        }
    }
    fs::write(out.join("report.md"), &md)?;
    fs::write(out.join("report.json"), serde_json::to_string_pretty(&serde_json::json!({ "changed": changed, "only_in_new": added }))?)?;
    print!("{md}");
    if changed.is_empty() {
        Ok(())
    } else {
        Err(Failure { code: 3, error: anyhow!("{} cell(s) changed region (see {})", changed.len(), out.join("report.md").display()) })
    }
}

#[derive(Args, Debug)]
pub struct SlurmArgs {
    /// Sweep file or built-in name.
    pub sweep: String,
    /// Where the merged diagram.json appears (shards go to DIR/shards/K).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Array tasks (shards), >= 1.
    #[arg(long, default_value_t = 4, value_parser = crate::at_least_one)]
    pub tasks: usize,
    /// CPUs (and --jobs) per task, >= 1.
    #[arg(long, default_value_t = 1, value_parser = crate::at_least_one)]
    pub cpus: usize,
    /// Only write the scripts.
    #[arg(long)]
    pub dry_run: bool,
    #[command(flatten)]
    pub grid: GridArgs,
}

pub fn slurm(a: SlurmArgs) -> Result<(), Failure> {
    let _ = load_plan(&a.sweep, &a.grid)?; // validate before writing anything
    fs::create_dir_all(&a.out)?;
    let out = fs::canonicalize(&a.out)?;
    let exe = std::env::current_exe()?;
    let sweep_arg = if Path::new(&a.sweep).exists() { fs::canonicalize(&a.sweep)?.display().to_string() } else { a.sweep.clone() };
    let mut grid = format!("--fidelity {}", a.grid.fidelity);
    if let Some(k) = &a.grid.kc {
        grid += &format!(" --kc {}", k.join(","));
    }
    if let Some(r) = &a.grid.rates {
        grid += &format!(" --rates {}", r.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(","));
    }
    if let Some(s) = a.grid.seeds {
        grid += &format!(" --seeds {s}");
    }
    if let Some(s) = &a.grid.signal {
        grid += &format!(" --signal {s}");
    }
    let exe = exe.display();
    let dir = out.display();
    let n = a.tasks;
    let array = format!(
        "#!/bin/bash\n#SBATCH --job-name=slipmap-sweep\n#SBATCH --array=0-{last}\n#SBATCH --cpus-per-task={cpus}\n#SBATCH --chdir={dir}\n#SBATCH --output={dir}/logs/shard-%a.out\n\
         set -euo pipefail\n\
         {exe} sweep {sweep_arg} --out {dir}/shards/$SLURM_ARRAY_TASK_ID --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT --jobs {cpus} {grid} --quiet\n",
        last = n - 1,
        cpus = a.cpus,
    );
    let shards: Vec<String> = (0..n).map(|k| format!("{dir}/shards/{k}")).collect();
    let merge = format!(
        "#!/bin/bash\n#SBATCH --job-name=slipmap-merge\n#SBATCH --chdir={dir}\n#SBATCH --output={dir}/logs/merge.out\n\
         set -euo pipefail\n\
         {exe} merge --out {dir} --sweep {sweep_arg} {grid} --plot {}\n",
        shards.join(" ")
    );
    fs::create_dir_all(out.join("logs"))?;
    fs::write(out.join("array.sbatch"), array)?;
    fs::write(out.join("merge.sbatch"), merge)?;
    if a.dry_run {
        println!("wrote {dir}/array.sbatch and {dir}/merge.sbatch");
        return Ok(());
    }
    let sbatch = |args: &[&str]| -> anyhow::Result<String> {
        let o = std::process::Command::new("sbatch").args(args).output().context("cannot run sbatch (is Slurm installed and SLURM_CONF set?)")?;
        if !o.status.success() {
            bail!("sbatch {}: {}", args.join(" "), String::from_utf8_lossy(&o.stderr).trim());
        }
        Ok(String::from_utf8_lossy(&o.stdout).trim().split(';').next().unwrap_or("").to_string())
    };
    let array_id = sbatch(&["--parsable", &format!("{dir}/array.sbatch")])?;
    let merge_id = sbatch(&["--parsable", &format!("--dependency=afterok:{array_id}"), &format!("{dir}/merge.sbatch")])?;
    println!("array job {array_id}, merge job {merge_id}; the diagram will be {dir}/diagram.json");
    Ok(())
}

//! `slipmap figures`: the four built-in sweeps, then figures 1-5 and the claims table.

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use slipmap_classify::Region;
use slipmap_sweep::{diagram, runner, CellRecord, Labeller, PlanFile, SignalChoice, Store};

use crate::cmd::sweep::{kd_of, load_plan_under, GridArgs, SeedArgs};
use crate::Failure;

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
    /// Run every sweep under this built-in preset instead of its own (`paper`), e.g. `paper-bond`
    /// for the paper's bond-to-weight ratio in the cohesive figures; the grid is unchanged.
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    #[command(flatten)]
    pub seeds: SeedArgs,
    /// Rounds of boundary refinement per figure (see `slipmap sweep --refine`).
    #[arg(long, value_name = "R", default_value_t = 0)]
    pub refine: usize,
    /// Print every figure's planned cells and cost (adaptive seeds' and refinement's worst case)
    /// and run nothing.
    #[arg(long)]
    pub dry_run: bool,
}

/// What one figure's sweep cost: this invocation's wall time and what it did, and the sum of every
/// stored cell's own run time (a rerun reuses cells, so its wall time alone says nothing of the cost).
struct FigureTiming {
    fig: &'static str,
    wall_s: f64,
    cells: usize,
    simulated: usize,
    relabelled: usize,
    cells_run_s: f64,
}

impl FigureTiming {
    fn of(fig: &'static str, run: &slipmap_sweep::EnsemblesRun, wall_s: f64) -> FigureTiming {
        let records = || run.ensembles.iter().flat_map(|e| &e.records);
        FigureTiming {
            fig,
            wall_s,
            cells: records().count(),
            simulated: run.simulated,
            relabelled: run.relabelled,
            cells_run_s: records().map(|r| r.wall_s).sum(),
        }
    }
}

/// The four built-in sweeps, then figures 1–5 and the claims table.
pub fn figures(a: FiguresArgs) -> Result<(), Failure> {
    // A dry run writes nothing, so it takes no lock.
    let _lock = if a.dry_run { None } else { Some(crate::lock_folder(&a.out)?) };
    let t = Instant::now();
    let grid = GridArgs { fidelity: a.fidelity.clone(), kc: None, rates: None, seeds: a.seeds.clone(), signal: None };
    let mut diagrams = Vec::new();
    let mut all_records = Vec::new();
    let mut timing = Vec::new();
    for fig in ["fig1", "fig2", "fig3", "fig4"] {
        let t_fig = Instant::now();
        let mut plan = load_plan_under(fig, &grid, a.preset.as_deref())?;
        if a.dry_run {
            crate::cmd::sweep::print_dry_run(&plan, &plan.points, a.jobs, a.refine);
            continue;
        }
        let dir = a.out.join(fig);
        // Also locked on its own: a `sweep fig1 --out results/fig1` must not run into it.
        let _fig_lock = crate::lock_folder(&dir)?;
        let store = Store::new(dir.clone());
        let labeller = Labeller::default();
        let run = runner::run_refined(&mut plan, &store, a.jobs, &labeller, &crate::progress::CellBar::new(a.quiet), a.refine)?;
        PlanFile::of(&plan, None)?.write(&store)?;
        let d = diagram::diagram(&plan, &run.ensembles, &labeller);
        diagram::write_diagram(&dir, &d)?;
        slipmap_plot::diagram::plot_diagram(&d, &dir.join(fig), Some(kd_of(&plan)))?;
        if fig == "fig1" {
            // Figure 1 under the other two signals too (README "What is classified").
            for other in SignalChoice::ALL.into_iter().filter(|s| *s != d.signal) {
                slipmap_plot::diagram::plot_diagram(&d.for_signal(other), &dir.join(format!("{fig}-{}", other.name())), Some(kd_of(&plan)))?;
            }
        }
        timing.push(FigureTiming::of(fig, &run, t_fig.elapsed().as_secs_f64()));
        if !a.quiet {
            crate::cmd::sweep::summarise(fig, &run, t_fig.elapsed().as_secs_f64());
        }
        all_records.extend(run.ensembles.into_iter().flat_map(|e| e.records).map(|r| (dir.clone(), r)));
        diagrams.push(d);
    }
    if a.dry_run {
        return Ok(());
    }
    figure5(&a.out, &all_records)?;
    let claims = slipmap_studies::claims::table(&diagrams);
    fs::write(a.out.join("claims.md"), &claims)?;
    let mut summary = format!(
        "# slipmap figures, {} fidelity\n\nwall time of this invocation on {} job(s): {:.0} s. A rerun reuses stored cells, so its wall time \
         is not the figures' cost: the last column sums every cell's own run time (core-seconds), whenever it ran.\n\n\
         | figure | wall (s) | seed cells | simulated now | relabelled now | cells' run time (core-s) |\n|---|---|---|---|---|---|\n",
        a.fidelity,
        a.jobs,
        t.elapsed().as_secs_f64()
    );
    for f in &timing {
        summary += &format!("| {} | {:.0} | {} | {} | {} | {:.0} |\n", f.fig, f.wall_s, f.cells, f.simulated, f.relabelled, f.cells_run_s);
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
        let csv = Store::new(dir.clone()).cell_csv(&r.hash);
        let text = fs::read_to_string(&csv).with_context(|| format!("cannot read {}", csv.display()))?;
        let (mut t, mut f) = (Vec::new(), Vec::new());
        for line in text.lines().skip(1) {
            let v: Vec<f64> = line.split(',').filter_map(|x| x.parse().ok()).collect();
            if v.len() == 7 && v[0] > r.discarded_s {
                t.push(v[0]);
                f.push(v[1]);
            }
        }
        examples.push(slipmap_plot::diagram::Example {
            region,
            label: format!("region {region}: {} K_c = {} g/s², {} d/s, seed {} (confidence {:.2})", r.sweep, r.kc, r.rate, r.seed, r.confidence_grains),
            t,
            f,
        });
    }
    let dir = out.join("fig5");
    fs::create_dir_all(&dir)?;
    Ok(slipmap_plot::diagram::plot_examples(&examples, &missing, &dir.join("fig5"))?)
}


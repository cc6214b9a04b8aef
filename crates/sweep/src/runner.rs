//! The parallel, resumable runner: the cells not yet in the store are run on `jobs` threads, the
//! longest first; a rerun skips finished cells; partial or corrupt files are recomputed.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::cell::{run_cell, CellRecord};
use crate::error::{Error, Result};
use crate::key::Labeller;
use crate::store::{Packings, Store};
use crate::sweep_plan::{Cell, Point, SweepPlan};

/// What a runner tells as it goes (a progress bar in the binary; nothing with `()`).
pub trait Progress: Sync {
    /// `total` cells, of which `done` are already in the store.
    fn begin(&self, _sweep: &str, _total: usize, _done: usize) {}
    /// A cell started; `running` are running now.
    fn started(&self, _running: usize) {}
    /// A cell finished; `running` are still running.
    fn finished(&self, _running: usize) {}
    /// All cells are done (or one failed).
    fn end(&self) {}
}

/// Tells nothing.
impl Progress for () {}

/// What a run of cells did.
#[derive(Debug)]
pub struct CellsRun {
    /// The records of all given cells (old and new), in the order given, labelled by the labeller.
    pub records: Vec<CellRecord>,
    /// Cells simulated (not in the store under their simulation key).
    pub simulated: usize,
    /// Stored cells relabelled from their signal (labelled by another classifier).
    pub relabelled: usize,
}

/// Run the given cells of `plan` into `store` with `jobs` threads, labelled by `labeller`. A
/// finished cell is not simulated again; one labelled by another classifier is relabelled from its
/// stored signal.
pub fn run_cells(plan: &SweepPlan, cells: &[&Cell], store: &Store, jobs: usize, labeller: &Labeller, progress: &dyn Progress) -> Result<CellsRun> {
    store.claim(plan)?;
    store.remove_leftovers();
    let (mut todo, mut stored) = (Vec::new(), Vec::new());
    for &c in cells {
        match store.load_cell(&c.hash) {
            Some(rec) => stored.push(rec),
            None => todo.push(c),
        }
    }
    let simulated = todo.len();
    // Longest cells first, one cell per task: the last cells to finish are short ones, so both
    // threads stay busy to the end. The order of work never reaches the results.
    let cost = |c: &Cell| slipmap_engine::preflight(&c.scene, None).estimated_wall_s;
    todo.sort_by(|a, b| cost(b).total_cmp(&cost(a)).then_with(|| a.hash.cmp(&b.hash)));
    progress.begin(&plan.file.name, cells.len(), cells.len() - todo.len());
    let running = AtomicUsize::new(0);
    let packings = Packings::default();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs.max(1)).build().map_err(|e| Error::Threads(e.to_string()))?;
    let results: Vec<Result<()>> = pool.install(|| {
        todo.par_iter()
            .with_max_len(1)
            .map(|cell| {
                progress.started(running.fetch_add(1, Ordering::SeqCst) + 1);
                let rec = run_cell(cell, &plan.file.name, store, &packings, labeller).map_err(|e| Error::Cell {
                    kc: cell.kc.to_string(),
                    rate: cell.rate,
                    seed: cell.seed,
                    source: Box::new(e),
                })?;
                crate::atomic::write_json(&store.cell_json(&cell.hash), &rec, "a cell record")?;
                progress.finished(running.fetch_sub(1, Ordering::SeqCst) - 1);
                Ok(())
            })
            .collect()
    });
    progress.end();
    for r in results {
        r?;
    }
    // Stored cells of another classifier: relabelled from their signals, in parallel too.
    let relabelled: Vec<Result<bool>> = pool.install(|| stored.par_iter_mut().map(|rec| store.update_labels(rec, labeller, false)).collect());
    let mut n_relabelled = 0;
    for r in relabelled {
        n_relabelled += usize::from(r?);
    }
    let records = cells.iter().map(|c| store.load_cell(&c.hash).ok_or_else(|| Error::MissingAfterRun(c.hash.clone()))).collect::<Result<_>>()?;
    Ok(CellsRun { records, simulated, relabelled: n_relabelled })
}


/// One point's ensemble: its records in seed order (B+1, B+2, …).
#[derive(Clone, Debug)]
pub struct Ensemble {
    pub point: Point,
    pub records: Vec<CellRecord>,
}

impl Ensemble {
    /// The seeds' labels of the force `signal`, in seed order.
    pub fn labels(&self, signal: crate::SignalChoice) -> Vec<slipmap_classify::Region> {
        self.records.iter().map(|r| r.region(signal).0).collect()
    }
}

/// What a run of ensembles did.
#[derive(Debug)]
pub struct EnsemblesRun {
    /// One ensemble per point given, in that order.
    pub ensembles: Vec<Ensemble>,
    /// Cells simulated and stored cells relabelled, over all rounds.
    pub simulated: usize,
    pub relabelled: usize,
    /// Rounds of cells run (the first seeds, then one seed more per undecided cell each round).
    pub rounds: usize,
}

/// Run the ensembles of `points` (crate::ensemble): first every point's first seeds, then, round
/// by round, one seed more for every point whose majority (of `plan.signal`'s labels) is still
/// undecided, up to the cap. The seeds a point runs depend on its labels only, so the records
/// are the same whatever `jobs` or the points given beside it.
pub fn run_ensembles(plan: &SweepPlan, points: &[Point], store: &Store, jobs: usize, labeller: &Labeller, progress: &dyn Progress) -> Result<EnsemblesRun> {
    let rule = plan.ensemble;
    let mut ensembles: Vec<Ensemble> = points.iter().map(|p| Ensemble { point: *p, records: Vec::new() }).collect();
    let (mut simulated, mut relabelled, mut rounds) = (0, 0, 0);
    loop {
        let mut want: Vec<(usize, Cell)> = Vec::new();
        for (i, e) in ensembles.iter().enumerate() {
            if rule.wants_more(&e.labels(plan.signal)) {
                let have = e.records.len() as u64;
                for k in have..rule.first.max(have + 1) {
                    want.push((i, plan.cell(e.point.kc, e.point.rate, rule.seed(k))?));
                }
            }
        }
        if want.is_empty() {
            break;
        }
        let cells: Vec<&Cell> = want.iter().map(|(_, c)| c).collect();
        let run = run_cells(plan, &cells, store, jobs, labeller, progress)?;
        simulated += run.simulated;
        relabelled += run.relabelled;
        rounds += 1;
        for ((i, _), rec) in want.iter().zip(run.records) {
            ensembles[*i].records.push(rec);
        }
    }
    Ok(EnsemblesRun { ensembles, simulated, relabelled, rounds })
}

/// Boundary refinement (`--refine`): for each K_c row, the log-midpoint √(r₁r₂) of every two
/// neighbouring rates whose cells' majorities differ (`mixed` differs from every region), rounded
/// to 3 significant digits; none that is already a point. Reads the labels only: deterministic.
pub fn boundary_points(ensembles: &[Ensemble], plan: &SweepPlan) -> Vec<Point> {
    let mut cells: Vec<(Point, crate::CellRegion)> =
        ensembles.iter().map(|e| (e.point, crate::Tally::of(&e.labels(plan.signal)).region())).collect();
    cells.sort_by(|a, b| crate::sweep_plan::point_order(&a.0).partial_cmp(&crate::sweep_plan::point_order(&b.0)).unwrap_or(std::cmp::Ordering::Equal));
    let mut out: Vec<Point> = Vec::new();
    for w in cells.windows(2) {
        let ((a, ra), (b, rb)) = (&w[0], &w[1]);
        if a.kc != b.kc || ra == rb {
            continue;
        }
        let mid = round3((a.rate * b.rate).sqrt());
        let new = Point { kc: a.kc, rate: mid, refined: true };
        if mid > a.rate && mid < b.rate && !plan.points.iter().any(|q| q.kc == a.kc && q.rate == mid) {
            out.push(new);
        }
    }
    out
}

/// `x` rounded to 3 significant digits (refined rates read like grid rates: 0.316, 3.16, 31.6).
fn round3(x: f64) -> f64 {
    let scale = 10f64.powi(2 - x.log10().floor() as i32);
    (x * scale).round() / scale
}

/// [`run_ensembles`] on every point of `plan`, then `rounds` rounds of boundary refinement: each
/// adds [`boundary_points`] to the plan and runs their ensembles. The plan ends with every point
/// run (for plan.json).
pub fn run_refined(plan: &mut SweepPlan, store: &Store, jobs: usize, labeller: &Labeller, progress: &dyn Progress, rounds: usize) -> Result<EnsemblesRun> {
    let points = plan.points.clone();
    let mut run = run_ensembles(plan, &points, store, jobs, labeller, progress)?;
    for _ in 0..rounds {
        let new = boundary_points(&run.ensembles, plan);
        if new.is_empty() {
            break;
        }
        for p in &new {
            plan.add_point(*p)?;
        }
        let more = run_ensembles(plan, &new, store, jobs, labeller, progress)?;
        run.ensembles.extend(more.ensembles);
        run.simulated += more.simulated;
        run.relabelled += more.relabelled;
        run.rounds += more.rounds;
    }
    Ok(run)
}

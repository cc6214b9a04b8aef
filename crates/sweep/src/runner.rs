//! The parallel, resumable runner: the cells not yet in the store are run on `jobs` threads, the
//! longest first; a rerun skips finished cells; partial or corrupt files are recomputed.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::cell::{run_cell, CellRecord};
use crate::error::{Error, Result};
use crate::key::Labeller;
use crate::store::{Packings, Store};
use crate::sweep_plan::{Cell, SweepPlan};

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


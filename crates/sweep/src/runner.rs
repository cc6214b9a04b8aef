//! The parallel, resumable runner: the cells not yet in the store are run on `jobs` threads, the
//! longest first; a rerun skips finished cells; partial or corrupt files are recomputed.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::cell::{run_cell, CellRecord};
use crate::error::{Error, Result};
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

/// Run the given cells of `plan` into `store` with `jobs` threads; finished cells are skipped.
/// Returns the records of all given cells (old and new), in the order given.
pub fn run_cells(plan: &SweepPlan, cells: &[&Cell], store: &Store, jobs: usize, progress: &dyn Progress) -> Result<Vec<CellRecord>> {
    store.claim(plan)?;
    store.remove_leftovers();
    let mut todo: Vec<&Cell> = cells.iter().copied().filter(|c| store.load_cell(&c.hash).is_none()).collect();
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
                let rec = run_cell(cell, &plan.file.name, store, &packings).map_err(|e| Error::Cell {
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
    cells.iter().map(|c| store.load_cell(&c.hash).ok_or_else(|| Error::MissingAfterRun(c.hash.clone()))).collect()
}


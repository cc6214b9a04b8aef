//! `slipmap merge`: join shard outputs into one diagram.json, identical to an unsharded run.

use std::fs;
use std::path::PathBuf;

use anyhow::anyhow;
use clap::Args;
use slipmap_sweep::{diagram, CellRecord, DiagramHead, Labeller, PlanFile, Store};

use crate::cmd::sweep::{kd_of, load_plan, GridArgs};
use crate::{input_error, Failure};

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
    let lock = crate::lock_folder(&a.out)?;
    let result = merge_into(&a);
    drop(lock);
    if result.is_err() && !existed {
        let _ = fs::remove_dir_all(&a.out);
    }
    result
}

fn merge_into(a: &MergeArgs) -> Result<(), Failure> {
    // Cells a shard labelled with another classifier are relabelled here, from their signals.
    let labeller = Labeller::default();
    // The cell list: from the sweep file when given, else from the shards' plan.json (all equal).
    let (head, order, kd) = match &a.sweep {
        Some(sw) => {
            let plan = load_plan(sw, &a.grid)?;
            let order: Vec<String> = plan.cells.iter().map(|c| c.hash.clone()).collect();
            (DiagramHead::of(&plan, &labeller), order, Some(kd_of(&plan)))
        }
        None => {
            let mut found: Option<PlanFile> = None;
            for shard in &a.shards {
                let p = PlanFile::read(&Store::new(shard.clone()))
                    .map_err(|_| input_error(anyhow!("{}: missing or unreadable; give --sweep", shard.join("plan.json").display())))?;
                match &found {
                    Some(first) if first.all_cells != p.all_cells || first.sweep != p.sweep => {
                        return Err(input_error(anyhow!("{}: another sweep or grid than the first shard's", shard.display())))
                    }
                    Some(_) => {}
                    None => found = Some(p),
                }
            }
            let p = found.ok_or_else(|| input_error(anyhow!("no shard folders given")))?;
            let head = DiagramHead { sweep: p.sweep, title: p.title, fidelity: p.fidelity, signal: p.signal, classifier: labeller.id() };
            (head, p.all_cells, None)
        }
    };
    let store = Store::new(a.out.clone());
    // Where each cell of the plan is: already in the output folder, or in a shard.
    let mut sources: Vec<(String, Option<usize>)> = Vec::new();
    let shards: Vec<Store> = a.shards.iter().map(|d| Store::new(d.clone())).collect();
    for (shard, sl) in a.shards.iter().zip(&shards) {
        if !sl.cells().is_dir() {
            return Err(input_error(anyhow!("{}: no cells/ folder: not a sweep output", shard.display())));
        }
    }
    let mut missing = 0;
    for h in &order {
        match shards.iter().position(|sl| sl.dir != store.dir && sl.load_cell(h).is_some()) {
            Some(k) => sources.push((h.clone(), Some(k))),
            None if store.load_cell(h).is_some() => sources.push((h.clone(), None)),
            None => missing += 1,
        }
    }
    if missing > 0 {
        return Err(anyhow!("{missing} of {} cell(s) missing from the shards: run the missing shards, then merge again", order.len()).into());
    }
    store.claim_name(&head.sweep, &head.title).map_err(input_error)?;
    let mut records: Vec<CellRecord> = Vec::new();
    for (h, from) in &sources {
        if let Some(sl) = from.map(|k| &shards[k]) {
            fs::copy(sl.cell_csv(h), store.cell_csv(h))?;
            fs::copy(sl.cell_json(h), store.cell_json(h))?;
        }
        let mut rec = store.load_cell(h).ok_or_else(|| anyhow!("{}: cell {h} unreadable after copying", store.dir.display()))?;
        store.update_labels(&mut rec, &labeller, false)?;
        records.push(rec);
    }
    let name = head.sweep.clone();
    let d = diagram::diagram_from(head, &order, &records);
    diagram::write_diagram(&a.out, &d)?;
    let merged = PlanFile {
        all_cells: order,
        fidelity: d.fidelity.clone(),
        fidelity_settings: None,
        shard: None,
        signal: d.signal,
        sweep: d.sweep.clone(),
        title: d.title.clone(),
    };
    merged.write(&store)?;
    if a.plot {
        slipmap_plot::diagram::plot_diagram(&d, &a.out.join(&name), kd)?;
    }
    eprintln!("merged {} cells into {}", records.len(), a.out.join("diagram.json").display());
    Ok(())
}


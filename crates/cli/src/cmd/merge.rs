//! `slipmap merge`: join shard outputs into one diagram.json, identical to an unsharded run.

use std::fs;
use std::path::PathBuf;

use anyhow::anyhow;
use clap::Args;
use slipmap_sweep::{diagram, Labeller, PlanFile, Store};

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
    // The points and their seeds' cells: from the sweep file when given, else from the shards'
    // plan.json (all equal).
    let (plan, kd) = match &a.sweep {
        Some(sw) => {
            let plan = load_plan(sw, &a.grid)?;
            (PlanFile::of(&plan, None)?, Some(kd_of(&plan)))
        }
        None => {
            let mut found: Option<PlanFile> = None;
            for shard in &a.shards {
                let p = PlanFile::read(&Store::new(shard.clone()))
                    .map_err(|e| input_error(anyhow!("{}: missing or unreadable ({e}); give --sweep", shard.join("plan.json").display())))?;
                match &found {
                    Some(first) if first.points != p.points || first.sweep != p.sweep || first.ensemble != p.ensemble => {
                        return Err(input_error(anyhow!("{}: another sweep, grid or seed set than the first shard's", shard.display())))
                    }
                    Some(_) => {}
                    None => found = Some(p),
                }
            }
            (found.ok_or_else(|| input_error(anyhow!("no shard folders given")))?, None)
        }
    };
    let store = Store::new(a.out.clone());
    let shards: Vec<Store> = a.shards.iter().map(|d| Store::new(d.clone())).collect();
    for (shard, sl) in a.shards.iter().zip(&shards) {
        if !sl.cells().is_dir() {
            return Err(input_error(anyhow!("{}: no cells/ folder: not a sweep output", shard.display())));
        }
    }
    // Each point's ensemble, grown as the runner grew it, from the cells the shards (or the
    // output folder) hold; nothing is written before every ensemble is complete.
    let mut sources: Vec<(String, Option<usize>)> = Vec::new();
    let found = plan.ensembles(|h| {
        let from = shards.iter().position(|sl| sl.dir != store.dir && sl.load_cell(h).is_some());
        let mut rec = match from {
            Some(k) => shards[k].load_cell(h),
            None => store.load_cell(h),
        }?;
        // Labels by the current classifier decide which seeds an ensemble needs.
        let src = from.map(|k| &shards[k]).unwrap_or(&store);
        src.label_in_memory(&mut rec, &labeller).ok()?;
        sources.push((h.to_string(), from));
        Some(rec)
    });
    if let Err(missing) = found {
        return Err(anyhow!("the ensembles of {missing} of {} point(s) need cells missing from the shards: run the missing shards, then merge again", plan.points.len()).into());
    }
    let head = plan.head(&labeller);
    store.claim_name(&head.sweep, &head.title).map_err(input_error)?;
    for (h, from) in &sources {
        if let Some(sl) = from.map(|k| &shards[k]) {
            fs::copy(sl.cell_csv(h), store.cell_csv(h))?;
            fs::copy(sl.cell_json(h), store.cell_json(h))?;
        }
    }
    // The output folder's copies, labelled by the current classifier.
    let ensembles = plan
        .ensembles(|h| {
            let mut rec = store.load_cell(h)?;
            store.update_labels(&mut rec, &labeller, false).ok()?;
            Some(rec)
        })
        .map_err(|missing| anyhow!("{}: {missing} point(s) unreadable after copying", store.dir.display()))?;
    let name = head.sweep.clone();
    let d = diagram::diagram_from(head, &ensembles);
    diagram::write_diagram(&a.out, &d)?;
    PlanFile { fidelity_settings: None, shard: None, ..plan }.write(&store)?;
    if a.plot {
        slipmap_plot::diagram::plot_diagram(&d, &a.out.join(&name), kd)?;
    }
    eprintln!("merged {} points ({} seed cells) into {}", d.cells.len(), sources.len(), a.out.join("diagram.json").display());
    Ok(())
}


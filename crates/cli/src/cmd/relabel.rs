//! `slipmap relabel DIR`: reclassify every stored signal of a sweep folder with the current
//! classifier and rewrite the cells' labels and diagram.json, simulating nothing.

use std::path::PathBuf;

use clap::Args;
use slipmap_sweep::{Labeller, Store};

use crate::{input_error, Failure};

#[derive(Args, Debug)]
pub struct RelabelArgs {
    /// A sweep output folder (cells/, plan.json); redraw its figure with `slipmap plot DIR`.
    pub dir: PathBuf,
}

pub fn relabel(a: RelabelArgs) -> Result<(), Failure> {
    if !a.dir.join("plan.json").is_file() {
        return Err(input_error(anyhow::anyhow!("{}: no plan.json: not a sweep output folder (give the --out of a sweep)", a.dir.display())));
    }
    let _lock = crate::lock_folder(&a.dir)?;
    let labeller = Labeller::default();
    let done = slipmap_sweep::relabel(&Store::new(a.dir.clone()), &labeller).map_err(input_error)?;
    let id = labeller.id();
    match &done.diagram {
        Some(_) => eprintln!(
            "relabelled {} cell(s) with {} (thresholds {}); rewrote {}",
            done.cells,
            id.version,
            id.thresholds_digest,
            a.dir.join("diagram.json").display()
        ),
        None => eprintln!("relabelled {} cell(s) with {} (thresholds {}); a shard: no diagram", done.cells, id.version, id.thresholds_digest),
    }
    Ok(())
}

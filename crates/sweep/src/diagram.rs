//! The diagram: a sweep's cells in canonical order, each with its region, as `diagram.json`.

use std::collections::HashMap;
use std::fs;
use std::path::Path;

use serde::{Deserialize, Serialize};
use slipmap_classify::Region;
use slipmap_engine::Stiffness;

use crate::cell::{kc_serde, CellRecord};
use crate::error::{Error, IoPath, Result};
use crate::key::{ClassifierId, Labeller};
use crate::cell::RunStatus;
use crate::sweep_plan::{SignalChoice, SweepPlan, CELL_RULES};

/// `diagram.json`: the machine-readable diagram. Holds no wall times, so it is identical byte for
/// byte whatever the thread count, shard split or interruption.
#[derive(Serialize, Deserialize, Clone, Debug)]
pub struct Diagram {
    pub sweep: String,
    pub title: String,
    pub fidelity: String,
    /// Which force the `region` fields classify: "grains" or "spring".
    pub signal: SignalChoice,
    pub engine_version: String,
    pub cell_rules: String,
    /// The classifier that labelled every cell: its version and the digest of its thresholds.
    pub classifier: ClassifierId,
    pub cells: Vec<DiagramCell>,
}

#[derive(Serialize, Deserialize, Clone, Debug)]
pub struct DiagramCell {
    #[serde(with = "kc_serde")]
    pub kc: Stiffness,
    pub rate: f64,
    pub seed: u64,
    pub region: Region,
    pub confidence: f64,
    pub region_grains: Region,
    pub region_spring: Region,
    pub confidence_grains: f64,
    pub confidence_spring: f64,
    pub status: RunStatus,
    pub sim_time_s: f64,
    pub discarded_s: f64,
    pub stopped_early: bool,
    pub cover_drift_d: f64,
    pub hash: String,
}

/// What a diagram says about its sweep, besides its cells.
pub struct DiagramHead {
    pub sweep: String,
    pub title: String,
    pub fidelity: String,
    pub signal: SignalChoice,
    pub classifier: ClassifierId,
}

impl DiagramHead {
    /// What the diagram of `plan`, labelled by `labeller`, says besides its cells.
    pub fn of(plan: &SweepPlan, labeller: &Labeller) -> DiagramHead {
        DiagramHead {
            sweep: plan.file.name.clone(),
            title: plan.file.title.clone(),
            fidelity: plan.fidelity_name.clone(),
            signal: plan.signal,
            classifier: labeller.id(),
        }
    }
}

/// The diagram of a sweep's `records`, labelled by `labeller`.
pub fn diagram(plan: &SweepPlan, records: &[CellRecord], labeller: &Labeller) -> Diagram {
    let head = DiagramHead::of(plan, labeller);
    let order: Vec<String> = plan.cells.iter().map(|c| c.hash.clone()).collect();
    diagram_from(head, &order, records)
}

/// The diagram of `records` in the canonical cell order `order` (hashes).
pub fn diagram_from(head: DiagramHead, order: &[String], records: &[CellRecord]) -> Diagram {
    let by_hash: HashMap<&str, &CellRecord> = records.iter().map(|r| (r.hash.as_str(), r)).collect();
    let cells = order
        .iter()
        .filter_map(|h| by_hash.get(h.as_str()))
        .map(|r| {
            let (region, confidence) = r.region(head.signal);
            DiagramCell {
                kc: r.kc,
                rate: r.rate,
                seed: r.seed,
                region,
                confidence,
                region_grains: r.region_grains,
                region_spring: r.region_spring,
                confidence_grains: r.confidence_grains,
                confidence_spring: r.confidence_spring,
                status: r.status,
                sim_time_s: r.sim_time_s,
                discarded_s: r.discarded_s,
                stopped_early: r.stopped_early,
                cover_drift_d: r.cover_drift_d,
                hash: r.hash.clone(),
            }
        })
        .collect();
    Diagram {
        sweep: head.sweep,
        title: head.title,
        fidelity: head.fidelity,
        signal: head.signal,
        engine_version: slipmap_engine::ENGINE_VERSION.into(),
        cell_rules: CELL_RULES.into(),
        classifier: head.classifier,
        cells,
    }
}

pub fn write_diagram(dir: &Path, d: &Diagram) -> Result<()> {
    crate::atomic::write_json(&dir.join("diagram.json"), d, "diagram.json")
}

/// Read `DIR/diagram.json` (or the diagram file given).
pub fn read_diagram(dir: &Path) -> Result<Diagram> {
    let p = if dir.is_dir() { dir.join("diagram.json") } else { dir.to_path_buf() };
    let bytes = fs::read(&p).reading(&p)?;
    serde_json::from_slice(&bytes).map_err(|source| Error::NotJson { path: p, what: "a slipmap diagram", source })
}


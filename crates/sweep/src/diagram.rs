//! The diagram: a sweep's cells in canonical order, each an ensemble of seeds with its majority
//! region, as `diagram.json`.

use std::fs;
use std::path::Path;

use serde::{Deserialize, Serialize};
use slipmap_classify::Region;
use slipmap_engine::Stiffness;

use crate::cell::{kc_serde, CellRecord};
use crate::error::{Error, IoPath, Result};
use crate::key::{Bandwidth, ClassifierId, Labeller};
use crate::cell::RunStatus;
use crate::ensemble::{CellRegion, EnsembleRule, Tally};
use crate::runner::Ensemble;
use crate::sweep_plan::{point_order, Point, SignalChoice, SweepPlan, CELL_RULES};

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
    /// The sensor bandwidth of the `grains-lowpass` labels.
    pub sensor_bandwidth: Bandwidth,
    /// How many seeds a cell runs and when it adds one (crate::ensemble).
    pub ensemble: EnsembleRule,
    /// One cell per (K_c, rate), in canonical order (K_c, ∞ last, then rate).
    pub cells: Vec<DiagramCell>,
}

/// A diagram cell: one (K_c, rate) and its ensemble of seeds.
#[derive(Serialize, Deserialize, Clone, Debug)]
pub struct DiagramCell {
    #[serde(with = "kc_serde")]
    pub kc: Stiffness,
    /// Shear rate V/d (d/s).
    pub rate: f64,
    /// Added by boundary refinement (`--refine`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub refined: bool,
    /// The majority of the diagram's signal over the seeds, or `mixed` (crate::ensemble).
    pub region: CellRegion,
    /// The majority's share of the seeds (the most frequent label's share when mixed).
    pub agreement: f64,
    /// Whether the majority is decided by the Wilson rule (else the cell ran to its cap).
    pub decided: bool,
    /// Seeds the cell needed (its ensemble's size).
    pub seeds_run: usize,
    /// The majority and agreement of each force.
    pub region_grains: CellRegion,
    pub agreement_grains: f64,
    pub region_spring: CellRegion,
    pub agreement_spring: f64,
    pub region_lowpass: CellRegion,
    pub agreement_lowpass: f64,
    /// The seeds in order: their labels and how their runs went.
    pub seeds: Vec<SeedLabel>,
}

/// One seed of a diagram cell.
#[derive(Serialize, Deserialize, Clone, Debug)]
pub struct SeedLabel {
    pub seed: u64,
    /// The diagram's signal's region and confidence.
    pub region: Region,
    pub confidence: f64,
    pub region_grains: Region,
    pub confidence_grains: f64,
    pub region_spring: Region,
    pub confidence_spring: f64,
    pub region_lowpass: Region,
    pub confidence_lowpass: f64,
    pub status: RunStatus,
    pub sim_time_s: f64,
    pub discarded_s: f64,
    pub stopped_early: bool,
    pub cover_drift_d: f64,
    /// The cell record's name in the store (`cells/<hash>.json`).
    pub hash: String,
}

impl DiagramCell {
    /// The cell of one point's ensemble, classified by `signal`.
    pub fn of(point: &Point, records: &[CellRecord], signal: SignalChoice, rule: &EnsembleRule) -> DiagramCell {
        let labels = |s: SignalChoice| records.iter().map(|r| r.region(s).0).collect::<Vec<_>>();
        let main = Tally::of(&labels(signal));
        let grains = Tally::of(&labels(SignalChoice::Grains));
        let spring = Tally::of(&labels(SignalChoice::Spring));
        let lowpass = Tally::of(&labels(SignalChoice::GrainsLowpass));
        DiagramCell {
            kc: point.kc,
            rate: point.rate,
            refined: point.refined,
            region: main.region(),
            agreement: main.share(),
            decided: main.decided(rule.wilson_z),
            seeds_run: records.len(),
            region_grains: grains.region(),
            agreement_grains: grains.share(),
            region_spring: spring.region(),
            agreement_spring: spring.share(),
            region_lowpass: lowpass.region(),
            agreement_lowpass: lowpass.share(),
            seeds: records
                .iter()
                .map(|r| {
                    let (region, confidence) = r.region(signal);
                    SeedLabel {
                        seed: r.seed,
                        region,
                        confidence,
                        region_grains: r.region_grains,
                        confidence_grains: r.confidence_grains,
                        region_spring: r.region_spring,
                        confidence_spring: r.confidence_spring,
                        region_lowpass: r.region_lowpass,
                        confidence_lowpass: r.confidence_lowpass,
                        status: r.status,
                        sim_time_s: r.sim_time_s,
                        discarded_s: r.discarded_s,
                        stopped_early: r.stopped_early,
                        cover_drift_d: r.cover_drift_d,
                        hash: r.hash.clone(),
                    }
                })
                .collect(),
        }
    }

    /// Whether every seed's run ended by the guard (drawn as a cross).
    pub fn all_failed(&self) -> bool {
        !self.seeds.is_empty() && self.seeds.iter().all(|s| s.status != RunStatus::Ok)
    }
}

/// What a diagram says about its sweep, besides its cells.
pub struct DiagramHead {
    pub sweep: String,
    pub title: String,
    pub fidelity: String,
    pub signal: SignalChoice,
    pub classifier: ClassifierId,
    pub bandwidth: Bandwidth,
    pub ensemble: EnsembleRule,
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
            bandwidth: labeller.bandwidth,
            ensemble: plan.ensemble,
        }
    }
}

/// The diagram of a sweep's `ensembles`, labelled by `labeller`.
pub fn diagram(plan: &SweepPlan, ensembles: &[Ensemble], labeller: &Labeller) -> Diagram {
    diagram_from(DiagramHead::of(plan, labeller), ensembles)
}

/// The diagram of `ensembles`, in canonical point order whatever the order given.
pub fn diagram_from(head: DiagramHead, ensembles: &[Ensemble]) -> Diagram {
    let mut sorted: Vec<&Ensemble> = ensembles.iter().collect();
    sorted.sort_by(|a, b| point_order(&a.point).partial_cmp(&point_order(&b.point)).unwrap_or(std::cmp::Ordering::Equal));
    let cells = sorted.iter().map(|e| DiagramCell::of(&e.point, &e.records, head.signal, &head.ensemble)).collect();
    Diagram {
        sweep: head.sweep,
        title: head.title,
        fidelity: head.fidelity,
        signal: head.signal,
        engine_version: slipmap_engine::ENGINE_VERSION.into(),
        cell_rules: CELL_RULES.into(),
        classifier: head.classifier,
        sensor_bandwidth: head.bandwidth,
        ensemble: head.ensemble,
        cells,
    }
}

impl Diagram {
    /// The same diagram classified by another of its three signals: every cell's region,
    /// agreement and decision from its seeds' labels of `signal` (all three are in every cell).
    pub fn for_signal(&self, signal: SignalChoice) -> Diagram {
        let mut d = self.clone();
        d.signal = signal;
        for c in &mut d.cells {
            let labels: Vec<Region> = c
                .seeds
                .iter_mut()
                .map(|s| {
                    (s.region, s.confidence) = match signal {
                        SignalChoice::Grains => (s.region_grains, s.confidence_grains),
                        SignalChoice::Spring => (s.region_spring, s.confidence_spring),
                        SignalChoice::GrainsLowpass => (s.region_lowpass, s.confidence_lowpass),
                    };
                    s.region
                })
                .collect();
            let t = Tally::of(&labels);
            (c.region, c.agreement, c.decided) = (t.region(), t.share(), t.decided(self.ensemble.wilson_z));
        }
        d
    }
}

/// A point's ensemble from stored cells, grown as the runner grows it: `hashes` are its cells for
/// seeds B+1 … B+cap, `load` reads one (labelled by the current classifier). Err names the first
/// cell the rule needs that `load` does not have.
pub fn ensemble_from_store(point: &Point, hashes: &[String], rule: &EnsembleRule, signal: SignalChoice, mut load: impl FnMut(&str) -> Option<CellRecord>) -> Result<Ensemble, String> {
    let mut e = Ensemble { point: *point, records: Vec::new() };
    while rule.wants_more(&e.labels(signal)) {
        let Some(h) = hashes.get(e.records.len()) else { break };
        e.records.push(load(h).ok_or_else(|| h.clone())?);
    }
    Ok(e)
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


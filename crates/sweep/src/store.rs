//! The store: a sweep's content-addressed output folder. `cells/<hash>.json` is a finished cell,
//! `cells/<hash>.csv` its signal, `packings/` the prepared packings the cells share,
//! `sweep.json` which sweep owns the folder.

use std::collections::HashMap;
use std::fs;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

use slipmap_engine::{packing_key, prepare, Packing, Plan};

use crate::cell::CellRecord;
use crate::diagram::{diagram_from, write_diagram, Diagram, DiagramHead};
use crate::error::{Error, IoPath, Result};
use crate::key::Labeller;
use serde::{Deserialize, Serialize};

use crate::diagram::ensemble_from_store;
use crate::ensemble::EnsembleRule;
use crate::runner::Ensemble;
use crate::sweep_plan::{Fidelity, Point, SignalChoice, SweepPlan, CELL_RULES};

/// Where a sweep writes.
#[derive(Clone, Debug)]
pub struct Store {
    pub dir: PathBuf,
}

impl Store {
    pub fn new(dir: impl Into<PathBuf>) -> Store {
        Store { dir: dir.into() }
    }
    pub fn cells(&self) -> PathBuf {
        self.dir.join("cells")
    }
    pub fn cell_json(&self, hash: &str) -> PathBuf {
        self.cells().join(format!("{hash}.json"))
    }
    pub fn cell_csv(&self, hash: &str) -> PathBuf {
        self.cells().join(format!("{hash}.csv"))
    }
    pub fn packings(&self) -> PathBuf {
        self.dir.join("packings")
    }

    /// Read a finished cell; None when absent, partial, corrupt or simulated under another key
    /// (its labels may be from another classifier: see [`Store::update_labels`]).
    pub fn load_cell(&self, hash: &str) -> Option<CellRecord> {
        let r = self.read_cell(hash)?;
        (r.hash == hash
            && r.key.simulation.hash() == hash
            && r.rules == CELL_RULES
            && r.engine_version == slipmap_engine::ENGINE_VERSION
            && self.cell_csv(hash).is_file())
        .then_some(r)
    }

    /// A cell record as stored, whatever its keys; None when absent or unreadable.
    fn read_cell(&self, hash: &str) -> Option<CellRecord> {
        serde_json::from_slice(&fs::read(self.cell_json(hash)).ok()?).ok()
    }

    /// Relabel `rec` from its stored signal with `labeller` and store it, unless its labels
    /// already are `labeller`'s (or `force`). Returns whether it relabelled.
    pub fn update_labels(&self, rec: &mut CellRecord, labeller: &Labeller, force: bool) -> Result<bool> {
        if !force && labeller.made(&rec.key.label) {
            return Ok(false);
        }
        let csv = self.cell_csv(&rec.hash);
        let bytes = fs::read(&csv).reading(&csv)?;
        rec.relabel(&bytes, labeller);
        crate::atomic::write_json(&self.cell_json(&rec.hash), rec, "a cell record")?;
        Ok(true)
    }

    /// Relabel `rec` from its stored signal with `labeller` unless its labels already are
    /// `labeller`'s, without writing anything (a shard being merged stays as it is).
    pub fn label_in_memory(&self, rec: &mut CellRecord, labeller: &Labeller) -> Result<()> {
        if !labeller.made(&rec.key.label) {
            let csv = self.cell_csv(&rec.hash);
            rec.relabel(&fs::read(&csv).reading(&csv)?, labeller);
        }
        Ok(())
    }

    /// Check (or claim) the output folder for this sweep: a folder holding another sweep is refused.
    pub fn claim(&self, plan: &SweepPlan) -> Result<()> {
        self.claim_name(&plan.file.name, &plan.file.title)
    }

    pub fn claim_name(&self, name: &str, title: &str) -> Result<()> {
        fs::create_dir_all(self.cells()).creating(&self.cells())?;
        let marker = self.dir.join("sweep.json");
        let me = serde_json::json!({ "sweep": name, "title": title });
        if let Ok(bytes) = fs::read(&marker) {
            let other: serde_json::Value = serde_json::from_slice(&bytes).unwrap_or_default();
            if other["sweep"] != me["sweep"] {
                return Err(Error::OtherSweep { dir: self.dir.clone(), found: other["sweep"].to_string(), wanted: me["sweep"].to_string() });
            }
        } else {
            crate::atomic::write_json(&marker, &me, "sweep.json")?;
        }
        Ok(())
    }

    /// Remove the leftovers of a killed run (their cells are recomputed).
    pub(crate) fn remove_leftovers(&self) {
        if let Ok(rd) = fs::read_dir(self.cells()) {
            for e in rd.flatten() {
                let name = e.file_name().to_string_lossy().to_string();
                if name.ends_with(".partial") || name.contains(".tmp") {
                    let _ = fs::remove_file(e.path());
                }
            }
        }
    }
}

/// Shared packings: prepared once per key, by whichever cell needs it first.
#[derive(Default)]
pub struct Packings {
    map: Mutex<HashMap<String, Arc<OnceLock<Result<Packing, String>>>>>,
}

impl Packings {
    pub(crate) fn get(&self, plan: &Plan, store: &Store) -> Result<Packing, String> {
        let key = packing_key(&plan.scene);
        let slot = self.map.lock().unwrap().entry(key.clone()).or_default().clone();
        slot.get_or_init(|| {
            let path = store.packings().join(format!("packing-{key}.json"));
            if let Ok(bytes) = fs::read(&path) {
                if let Ok(p) = serde_json::from_slice::<Packing>(&bytes) {
                    if p.key == key {
                        return Ok(p);
                    }
                }
            }
            let p = prepare(plan).map_err(|e| e.to_string())?;
            let _ = fs::create_dir_all(store.packings());
            if let Ok(bytes) = serde_json::to_vec(&p) {
                let _ = crate::atomic::write_atomic(&path, &bytes);
            }
            Ok(p)
        })
        .clone()
    }
}

/// `DIR/plan.json`: the points of a (shard of a) sweep and the cells their ensembles may run, for
/// `merge` and `relabel`. Fields in alphabetical order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanFile {
    /// How many seeds a cell runs and when it adds one.
    pub ensemble: EnsembleRule,
    pub fidelity: String,
    /// The fidelity's settings (absent in a merged folder's plan.json).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fidelity_settings: Option<Fidelity>,
    /// Every point of the whole sweep (refined ones too), in canonical order.
    pub points: Vec<PlanPoint>,
    /// `K/N` of a shard; none for a whole sweep.
    pub shard: Option<String>,
    pub signal: SignalChoice,
    pub sweep: String,
    pub title: String,
}

/// A point of plan.json: the hashes of its cells for seeds B+1 … B+cap.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanPoint {
    #[serde(flatten)]
    pub point: Point,
    pub seed_cells: Vec<String>,
}

impl PlanFile {
    /// The plan.json of `plan` (or of its shard `k` of `n`).
    pub fn of(plan: &SweepPlan, shard: Option<(usize, usize)>) -> Result<PlanFile> {
        let points = plan.points.iter().map(|p| Ok(PlanPoint { point: *p, seed_cells: plan.seed_hashes(p)? })).collect::<Result<_>>()?;
        Ok(PlanFile {
            ensemble: plan.ensemble,
            fidelity: plan.fidelity_name.clone(),
            fidelity_settings: Some(plan.fidelity.clone()),
            points,
            shard: shard.map(|(k, n)| format!("{k}/{n}")),
            signal: plan.signal,
            sweep: plan.file.name.clone(),
            title: plan.file.title.clone(),
        })
    }

    pub fn path(store: &Store) -> PathBuf {
        store.dir.join("plan.json")
    }

    pub fn write(&self, store: &Store) -> Result<()> {
        crate::atomic::write_json(&PlanFile::path(store), self, "plan.json")
    }

    pub fn read(store: &Store) -> Result<PlanFile> {
        let p = PlanFile::path(store);
        let bytes = fs::read(&p).reading(&p)?;
        serde_json::from_slice(&bytes).map_err(|source| Error::NotJson { path: p, what: "a sweep's plan.json (one from before ensembles is not: rerun the sweep)", source })
    }

    /// What a diagram of this plan, labelled by `labeller`, says besides its cells.
    pub fn head(&self, labeller: &Labeller) -> DiagramHead {
        DiagramHead {
            sweep: self.sweep.clone(),
            title: self.title.clone(),
            fidelity: self.fidelity.clone(),
            signal: self.signal,
            classifier: labeller.id(),
            bandwidth: labeller.bandwidth,
            ensemble: self.ensemble,
        }
    }

    /// Every point's ensemble from the cells `load` finds (crate::diagram::ensemble_from_store);
    /// Err counts the points whose ensemble needs a cell `load` does not have.
    pub fn ensembles(&self, mut load: impl FnMut(&str) -> Option<CellRecord>) -> Result<Vec<Ensemble>, usize> {
        let mut out = Vec::new();
        let mut missing = 0;
        for p in &self.points {
            match ensemble_from_store(&p.point, &p.seed_cells, &self.ensemble, self.signal, &mut load) {
                Ok(e) => out.push(e),
                Err(_) => missing += 1,
            }
        }
        if missing > 0 {
            Err(missing)
        } else {
            Ok(out)
        }
    }
}

/// What [`relabel`] did.
pub struct Relabelled {
    /// Cells relabelled (every cell record in `cells/` with its signal).
    pub cells: usize,
    /// The rewritten diagram (absent for a shard's folder, which has none).
    pub diagram: Option<Diagram>,
}

/// Reclassify every stored signal of `store` with `labeller`, rewrite the cell records and, for a
/// whole sweep (plan.json without a shard), `diagram.json`. Simulates nothing: when the new labels
/// make a cell's ensemble want a seed that was never run, it says so (rerun the sweep).
pub fn relabel(store: &Store, labeller: &Labeller) -> Result<Relabelled> {
    let plan = PlanFile::read(store)?;
    let dir = store.cells();
    let mut hashes: Vec<String> = fs::read_dir(&dir)
        .reading(&dir)?
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.strip_suffix(".json").map(String::from))
        .collect();
    hashes.sort();
    let mut records = Vec::new();
    for h in &hashes {
        let Some(mut rec) = store.read_cell(h) else { continue };
        if !store.cell_csv(h).is_file() {
            continue;
        }
        store.update_labels(&mut rec, labeller, true)?;
        records.push(rec);
    }
    let diagram = match plan.shard {
        Some(_) => None,
        None => {
            let ensembles = plan
                .ensembles(|h| store.load_cell(h))
                .map_err(|missing| Error::Incomplete { dir: store.dir.clone(), missing, points: plan.points.len() })?;
            let d = diagram_from(plan.head(labeller), &ensembles);
            write_diagram(&store.dir, &d)?;
            Some(d)
        }
    };
    Ok(Relabelled { cells: records.len(), diagram })
}

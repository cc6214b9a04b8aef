//! The parallel, resumable runner: each cell is simulated, its stationary part classified (both
//! the grains' force and the spring force), and written atomically to `DIR/cells/<hash>.json` with
//! its signal beside it. A rerun skips finished cells; partial or corrupt files are recomputed.

use std::collections::HashMap;
use std::fs;
use std::io::{BufWriter, IsTerminal};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use anyhow::{anyhow, bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use slipmap_classify::{classify, Region, ShearSignal, Streaming, Thresholds};
use slipmap_engine::{engine_from_packing, packing_key, prepare, shear_engine, CsvSink, Flow, Packing, Plan, Sample, Sink, Stiffness, Tee};

use crate::plan::{Cell, SignalChoice, SweepPlan, CELL_RULES};

/// A finished cell, as stored in `DIR/cells/<hash>.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CellRecord {
    pub hash: String,
    pub rules: String,
    pub engine_version: String,
    pub sweep: String,
    #[serde(with = "kc_serde")]
    pub kc: Stiffness,
    pub rate: f64,
    pub seed: u64,
    /// "ok", or "failed" with `error` (the guard stopped the run).
    pub status: String,
    pub error: Option<String>,
    /// Region and confidence of the grains' force and of the spring force.
    pub region_grains: Region,
    pub confidence_grains: f64,
    pub region_spring: Region,
    pub confidence_spring: f64,
    pub planned_s: f64,
    pub sim_time_s: f64,
    pub discarded_s: f64,
    pub stopped_early: bool,
    pub wall_s: f64,
    pub max_overlap_d: f64,
    /// When the guard stopped the cell: which pair kinds overloaded and how.
    #[serde(default)]
    pub guard: Option<GuardStop>,
    /// Cover height change over the classified part (d): a packing that compacts is not stationary.
    pub cover_drift_d: f64,
    /// The classifier reports (JSON schema `slipmap_classify::SCHEMA`).
    pub report_grains: serde_json::Value,
    pub report_spring: serde_json::Value,
    /// The resolved scene (TOML).
    pub scene: String,
}

/// What the overlap guard saw when it stopped a cell (`slipmap_engine::Overload`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct GuardStop {
    /// Kinds of the pairs beyond d/4, sorted: "grain-grain", "grain-blade", "grain-cover", "grain-bottom".
    pub pair_kinds: Vec<String>,
    /// "impact" or "slow", of the worst pair (see `Overload::impact`).
    pub overload: String,
    /// The worst pair's approach speed (cm/s, > 0 closing).
    pub approach_cm_s: f64,
}

impl GuardStop {
    fn of(e: &slipmap_engine::RunError) -> Option<GuardStop> {
        let slipmap_engine::RunError::Overlap { overloads, .. } = e else { return None };
        let worst = overloads.first()?;
        let mut kinds: Vec<_> = overloads.iter().map(|o| o.kind).collect();
        kinds.sort();
        kinds.dedup();
        Some(GuardStop {
            pair_kinds: kinds.iter().map(|k| k.name().to_string()).collect(),
            overload: if worst.impact { "impact" } else { "slow" }.into(),
            approach_cm_s: worst.approach_cm_s,
        })
    }
}

pub mod kc_serde {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    use slipmap_engine::Stiffness;
    pub fn serialize<S: Serializer>(k: &Stiffness, s: S) -> Result<S::Ok, S::Error> {
        k.serialize(s)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Stiffness, D::Error> {
        Stiffness::deserialize(d)
    }
}

impl CellRecord {
    pub fn region(&self, s: SignalChoice) -> (Region, f64) {
        match s {
            SignalChoice::Grains => (self.region_grains, self.confidence_grains),
            SignalChoice::Spring => (self.region_spring, self.confidence_spring),
        }
    }
}

/// Where a sweep writes.
pub struct Layout {
    pub dir: PathBuf,
}

impl Layout {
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
}

/// Read a finished cell; None when absent, partial, corrupt or from other rules.
pub fn load_cell(layout: &Layout, hash: &str) -> Option<CellRecord> {
    let bytes = fs::read(layout.cell_json(hash)).ok()?;
    let r: CellRecord = serde_json::from_slice(&bytes).ok()?;
    (r.hash == hash && r.rules == CELL_RULES && r.engine_version == slipmap_engine::ENGINE_VERSION && layout.cell_csv(hash).is_file())
        .then_some(r)
}

/// Check (or claim) the output folder for this sweep: a folder holding another sweep is refused.
pub fn claim(layout: &Layout, plan: &SweepPlan) -> anyhow::Result<()> {
    claim_name(layout, &plan.file.name, &plan.file.title)
}

pub fn claim_name(layout: &Layout, name: &str, title: &str) -> anyhow::Result<()> {
    fs::create_dir_all(layout.cells()).with_context(|| format!("cannot create {}", layout.cells().display()))?;
    let marker = layout.dir.join("sweep.json");
    let me = serde_json::json!({ "sweep": name, "title": title });
    if let Ok(bytes) = fs::read(&marker) {
        let other: serde_json::Value = serde_json::from_slice(&bytes).unwrap_or_default();
        if other["sweep"] != me["sweep"] {
            bail!(
                "{} holds the cells of sweep {}, not {}: choose another --out or remove it",
                layout.dir.display(),
                other["sweep"],
                me["sweep"]
            );
        }
    } else {
        crate::atomic::write_atomic(&marker, serde_json::to_string_pretty(&me)?.as_bytes())?;
    }
    Ok(())
}

/// When a cell may stop early: once the streaming label r has *held* — sure (confidence ≥ 0.8) and
/// unchanged over at least two evaluations — for `cycles[r]` expected stick-slip cycles. A region
/// whose labels the study found unreliable at any hold has `None`: a cell showing it runs its
/// planned length. The numbers come from `slipmap stopping` (results/stopping/, README "How long
/// must a run be"): calibrated on odd seeds, scored on even ones.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HoldRule {
    /// Hold needed per region, I…V, in expected cycles (`Cell::cycle_s`).
    pub cycles: [Option<f64>; 5],
}

impl HoldRule {
    /// Whether a stream whose trailing sure run is `held` (Streaming::held) may stop, for rows
    /// `row_dt_s` apart and an expected cycle of `cycle_s`.
    pub fn stops(&self, held: Option<(Region, usize, usize)>, row_dt_s: f64, cycle_s: f64) -> bool {
        let Some((region, evaluations, span)) = held else { return false };
        let Some(k) = Region::ALL.iter().position(|r| *r == region) else { return false };
        match self.cycles[k] {
            Some(c) => evaluations >= 2 && span as f64 * row_dt_s >= c * cycle_s,
            None => false,
        }
    }
}

/// The sweeps' rule, from `slipmap stopping` (results/stopping/stopping.md; a test checks that
/// the two agree).
/// Only a region V label proved reliable early (0 of 13 calibration stops wrong at a hold of half
/// a cycle); I–IV flip too often (at least 15 % of their stops wrong at the best hold tried), so cells
/// showing them run their planned length.
pub const SWEEP_HOLD: HoldRule = HoldRule { cycles: [None, None, None, None, Some(0.5)] };

/// Feeds the classified signal to the streaming classifier after the discarded start, and stops
/// the run once its label has held as long as [`SWEEP_HOLD`] asks.
struct EarlyStop {
    discard_step: u64,
    enabled: bool,
    rule: HoldRule,
    row_dt_s: f64,
    cycle_s: f64,
    stream: Streaming,
    stopped: bool,
}

impl Sink for EarlyStop {
    fn record(&mut self, s: &Sample) -> std::io::Result<Flow> {
        if s.step <= self.discard_step || !self.enabled {
            return Ok(Flow::Continue);
        }
        // The label can only change at an evaluation: the rule is asked then, not every sample.
        if self.stream.push(s.t_s, s.f_res_dyn) && self.rule.stops(self.stream.held(), self.row_dt_s, self.cycle_s) {
            self.stopped = true;
            return Ok(Flow::Stop);
        }
        Ok(Flow::Continue)
    }
}

/// Shared packings: prepared once per key, by whichever cell needs it first.
#[derive(Default)]
pub struct Packings {
    map: Mutex<HashMap<String, Arc<OnceLock<Result<Packing, String>>>>>,
}

impl Packings {
    fn get(&self, plan: &Plan, layout: &Layout) -> Result<Packing, String> {
        let key = packing_key(&plan.scene);
        let slot = self.map.lock().unwrap().entry(key.clone()).or_default().clone();
        slot.get_or_init(|| {
            let path = layout.packings().join(format!("packing-{key}.json"));
            if let Ok(bytes) = fs::read(&path) {
                if let Ok(p) = serde_json::from_slice::<Packing>(&bytes) {
                    if p.key == key {
                        return Ok(p);
                    }
                }
            }
            let p = prepare(plan).map_err(|e| e.to_string())?;
            let _ = fs::create_dir_all(layout.packings());
            if let Ok(bytes) = serde_json::to_vec(&p) {
                let _ = crate::atomic::write_atomic(&path, &bytes);
            }
            Ok(p)
        })
        .clone()
    }
}

/// Run one cell to its record (and its signal CSV, written first).
pub fn run_cell(cell: &Cell, sweep: &str, layout: &Layout, packings: &Packings) -> anyhow::Result<CellRecord> {
    let t0 = Instant::now();
    let plan = Plan::new(&cell.scene, None).map_err(|e| anyhow!(e))?;
    let pf = &plan.preflight;
    let packing = packings.get(&plan, layout).map_err(|e| anyhow!("preparing the packing: {e}"))?;
    let mut engine = engine_from_packing(&plan, &packing)?;
    let csv_tmp = layout.cells().join(format!("{}.csv.partial", cell.hash));
    let mut csv = CsvSink::new(BufWriter::new(fs::File::create(&csv_tmp)?));
    let discard_step = (cell.discard_s / pf.dt_s).round() as u64;
    let mut stop = EarlyStop {
        discard_step,
        enabled: cell.early_stop,
        rule: SWEEP_HOLD,
        row_dt_s: pf.sample_every as f64 * pf.dt_s,
        cycle_s: cell.cycle_s,
        stream: Streaming::new(Thresholds::default()),
        stopped: false,
    };
    let outcome = shear_engine(&plan, &mut engine, &mut Tee(&mut csv, &mut stop));
    drop(csv);
    let (status, error, sim_time, overlap) = match &outcome {
        Ok(o) => ("ok", None, o.sim_time_s, o.max_overlap_d),
        Err(e) => ("failed", Some(e.to_string()), engine.step as f64 * pf.dt_s, engine.max_overlap),
    };
    // Classify the stationary part of both forces from the written signal.
    let (mut t, mut fg, mut fs_, mut y) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for v in read_cell_rows(&csv_tmp)?.into_iter().filter(|v| v[0] > cell.discard_s) {
        t.push(v[0]);
        fg.push(v[1]);
        fs_.push(v[3]);
        y.push(v[5]);
    }
    let th = Thresholds::default();
    let judge = |f: &[f64]| -> (Region, f64, serde_json::Value) {
        if f.len() < slipmap_classify::MIN_SAMPLES || status != "ok" {
            return (Region::Undetermined, 0.0, serde_json::Value::Null);
        }
        let sig = ShearSignal { t0: t[0], dt: (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64, values: f.to_vec() };
        let r = classify(&sig, &th);
        (r.region, r.confidence, serde_json::to_value(&r).unwrap_or_default())
    };
    let (rg, cg, jg) = judge(&fg);
    let (rs, cs, js) = judge(&fs_);
    let d = cell.scene.cell.diameter_cm;
    fs::rename(&csv_tmp, layout.cell_csv(&cell.hash))?;
    Ok(CellRecord {
        hash: cell.hash.clone(),
        rules: CELL_RULES.into(),
        engine_version: slipmap_engine::ENGINE_VERSION.into(),
        sweep: sweep.into(),
        kc: cell.kc,
        rate: cell.rate,
        seed: cell.seed,
        status: status.into(),
        error,
        region_grains: rg,
        confidence_grains: cg,
        region_spring: rs,
        confidence_spring: cs,
        planned_s: pf.shear_steps as f64 * pf.dt_s,
        sim_time_s: sim_time,
        discarded_s: cell.discard_s,
        stopped_early: stop.stopped,
        wall_s: t0.elapsed().as_secs_f64(),
        max_overlap_d: overlap,
        guard: outcome.as_ref().err().and_then(GuardStop::of),
        cover_drift_d: if y.len() > 1 { (y[y.len() - 1] - y[0]) / d } else { 0.0 },
        report_grains: jg,
        report_spring: js,
        scene: cell.scene.to_toml(),
    })
}

/// The rows of a cell's signal CSV (t_s, f_res_dyn, f_y_dyn, f_spring_dyn, x, y, vx); rows that are
/// not seven numbers are skipped.
pub fn read_cell_rows(path: &Path) -> std::io::Result<Vec<[f64; 7]>> {
    let text = fs::read_to_string(path)?;
    Ok(text
        .lines()
        .skip(1)
        .filter_map(|line| {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect();
            v.try_into().ok()
        })
        .collect())
}

/// Run the given cells of `plan` into `layout` with `jobs` threads; finished cells are skipped.
/// Returns the records of all given cells (old and new), in the order given.
pub fn run_cells(plan: &SweepPlan, cells: &[&Cell], layout: &Layout, jobs: usize, quiet: bool) -> anyhow::Result<Vec<CellRecord>> {
    claim(layout, plan)?;
    // Leftovers of a killed run are removed; their cells are recomputed.
    if let Ok(rd) = fs::read_dir(layout.cells()) {
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if name.ends_with(".partial") || name.contains(".tmp") {
                let _ = fs::remove_file(e.path());
            }
        }
    }
    let mut todo: Vec<&Cell> = cells.iter().copied().filter(|c| load_cell(layout, &c.hash).is_none()).collect();
    // Longest cells first, one cell per task: the last cells to finish are short ones, so both
    // threads stay busy to the end. The order of work never reaches the results.
    let cost = |c: &Cell| slipmap_engine::preflight(&c.scene, None).estimated_wall_s;
    todo.sort_by(|a, b| cost(b).total_cmp(&cost(a)).then_with(|| a.hash.cmp(&b.hash)));
    let show = !quiet && std::io::stderr().is_terminal();
    let bar = if show { ProgressBar::new(cells.len() as u64) } else { ProgressBar::hidden() };
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} cells, {msg}, ETA {eta}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(plan.file.name.clone());
    bar.set_position((cells.len() - todo.len()) as u64);
    let running = AtomicUsize::new(0);
    bar.set_message("0 running");
    let packings = Packings::default();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs.max(1)).build()?;
    let results: Vec<anyhow::Result<()>> = pool.install(|| {
        todo.par_iter()
            .with_max_len(1)
            .map(|cell| {
                let n = running.fetch_add(1, Ordering::SeqCst) + 1;
                bar.set_message(format!("{n} running"));
                let rec = run_cell(cell, &plan.file.name, layout, &packings)
                    .with_context(|| format!("cell K_c = {}, rate = {} d/s, seed {}", cell.kc, cell.rate, cell.seed))?;
                crate::atomic::write_atomic(&layout.cell_json(&cell.hash), serde_json::to_string_pretty(&rec)?.as_bytes())?;
                let n = running.fetch_sub(1, Ordering::SeqCst) - 1;
                bar.set_message(format!("{n} running"));
                bar.inc(1);
                Ok(())
            })
            .collect()
    });
    bar.finish_and_clear();
    for r in results {
        r?;
    }
    cells
        .iter()
        .map(|c| load_cell(layout, &c.hash).ok_or_else(|| anyhow!("cell {} missing after the run", c.hash)))
        .collect()
}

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
    pub status: String,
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
}

pub fn diagram(plan: &SweepPlan, records: &[CellRecord]) -> Diagram {
    let head = DiagramHead {
        sweep: plan.file.name.clone(),
        title: plan.file.title.clone(),
        fidelity: plan.fidelity_name.clone(),
        signal: plan.signal,
    };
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
                status: r.status.clone(),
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
        cells,
    }
}

pub fn write_diagram(dir: &Path, d: &Diagram) -> anyhow::Result<()> {
    crate::atomic::write_atomic(&dir.join("diagram.json"), serde_json::to_string_pretty(d)?.as_bytes())
}

pub fn read_diagram(dir: &Path) -> anyhow::Result<Diagram> {
    let p = if dir.is_dir() { dir.join("diagram.json") } else { dir.to_path_buf() };
    let bytes = fs::read(&p).with_context(|| format!("cannot read {}", p.display()))?;
    serde_json::from_slice(&bytes).with_context(|| format!("{} is not a slipmap diagram", p.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_label_stops_a_cell_only_after_holding_its_regions_cycles() {
        let rule = HoldRule { cycles: [Some(2.0), None, Some(0.5), None, None] };
        // Rows 0.01 s apart, cycles of 1 s: region I needs 200 rows of hold, III 50.
        assert!(!rule.stops(None, 0.01, 1.0));
        assert!(!rule.stops(Some((Region::I, 5, 199)), 0.01, 1.0));
        assert!(rule.stops(Some((Region::I, 5, 200)), 0.01, 1.0));
        // One evaluation is no hold, however long the record.
        assert!(!rule.stops(Some((Region::I, 1, 10_000)), 0.01, 1.0));
        // A region the study found unreliable never stops a cell.
        assert!(!rule.stops(Some((Region::II, 50, 1_000_000)), 0.01, 1.0));
        assert!(rule.stops(Some((Region::III, 2, 50)), 0.01, 1.0));
        assert!(!rule.stops(Some((Region::Undetermined, 9, 1_000_000)), 0.01, 1.0));
    }

    #[test]
    fn the_sweeps_rule_is_the_calibrated_one_in_results() {
        // results/stopping/stopping.json is written by `slipmap stopping`; the constant must be it.
        let text = include_str!("../../../results/stopping/stopping.json");
        let v: serde_json::Value = serde_json::from_str(text).unwrap();
        let calibrated: Vec<Option<f64>> = serde_json::from_value(v["rule"]["cycles"].clone()).unwrap();
        assert_eq!(calibrated, SWEEP_HOLD.cycles.to_vec());
    }
}

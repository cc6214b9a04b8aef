//! A cell: one resolved scene simulated, its stationary part classified (both the grains' force
//! and the spring force), and the record stored as `cells/<hash>.json` beside its signal.

use std::fs;
use std::io::BufWriter;
use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};
use slipmap_classify::{classify, Region, ShearSignal, Streaming};
use slipmap_engine::{engine_from_packing, shear_engine, CsvSink, Plan, Stiffness, Tee};

use crate::error::{Error, IoPath, Result};
use crate::key::{signal_digest, CellKey, LabelKey, Labeller};
use crate::stopping::{stop_thresholds, EarlyStop, SWEEP_HOLD};
use crate::store::{Packings, Store};
use crate::sweep_plan::{Cell, SignalChoice, CELL_RULES};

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
    /// `ok`, or `failed` with `error` (the guard stopped the run).
    pub status: RunStatus,
    pub error: Option<String>,
    /// Region and confidence of the grains' force and of the spring force.
    pub region_grains: Region,
    pub confidence_grains: f64,
    pub region_spring: Region,
    pub confidence_spring: f64,
    /// Region and confidence of the grains' force through the sensor's bandwidth (`key.label`
    /// names it); undetermined in records labelled before it existed (they are relabelled).
    #[serde(default = "undetermined")]
    pub region_lowpass: Region,
    #[serde(default)]
    pub confidence_lowpass: f64,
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
    #[serde(default)]
    pub report_lowpass: serde_json::Value,
    /// The resolved scene (TOML).
    pub scene: String,
    /// Both keys in full: what the signal and what the labels depend on. `hash` is the simulation
    /// key's hash (the file name), `label_hash` the label key's.
    pub key: CellKey,
    pub label_hash: String,
}

/// How a cell's run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunStatus {
    /// Ran its planned length, or stopped early by the hold rule.
    Ok,
    /// The guard stopped it (`error` says why): its labels are undetermined.
    Failed,
}

fn undetermined() -> Region {
    Region::Undetermined
}

/// The labels of one stored signal: region, confidence and report of its three signals.
struct Labels {
    region_grains: Region,
    confidence_grains: f64,
    report_grains: serde_json::Value,
    region_spring: Region,
    confidence_spring: f64,
    report_spring: serde_json::Value,
    region_lowpass: Region,
    confidence_lowpass: f64,
    report_lowpass: serde_json::Value,
}

/// A force sensor's view of a signal sampled every `dt_s`: a second-order Butterworth low-pass
/// at `cutoff_hz` (bilinear transform with prewarping, Q = 1/√2), run causally from the first
/// sample, which it starts at rest on. At or above the Nyquist frequency the signal is returned
/// as it is (the sensor sees all the record holds). Deterministic: one pass in sample order.
pub fn sensor_lowpass(x: &[f64], dt_s: f64, cutoff_hz: f64) -> Vec<f64> {
    let fs = 1.0 / dt_s;
    if x.is_empty() || !(cutoff_hz > 0.0 && cutoff_hz < 0.5 * fs) {
        return x.to_vec();
    }
    let k = (std::f64::consts::PI * cutoff_hz / fs).tan();
    let q = std::f64::consts::FRAC_1_SQRT_2;
    let norm = 1.0 / (1.0 + k / q + k * k);
    let b0 = k * k * norm;
    let (b1, b2) = (2.0 * b0, b0);
    let a1 = 2.0 * (k * k - 1.0) * norm;
    let a2 = (1.0 - k / q + k * k) * norm;
    let (mut x1, mut x2, mut y1, mut y2) = (x[0], x[0], x[0], x[0]);
    x.iter()
        .map(|&x0| {
            let y0 = b0 * x0 + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            (x2, x1, y2, y1) = (x1, x0, y1, y0);
            y0
        })
        .collect()
}

/// Classify the stationary part (t > `discard_s`) of a cell's rows: the grains' force raw and
/// through the labeller's sensor bandwidth (filtered over the whole record, so the filter's start
/// lies in the discarded part), and the spring force. A failed run, or one too short, is
/// undetermined. `cycle_s`: the cell's expected cycle (for a bandwidth given per cycle).
fn label(rows: &[[f64; 7]], discard_s: f64, cycle_s: f64, status: RunStatus, labeller: &Labeller) -> Labels {
    let th = &labeller.thresholds;
    let row_dt = if rows.len() > 1 { (rows[rows.len() - 1][0] - rows[0][0]) / (rows.len() - 1) as f64 } else { 1.0 };
    let all_grains: Vec<f64> = rows.iter().map(|v| v[1]).collect();
    let seen = sensor_lowpass(&all_grains, row_dt, labeller.bandwidth.cutoff_hz(cycle_s));
    let (mut t, mut fg, mut fs_, mut fl) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (v, l) in rows.iter().zip(&seen).filter(|(v, _)| v[0] > discard_s) {
        t.push(v[0]);
        fg.push(v[1]);
        fs_.push(v[3]);
        fl.push(*l);
    }
    let judge = |f: &[f64]| -> (Region, f64, serde_json::Value) {
        if f.len() < slipmap_classify::MIN_SAMPLES || status != RunStatus::Ok {
            return (Region::Undetermined, 0.0, serde_json::Value::Null);
        }
        let sig = ShearSignal { t0: t[0], dt: (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64, values: f.to_vec() };
        let r = classify(&sig, th);
        (r.region, r.confidence, serde_json::to_value(&r).unwrap_or_default())
    };
    let (region_grains, confidence_grains, report_grains) = judge(&fg);
    let (region_spring, confidence_spring, report_spring) = judge(&fs_);
    let (region_lowpass, confidence_lowpass, report_lowpass) = judge(&fl);
    Labels { region_grains, confidence_grains, report_grains, region_spring, confidence_spring, report_spring, region_lowpass, confidence_lowpass, report_lowpass }
}

impl CellRecord {
    /// Label this cell again from its stored signal (`csv`, the bytes of `cells/<hash>.csv`)
    /// with `labeller`, and record the new label key.
    pub fn relabel(&mut self, csv: &[u8], labeller: &Labeller) {
        let cycle_s = self.key.simulation.run_length.cycle_s;
        let l = label(&parse_cell_rows(&String::from_utf8_lossy(csv)), self.discarded_s, cycle_s, self.status, labeller);
        self.region_grains = l.region_grains;
        self.confidence_grains = l.confidence_grains;
        self.report_grains = l.report_grains;
        self.region_spring = l.region_spring;
        self.confidence_spring = l.confidence_spring;
        self.report_spring = l.report_spring;
        self.region_lowpass = l.region_lowpass;
        self.confidence_lowpass = l.confidence_lowpass;
        self.report_lowpass = l.report_lowpass;
        self.key.label = LabelKey { signal_sha256: signal_digest(csv), classifier: labeller.id(), bandwidth: Some(labeller.bandwidth) };
        self.label_hash = self.key.label.hash();
    }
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
            SignalChoice::GrainsLowpass => (self.region_lowpass, self.confidence_lowpass),
        }
    }
}

/// Run one cell to its record (and its signal CSV, written first).
pub fn run_cell(cell: &Cell, sweep: &str, store: &Store, packings: &Packings, labeller: &Labeller) -> Result<CellRecord> {
    let t0 = Instant::now();
    let plan = Plan::new(&cell.scene, None).map_err(|e| Error::Engine(e.to_string()))?;
    let pf = &plan.preflight;
    let packing = packings.get(&plan, store).map_err(|e| Error::Engine(format!("preparing the packing: {e}")))?;
    let mut engine = engine_from_packing(&plan, &packing).map_err(|e| Error::Engine(e.to_string()))?;
    let csv_tmp = store.cells().join(format!("{}.csv.partial", cell.hash));
    let mut csv = CsvSink::new(BufWriter::new(fs::File::create(&csv_tmp).creating(&csv_tmp)?));
    let discard_step = (cell.discard_s / pf.dt_s).round() as u64;
    let mut stop = EarlyStop {
        discard_step,
        enabled: cell.early_stop,
        rule: SWEEP_HOLD,
        row_dt_s: pf.sample_every as f64 * pf.dt_s,
        cycle_s: cell.cycle_s,
        stream: Streaming::new(stop_thresholds()),
        stopped: false,
    };
    let outcome = shear_engine(&plan, &mut engine, &mut Tee(&mut csv, &mut stop));
    drop(csv);
    let (status, error, sim_time, overlap) = match &outcome {
        Ok(o) => (RunStatus::Ok, None, o.sim_time_s, o.max_overlap_d),
        Err(e) => (RunStatus::Failed, Some(e.to_string()), engine.step_number() as f64 * pf.dt_s, engine.max_overlap()),
    };
    // Classify the stationary part of both forces from the written signal.
    let bytes = fs::read(&csv_tmp).reading(&csv_tmp)?;
    let rows = parse_cell_rows(&String::from_utf8_lossy(&bytes));
    let l = label(&rows, cell.discard_s, cell.cycle_s, status, labeller);
    let y: Vec<f64> = rows.iter().filter(|v| v[0] > cell.discard_s).map(|v| v[5]).collect();
    let d = cell.scene.cell.diameter_cm;
    fs::rename(&csv_tmp, store.cell_csv(&cell.hash)).map_err(|source| Error::Rename { path: store.cell_csv(&cell.hash), source })?;
    let label_key = LabelKey { signal_sha256: signal_digest(&bytes), classifier: labeller.id(), bandwidth: Some(labeller.bandwidth) };
    Ok(CellRecord {
        hash: cell.hash.clone(),
        rules: CELL_RULES.into(),
        engine_version: slipmap_engine::ENGINE_VERSION.into(),
        sweep: sweep.into(),
        kc: cell.kc,
        rate: cell.rate,
        seed: cell.seed,
        status,
        error,
        region_grains: l.region_grains,
        confidence_grains: l.confidence_grains,
        region_spring: l.region_spring,
        confidence_spring: l.confidence_spring,
        region_lowpass: l.region_lowpass,
        confidence_lowpass: l.confidence_lowpass,
        planned_s: pf.shear_steps as f64 * pf.dt_s,
        sim_time_s: sim_time,
        discarded_s: cell.discard_s,
        stopped_early: stop.stopped,
        wall_s: t0.elapsed().as_secs_f64(),
        max_overlap_d: overlap,
        guard: outcome.as_ref().err().and_then(GuardStop::of),
        cover_drift_d: if y.len() > 1 { (y[y.len() - 1] - y[0]) / d } else { 0.0 },
        report_grains: l.report_grains,
        report_spring: l.report_spring,
        report_lowpass: l.report_lowpass,
        scene: cell.scene.to_toml(),
        label_hash: label_key.hash(),
        key: CellKey { simulation: cell.key.clone(), label: label_key },
    })
}

/// The rows of a cell's signal CSV (t_s, f_res_dyn, f_y_dyn, f_spring_dyn, x, y, vx); rows that are
/// not seven numbers are skipped.
pub fn read_cell_rows(path: &Path) -> std::io::Result<Vec<[f64; 7]>> {
    Ok(parse_cell_rows(&fs::read_to_string(path)?))
}

/// The rows of a cell's signal CSV text (see [`read_cell_rows`]).
pub fn parse_cell_rows(text: &str) -> Vec<[f64; 7]> {
    text.lines()
        .skip(1)
        .filter_map(|line| {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect();
            v.try_into().ok()
        })
        .collect()
}


#[cfg(test)]
mod tests {
    use super::sensor_lowpass;

    /// The steady amplitude of a sine of `f` Hz through the low-pass (last quarter of 40 periods).
    fn gain(f: f64, cutoff: f64) -> f64 {
        let dt = 1e-4;
        let n = (40.0 / f / dt) as usize;
        let x: Vec<f64> = (0..n).map(|i| (2.0 * std::f64::consts::PI * f * i as f64 * dt).sin()).collect();
        let y = sensor_lowpass(&x, dt, cutoff);
        y[3 * n / 4..].iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    #[test]
    fn the_sensor_passes_slow_cycles_and_removes_fast_spikes_as_a_butterworth_does() {
        // |H(f)| = 1/√(1 + (f/fc)⁴) for a second-order Butterworth (bilinear: close below fs/10).
        for (f, want) in [(10.0, 1.0 / (1.0f64 + 1e-4).sqrt()), (100.0, std::f64::consts::FRAC_1_SQRT_2), (1000.0, 1.0 / (1.0f64 + 1e4).sqrt())] {
            let g = gain(f, 100.0);
            assert!((g - want).abs() < 0.01 * want.max(0.01) + 2e-3, "{f} Hz: gain {g}, expected {want}");
        }
        // A constant passes unchanged from the first sample (the filter starts at rest on it).
        let c = sensor_lowpass(&[2.5; 100], 1e-3, 10.0);
        assert!(c.iter().all(|v| (v - 2.5).abs() < 1e-12));
        // At or above Nyquist: the record as it is.
        let x = [1.0, -1.0, 3.0];
        assert_eq!(sensor_lowpass(&x, 1e-3, 500.0), x.to_vec());
    }
}

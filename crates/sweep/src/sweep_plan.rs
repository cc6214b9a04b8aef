//! Sweep files: parse → validate → plan the cells (PHYSICS.md §5 for the run-length rule).
//!
//! A sweep file names a base scene (a scene file's contents under `[scene]`), a grid of K_c and
//! shear rates, which signal the figures classify, and two fidelity levels. Every cell is one
//! resolved scene; its identity is the hash of its [`SimulationKey`] (the scene with its seed, the
//! engine version, the run-length rule and the stop rule), so a finished cell is never recomputed
//! and a changed one always is; a changed classifier only relabels it (crate::key).

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};
use slipmap_engine::{Scene, Stiffness, ENGINE_VERSION};

use crate::ensemble::EnsembleRule;
use crate::key::{RunLengthKey, SimulationKey};

/// Version of the run-length rule (duration, ramp, discard, expected cycle): part of every
/// simulation key, bumped whenever the rule changes what a cell simulates.
pub const CELL_RULES: &str = "cells/2";

/// Force drop of one stick-slip cycle measured in LAMMPS (PHYSICS.md §5), for the run length.
pub const CYCLE_DROP_DYN: f64 = 0.4;

#[derive(Debug, thiserror::Error)]
#[error("{}{message}", if file.is_empty() { String::new() } else { format!("{file}: ") })]
pub struct SweepError {
    /// The sweep file; empty when `message` already names it.
    pub file: String,
    pub message: String,
}

/// What a sweep file holds.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// Short name (also the output folder's identity).
    pub name: String,
    /// Figure title.
    pub title: String,
    /// A scene file's contents: `preset = "..."` and overrides.
    pub scene: toml::Table,
    pub grid: Grid,
    #[serde(default)]
    pub classify: ClassifySpec,
    pub fidelity: BTreeMap<String, Fidelity>,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// K_c values (g/s²): positive numbers or "inf".
    pub kc_g_s2: Vec<toml::Value>,
    /// Shear rates V/d (d/s), > 0.
    pub rate_d_s: Vec<f64>,
}

/// Which force the figures classify. Both are classified and kept in every cell.
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum SignalChoice {
    /// The grains' force on the cover, F_res: what the paper classifies.
    #[default]
    Grains,
    /// The spring force: what an experiment records.
    Spring,
    /// The grains' force seen through a force sensor's bandwidth (`key::SENSOR_BANDWIDTH`).
    #[serde(rename = "grains-lowpass")]
    GrainsLowpass,
}

impl SignalChoice {
    pub const ALL: [SignalChoice; 3] = [SignalChoice::Grains, SignalChoice::GrainsLowpass, SignalChoice::Spring];

    /// The name in sweep files, diagrams and `--signal`.
    pub fn name(self) -> &'static str {
        match self {
            SignalChoice::Grains => "grains",
            SignalChoice::Spring => "spring",
            SignalChoice::GrainsLowpass => "grains-lowpass",
        }
    }

    /// A `--signal` value; Err says what is accepted.
    pub fn parse(s: &str) -> Result<SignalChoice, String> {
        SignalChoice::ALL.into_iter().find(|c| c.name() == s).ok_or_else(|| format!("--signal {s}: expected grains, grains-lowpass or spring"))
    }
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct ClassifySpec {
    #[serde(default)]
    pub signal: SignalChoice,
}

/// A fidelity level: plain settings, so the accuracy study can tune them.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Fidelity {
    /// dt = t_c / dt_fraction.
    pub dt_fraction: f64,
    /// Stick-slip cycles to simulate after the discarded start.
    pub cycles: f64,
    /// Bounds on the simulated shear time (s).
    pub min_duration_s: f64,
    pub max_duration_s: f64,
    /// Packing seeds every cell runs (n₀; seeds B+1 … B+n₀, B = `--seed-base`).
    pub seeds: u64,
    /// Seeds a cell may grow to while its majority is undecided (crate::ensemble); absent: `seeds`
    /// (a fixed ensemble).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_seeds: Option<u64>,
    /// Stop a cell early once its streaming label has held as long as `runner::SWEEP_HOLD` asks.
    pub early_stop: bool,
}

/// One cell to run.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    pub kc: Stiffness,
    pub rate: f64,
    pub seed: u64,
    /// The resolved scene (drive, ramp, duration, seed included).
    pub scene: Scene,
    /// Seconds discarded at the start (the ramp and the start-up ringing).
    pub discard_s: f64,
    /// Expected cycle time (s) by the rule below.
    pub cycle_s: f64,
    pub early_stop: bool,
    /// Everything the cell's simulated signal depends on.
    pub key: SimulationKey,
    /// `key.hash()`: the cell's name in the store.
    pub hash: String,
}

/// A point of the diagram: one (K_c, rate), whose cell is an ensemble of seeds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    #[serde(with = "crate::cell::kc_serde")]
    pub kc: Stiffness,
    /// Shear rate V/d (d/s).
    pub rate: f64,
    /// Added by boundary refinement (`--refine`), not on the sweep file's grid.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub refined: bool,
}

/// A validated sweep: its points in canonical order (K_c ascending with ∞ last, then rate) and
/// the cells of their first `ensemble.first` seeds in the same order (then seed).
#[derive(Clone, Debug)]
pub struct SweepPlan {
    pub file: SweepFile,
    /// Where `file` came from (for error messages).
    pub origin: String,
    pub fidelity_name: String,
    pub fidelity: Fidelity,
    pub signal: SignalChoice,
    pub ensemble: EnsembleRule,
    pub points: Vec<Point>,
    pub cells: Vec<Cell>,
    /// The sweep's resolved scene before a point's drive and seed are set.
    pub base: Scene,
}

/// Overrides from the command line.
#[derive(Clone, Debug, Default)]
pub struct GridOverride {
    pub kc: Option<Vec<Stiffness>>,
    pub rates: Option<Vec<f64>>,
    /// Seeds every cell runs (n₀), replacing the fidelity's.
    pub seeds: Option<u64>,
    /// Seeds a cell may grow to, replacing the fidelity's (raised to n₀ if below).
    pub max_seeds: Option<u64>,
    /// Seeds are B+1 … (B = 0: seed 1 first, as single-seed sweeps always ran).
    pub seed_base: Option<u64>,
    pub signal: Option<SignalChoice>,
}

impl SweepFile {
    pub fn from_path(path: &Path) -> Result<SweepFile, SweepError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SweepError { file: path.display().to_string(), message: format!("cannot read: {e}") })?;
        SweepFile::from_str(&text, &path.display().to_string())
    }

    pub fn from_str(text: &str, origin: &str) -> Result<SweepFile, SweepError> {
        toml::from_str(text).map_err(|e: toml::de::Error| SweepError { file: origin.into(), message: e.to_string() })
    }
}

/// The rule for how long a cell runs (README "Sweeps"):
/// - T_spring = 2π√(M_c/K_c); expected cycle T = max(ΔF/(K_c V), T_spring) with ΔF = 0.4 dyn
///   for a spring, T = 2d/V (the washboard) for K_c = ∞;
/// - the drive starts smoothly over a ramp of min(T_spring, 10 s) (2d/V, capped at 2 s, for ∞), and
///   the ramp plus two relaxation times (T_spring, or 2d/V) are discarded;
/// - duration = clamp(discard + cycles · T, min, max).
pub fn run_length(scene: &Scene, kc: Stiffness, rate: f64, f: &Fidelity) -> (f64, f64, f64, f64) {
    let d = scene.cell.diameter_cm;
    let v = rate * d;
    let washboard = 2.0 * d / v;
    let (cycle, ramp, relax) = match kc {
        Stiffness::Finite(k) => {
            let t_spring = 2.0 * std::f64::consts::PI * (scene.cover.mass_g / k).sqrt();
            ((CYCLE_DROP_DYN / (k * v)).max(t_spring), t_spring.min(10.0), t_spring)
        }
        Stiffness::Infinite => (washboard, washboard.min(2.0), washboard),
    };
    let discard = ramp + 2.0 * relax;
    let duration = (discard + f.cycles * cycle).clamp(f.min_duration_s, f.max_duration_s);
    (duration, ramp, discard.min(0.5 * duration), cycle)
}

impl SweepPlan {
    pub fn new(file: SweepFile, origin: &str, fidelity: &str, ov: &GridOverride) -> Result<SweepPlan, SweepError> {
        let err = |m: String| SweepError { file: origin.into(), message: m };
        if file.name.trim().is_empty() || file.name.contains('/') {
            return Err(err(format!("name = {:?}: expected a non-empty name without '/'", file.name)));
        }
        let fid = file.fidelity.get(fidelity).cloned().ok_or_else(|| {
            err(format!("fidelity `{fidelity}` is not defined; defined: {}", file.fidelity.keys().cloned().collect::<Vec<_>>().join(", ")))
        })?;
        for (name, f) in &file.fidelity {
            let ok = f.dt_fraction.is_finite() && f.dt_fraction >= 5.0
                && f.cycles.is_finite() && f.cycles > 0.0
                && f.min_duration_s.is_finite() && f.min_duration_s > 0.0
                && f.max_duration_s.is_finite() && f.max_duration_s >= f.min_duration_s
                && f.seeds >= 1
                && f.max_seeds.map_or(true, |m| m >= f.seeds);
            if !ok {
                return Err(err(format!(
                    "[fidelity.{name}] is not accepted: expected dt_fraction >= 5, cycles > 0, 0 < min_duration_s <= max_duration_s, seeds >= 1, max_seeds >= seeds"
                )));
            }
        }
        let kcs: Vec<Stiffness> = match &ov.kc {
            Some(k) => k.clone(),
            None => file
                .grid
                .kc_g_s2
                .iter()
                // The scene's own reading of a stiffness (a number, or "inf"), so the two agree.
                .map(|v| Stiffness::deserialize(v.clone()).map_err(|e| err(format!("grid.kc_g_s2 = {v}: {e}"))))
                .collect::<Result<_, _>>()?,
        };
        let rates = ov.rates.clone().unwrap_or_else(|| file.grid.rate_d_s.clone());
        if kcs.is_empty() {
            return Err(err("grid.kc_g_s2 is empty: give at least one K_c (g/s², or \"inf\")".into()));
        }
        if rates.is_empty() {
            return Err(err("grid.rate_d_s is empty: give at least one shear rate (d/s)".into()));
        }
        for k in &kcs {
            if let Stiffness::Finite(x) = k {
                if !(x.is_finite() && *x > 0.0) {
                    return Err(err(format!("grid.kc_g_s2 = {x}: expected a number > 0 (g/s²) or \"inf\"")));
                }
            }
        }
        for r in &rates {
            if !(r.is_finite() && *r > 0.0) {
                return Err(err(format!("grid.rate_d_s = {r}: expected a shear rate > 0 (d/s)")));
            }
        }
        let seeds = ov.seeds.unwrap_or(fid.seeds);
        if seeds == 0 {
            return Err(err("--seeds 0: expected at least 1 seed".into()));
        }
        let scene_text = toml::to_string(&file.scene).map_err(|e| err(e.to_string()))?;
        let base = Scene::from_toml_str(&scene_text, &format!("{origin} [scene]"))
            .map_err(|e| SweepError { file: String::new(), message: e.to_string() })?;
        let mut kcs = kcs;
        kcs.sort_by(|a, b| kc_order(*a).total_cmp(&kc_order(*b)));
        kcs.dedup();
        let mut rates = rates;
        rates.sort_by(f64::total_cmp);
        rates.dedup();
        // The cap: `--max-seeds`, else the fidelity's; never below n₀ (`--seeds N` alone above
        // the fidelity's cap is a fixed ensemble of N).
        let cap = ov.max_seeds.unwrap_or_else(|| fid.max_seeds.unwrap_or(fid.seeds)).max(seeds);
        let ensemble = EnsembleRule::new(seeds, cap, ov.seed_base.unwrap_or(0));
        let points: Vec<Point> = kcs.iter().flat_map(|&kc| rates.iter().map(move |&rate| Point { kc, rate, refined: false })).collect();
        let mut plan = SweepPlan {
            fidelity_name: fidelity.into(),
            fidelity: fid,
            signal: ov.signal.unwrap_or(file.classify.signal),
            ensemble,
            points: Vec::new(),
            cells: Vec::new(),
            base,
            origin: origin.into(),
            file,
        };
        for p in points {
            plan.add_point(p)?;
        }
        Ok(plan)
    }

    /// Add a point (its first seeds' cells too), keeping the canonical order; a point already
    /// planned is not added twice.
    pub fn add_point(&mut self, p: Point) -> Result<(), SweepError> {
        if self.points.iter().any(|q| q.kc == p.kc && q.rate == p.rate) {
            return Ok(());
        }
        let first: Vec<Cell> = (0..self.ensemble.first).map(|i| self.cell(p.kc, p.rate, self.ensemble.seed(i))).collect::<Result<_, _>>()?;
        let at = self.points.partition_point(|q| point_order(q) < point_order(&p));
        self.points.insert(at, p);
        let at = self.cells.partition_point(|c| (kc_order(c.kc), c.rate) < point_order(&p));
        self.cells.splice(at..at, first);
        Ok(())
    }

    /// The cell of `seed` at (K_c, rate): the resolved scene and its simulation key (crate::key).
    pub fn cell(&self, kc: Stiffness, rate: f64, seed: u64) -> Result<Cell, SweepError> {
        let origin = &self.origin;
        let err = |m: String| SweepError { file: origin.clone(), message: m };
        let fid = &self.fidelity;
        let (duration, ramp, discard, cycle) = run_length(&self.base, kc, rate, fid);
        let mut scene = self.base.clone();
        scene.drive.kc_g_s2 = kc;
        scene.drive.rate_d_s = rate;
        scene.drive.ramp_s = ramp;
        scene.run.duration_s = duration;
        scene.packing.seed = seed;
        scene.numerics.dt_fraction = fid.dt_fraction;
        scene.validate(origin).map_err(|e| err(e.to_string()))?;
        if let Err(r) = slipmap_engine::Plan::new(&scene, None) {
            return Err(err(format!("cell K_c = {kc}, rate = {rate}: {r}")));
        }
        let key = SimulationKey {
            scene: scene.to_toml(),
            engine_version: ENGINE_VERSION.into(),
            run_length: RunLengthKey { rule: CELL_RULES.into(), discard_s: discard, cycle_s: cycle },
            stop: fid.early_stop.then(crate::stopping::stop_key),
        };
        let hash = key.hash();
        Ok(Cell { kc, rate, seed, scene, discard_s: discard, cycle_s: cycle, early_stop: fid.early_stop, key, hash })
    }

    /// The hashes of a point's cells for every seed its ensemble may run (B+1 … B+cap).
    pub fn seed_hashes(&self, p: &Point) -> Result<Vec<String>, SweepError> {
        (0..self.ensemble.cap).map(|i| Ok(self.cell(p.kc, p.rate, self.ensemble.seed(i))?.hash)).collect()
    }

    /// The points of shard `k` of `n` (every n-th point in canonical order, starting at k): a
    /// shard runs whole ensembles, so the seeds a cell adds never depend on the split.
    pub fn shard(&self, k: usize, n: usize) -> Vec<Point> {
        self.points.iter().enumerate().filter(|(i, _)| i % n == k).map(|(_, p)| *p).collect()
    }
}

/// Canonical point order: K_c (∞ last), then rate.
pub fn point_order(p: &Point) -> (f64, f64) {
    (kc_order(p.kc), p.rate)
}

/// K_c sort key: ∞ after every finite value.
pub fn kc_order(k: Stiffness) -> f64 {
    match k {
        Stiffness::Finite(x) => x,
        Stiffness::Infinite => f64::INFINITY,
    }
}

/// Parse `K/N` (K from 0 to N−1).
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (a, b) = s.split_once('/').ok_or_else(|| format!("--shard {s}: expected K/N, e.g. 0/4"))?;
    let k: usize = a.trim().parse().map_err(|_| format!("--shard {s}: K must be an integer"))?;
    let n: usize = b.trim().parse().map_err(|_| format!("--shard {s}: N must be an integer"))?;
    if n == 0 || k >= n {
        return Err(format!("--shard {s}: expected 0 <= K < N (K from 0 to N-1, as $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)"));
    }
    Ok((k, n))
}

/// The built-in sweeps (`sweeps/*.toml`), so `slipmap figures` needs no file.
pub const BUILTIN: &[(&str, &str)] = &[
    ("fig1", include_str!("../../../sweeps/fig1.toml")),
    ("fig2", include_str!("../../../sweeps/fig2.toml")),
    ("fig3", include_str!("../../../sweeps/fig3.toml")),
    ("fig4", include_str!("../../../sweeps/fig4.toml")),
    ("nightly", include_str!("../../../sweeps/nightly.toml")),
];

//! The accuracy study (`slipmap accuracy`): what accuracy costs in wall time (a work-precision
//! study), on ensembles (issue 14, item 9).
//!
//! Two cells of the `paper` preset (K_c = 10 at 2 d/s; K_c = ∞ at 50 d/s), an ensemble of seeds
//! per cell. One knob is moved at a time from the defaults. The runs are chaotic: after a few
//! seconds any change of numerics is another realisation, so one run against one run cannot tell
//! a knob's error from a change of seed. Hence, per knob setting:
//!
//! - **the error of the ensemble mean**: the mean over seeds of the paired difference
//!   μ_eff(setting) − μ_eff(reference) (same seed, same packing recipe), relative to the reference
//!   ensemble's mean, with its 95 % confidence half-width (Student t over the seeds). An error whose
//!   interval contains 0 is not resolved by the ensemble; the same for σ(F_res);
//! - **the label of the ensemble majority** against the reference ensemble's majority
//!   ([`Tally`], as the sweeps' cells), and the share of the setting's seeds that give it;
//! - the pooled KS distances of the event intervals and drop sizes (all seeds' events together);
//! - **a deterministic measure for the time step**, which chaos does not blur: every dt shears the
//!   *same* packing (prepared at the default dt) for one expected cycle d/V, sampled every step;
//!   the divergence is the RMS of F_res(dt) − F_res(t_c/200) (the finest step, interpolated to the
//!   coarser one's times) over the first tenth of that cycle and over the whole cycle, relative to
//!   the reference's RMS F_res over the same window. Velocity Verlet's global error is O(dt²) for
//!   smooth forces; a contact that opens between two steps adds an O(dt) error, so the measured
//!   order says which dominates.
//!
//! Every run's signal is stored in `OUT/runs/<hash>.json` as it finishes (the hash covers the
//! scene and the engine), so a killed study resumes, a rerun gives the same bytes, and a new
//! classifier relabels the study in seconds. Writes `OUT/accuracy.json`, `OUT/accuracy.md`; the plot crate draws `OUT/accuracy.png`
//! from the points.
//!
//! Knobs: dt = t_c / {10, 20, 35, 50, 100, 200}; contact stiffness × {0.25 … 4} with g scaled alike
//! (the reduced-gravity equivalence, PHYSICS.md §4: the static overlap m g / k_n is kept) and γ × √s
//! (the damping ratio kept); Verlet skin; output interval; simulated length (prefixes of the
//! default run).

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use slipmap_classify::{classify, Region, ShearSignal, Thresholds};
use slipmap_engine::{engine_from_packing, prepare, shear, shear_engine, Plan, Sample, Scene, SignalBuffer};
use slipmap_sweep::{CellRegion, Tally};

use crate::StudyError;

/// What the study runs.
#[derive(Clone, Debug)]
pub struct AccuracyOptions {
    /// Output folder (the runs' summaries are kept in OUT/runs, so a rerun resumes).
    pub out: PathBuf,
    /// Seeds per cell: the ensemble behind every point (seeds 1 … N).
    pub seeds: u64,
    /// Simulated shear time of every run (s); the first fifth is discarded as the transient.
    pub duration: f64,
    /// Runs in parallel.
    pub jobs: usize,
}

/// The cells of the study: (name, K_c override, rate d/s).
pub const PROBE_CELLS: [(&str, &str, f64); 2] = [("K_c = 10, 2 d/s", "10.0", 2.0), ("K_c = inf, 50 d/s", "\"inf\"", 50.0)];

/// One knob: its scene key (or the stiffness pair, or the length prefix), settings, the default,
/// and the reference (the finest setting).
pub struct Knob {
    pub name: &'static str,
    pub settings: &'static [f64],
    pub default: f64,
    pub reference: f64,
}

pub const KNOBS: [Knob; 5] = [
    Knob { name: "dt_fraction", settings: &[10.0, 20.0, 35.0, 50.0, 100.0, 200.0], default: 50.0, reference: 200.0 },
    Knob { name: "stiffness_scale", settings: &[0.25, 0.5, 1.0, 2.0, 4.0], default: 1.0, reference: 4.0 },
    Knob { name: "skin_d", settings: &[0.05, 0.1, 0.2, 0.4], default: 0.2, reference: 0.05 },
    // The default is the pre-flight's automatic choice (50, fewer at high rates); marked per cell.
    Knob { name: "sample_every_steps", settings: &[5.0, 10.0, 20.0, 50.0, 100.0], default: 0.0, reference: 5.0 },
    Knob { name: "length_fraction", settings: &[0.125, 0.25, 0.5, 1.0], default: 1.0, reference: 1.0 },
];

/// The pseudo-knob of the single-run seed-to-seed scatter at the defaults (every pair of seeds):
/// what one run against one run would see — the reason the study uses ensembles.
pub const SEED_FLOOR: &str = "seed_to_seed";

/// The divergence windows, in expected cycles d/V from the start of the drive.
pub const DIVERGENCE_WINDOWS: [f64; 2] = [0.1, 1.0];

/// The study's JSON schema.
pub const SCHEMA: &str = "slipmap-accuracy/2";

/// A run as stored in OUT/runs: its cost and its signal (F_res and F_y rows, evenly spaced), so a
/// classifier change relabels the study without simulating again (signals apart from labels).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct StoredRun {
    wall_s: f64,
    t0_s: f64,
    row_dt_s: f64,
    f_res_dyn: Vec<f64>,
    f_y_dyn: Vec<f64>,
}

/// What one run gives, analysed.
#[derive(Clone, Debug)]
struct RunResult {
    /// Wall time of the shear phase (s) on one core.
    wall_s: f64,
    /// The stationary part's statistics for each length prefix of [`KNOBS`]' length knob.
    prefixes: Vec<Stats>,
}

#[derive(Clone, Debug)]
struct Stats {
    mu_eff: f64,
    sd: f64,
    intervals: Vec<f64>,
    drops: Vec<f64>,
    region: Region,
}

/// The early shears of one seed at every dt (stored in OUT/runs).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct EarlyResult {
    /// Per dt setting: RMS of F_res − F_res(reference dt) over RMS F_res(reference dt), in each
    /// window; None if that dt failed (the d/4 guard).
    rms: Vec<Option<Vec<f64>>>,
    failures: Vec<String>,
}

/// One point of the study: a (cell, knob, setting) over the ensemble.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Point {
    pub cell: String,
    pub knob: String,
    pub setting: f64,
    pub is_default: bool,
    /// Seeds that ran at this setting and at the reference.
    pub seeds: usize,
    /// Median over seeds of the wall time of one run (s).
    #[serde(deserialize_with = "nan_if_null")]
    pub wall_s: f64,
    /// |mean over seeds of (μ_eff − μ_eff,ref)| / |mean μ_eff,ref| (the ensemble mean's error).
    #[serde(deserialize_with = "nan_if_null")]
    pub mu_eff_error: f64,
    /// Its 95 % confidence half-width (same unit); NaN with fewer than two seeds.
    #[serde(deserialize_with = "nan_if_null")]
    pub mu_eff_ci: f64,
    /// The same for σ(F_res).
    #[serde(deserialize_with = "nan_if_null")]
    pub sd_error: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub sd_ci: f64,
    /// KS distance (0–1) of all seeds' event intervals (drop sizes) against the reference's.
    #[serde(deserialize_with = "nan_if_null")]
    pub ks_intervals: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub ks_drops: f64,
    /// The ensemble majority at this setting and at the reference (a region, or "mixed").
    pub majority: CellRegion,
    pub reference_majority: CellRegion,
    /// Share of this setting's seeds whose label is the reference's majority (0 if mixed).
    #[serde(deserialize_with = "nan_if_null")]
    pub label_share: f64,
    /// dt knob only: median over seeds of the early divergence (relative RMS) per window of
    /// [`DIVERGENCE_WINDOWS`]; empty for the other knobs.
    #[serde(default, deserialize_with = "nans_if_null")]
    pub divergence: Vec<f64>,
    /// Runs that failed (their seeds are left out).
    pub failures: Vec<String>,
}

/// JSON writes a NaN (a point whose every seed failed) as null; read it back as NaN.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    <Option<f64> as serde::Deserialize>::deserialize(d).map(|v| v.unwrap_or(f64::NAN))
}

/// The same for a list (a dt whose every early shear failed is a NaN in it).
fn nans_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    <Vec<Option<f64>> as serde::Deserialize>::deserialize(d).map(|v| v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
}

fn scene_for(cell: usize, seed: u64, knob: &Knob, setting: f64, duration: f64) -> Result<Scene, StudyError> {
    let (_, kc, rate) = PROBE_CELLS[cell];
    let base = Scene::preset("paper")?;
    let mut sets = vec![
        format!("drive.kc_g_s2={kc}"),
        format!("drive.rate_d_s={rate}"),
        format!("run.duration_s={duration}"),
        format!("packing.seed={seed}"),
    ];
    match knob.name {
        "dt_fraction" => sets.push(format!("numerics.dt_fraction={setting}")),
        "stiffness_scale" => {
            // Stiffer (or softer) contacts under proportionally stronger (weaker) gravity: the same
            // static overlaps, so the same packing geometry, on a faster (slower) contact clock.
            // γ × √s keeps the damping ratio ζ = c_n / 2√(k_n m) (so the restitution) unchanged;
            // without it a stiffer paper law turns underdamped (ζ 1.34 → 0.95 at ×2).
            let y = base.contact.paper.young_g_cm_s2 * setting;
            let g = base.cell.gravity_cm_s2 * setting;
            let gamma = base.contact.paper.gamma_cm_s * setting.sqrt();
            sets.push(format!("contact.paper.young_g_cm_s2={y}"));
            sets.push(format!("contact.paper.gamma_cm_s={gamma}"));
            sets.push(format!("cell.gravity_cm_s2={g}"));
        }
        "skin_d" => sets.push(format!("numerics.skin_d={setting}")),
        "sample_every_steps" => sets.push(format!("numerics.sample_every_steps={}", setting as u64)),
        _ => {}
    }
    Ok(base.with_overrides(&sets)?)
}

/// Every length prefix the length knob asks for (the full run is one of them).
fn length_fractions() -> &'static [f64] {
    KNOBS[4].settings
}

fn run_one(scene: &Scene) -> Result<StoredRun, String> {
    let plan = Plan::new(scene, None).map_err(|e| e.to_string())?;
    let packing = prepare(&plan).map_err(|e| format!("preparing: {e}"))?;
    // The cost of the shear only (the preparation is shared by every drive of a sweep).
    let t0 = Instant::now();
    let mut sig = SignalBuffer::default();
    shear(&plan, &packing, &mut sig).map_err(|e| format!("shearing: {e}"))?;
    let wall_s = t0.elapsed().as_secs_f64();
    let rows = &sig.rows;
    let row_dt_s = if rows.len() > 1 { (rows[rows.len() - 1].t_s - rows[0].t_s) / (rows.len() - 1) as f64 } else { 0.0 };
    Ok(StoredRun {
        wall_s,
        t0_s: rows.first().map_or(0.0, |r| r.t_s),
        row_dt_s,
        f_res_dyn: rows.iter().map(|r| r.f_res_dyn).collect(),
        f_y_dyn: rows.iter().map(|r| r.f_y_dyn).collect(),
    })
}

/// A stored run analysed at every length prefix of the length knob.
fn analysed(run: &StoredRun) -> RunResult {
    RunResult { wall_s: run.wall_s, prefixes: length_fractions().iter().map(|&f| analyse(run, f)).collect() }
}

/// Statistics of the stationary part (after the first fifth) of the first `fraction` of a signal.
fn analyse(run: &StoredRun, fraction: f64) -> Stats {
    let n = ((run.f_res_dyn.len() as f64) * fraction).round() as usize;
    let first = (n / 5).min(n);
    let f: Vec<f64> = run.f_res_dyn[first..n].to_vec();
    let fy = &run.f_y_dyn[first..n];
    let m = mean(&f);
    let sd = (f.iter().map(|v| (v - m).powi(2)).sum::<f64>() / f.len().max(1) as f64).sqrt();
    let th = Thresholds::default();
    let (mut intervals, mut drops, mut region) = (Vec::new(), Vec::new(), Region::Undetermined);
    if f.len() >= slipmap_classify::MIN_SAMPLES {
        let dt = run.row_dt_s;
        // The classifier's own main slips, on its own denoised signal.
        let r = classify(&ShearSignal { t0: run.t0_s + first as f64 * dt, dt, values: f.clone() }, &th);
        let x = &r.detail.denoised;
        intervals = r.detail.events.windows(2).map(|w| (w[1].peak - w[0].peak) as f64 * dt).collect();
        drops = r.detail.events.iter().map(|e| x[e.peak] - x[e.trough]).collect();
        region = r.region;
    }
    Stats { mu_eff: m / mean(fy), sd, intervals, drops, region }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The seed's early shears: the packing of the default dt, sheared one expected cycle at every dt
/// of the dt knob, sampled every step; RMS difference to the finest dt per window (dyn).
fn early_one(cell: usize, seed: u64) -> Result<EarlyResult, String> {
    let (_, _, rate) = PROBE_CELLS[cell];
    let dt_knob = &KNOBS[0];
    let base_scene = scene_for(cell, seed, dt_knob, dt_knob.default, 1.0).map_err(|e| e.to_string())?;
    // One expected cycle d/V with V = rate · d (s).
    let cycle_s = 1.0 / rate;
    let base_plan = Plan::new(&base_scene, None).map_err(|e| e.to_string())?;
    let packing = prepare(&base_plan).map_err(|e| format!("preparing: {e}"))?;
    let mut signals: Vec<Result<Vec<Sample>, String>> = Vec::new();
    for &s in dt_knob.settings {
        let scene = scene_for(cell, seed, dt_knob, s, cycle_s)
            .and_then(|sc| Ok(sc.with_overrides(&["numerics.sample_every_steps=1".to_string()])?))
            .map_err(|e| e.to_string())?;
        let plan = Plan::new(&scene, None).map_err(|e| e.to_string())?;
        let mut engine = engine_from_packing(&base_plan, &packing).map_err(|e| e.to_string())?;
        // The same grains on another clock: only the step differs from the default run.
        engine.set_time_step(plan.preflight.dt_s);
        let mut sig = SignalBuffer::default();
        signals.push(shear_engine(&plan, &mut engine, &mut sig).map(|_| sig.rows).map_err(|e| format!("dt_fraction {s}: {e}")));
    }
    let reference = dt_knob.settings.iter().position(|&s| s == dt_knob.reference).expect("the reference is a setting");
    let r = match &signals[reference] {
        Ok(r) => r.clone(),
        Err(e) => return Err(format!("reference: {e}")),
    };
    let mut failures = Vec::new();
    let rms = signals
        .iter()
        .map(|sig| match sig {
            Ok(rows) => Some(DIVERGENCE_WINDOWS.iter().map(|w| rms_difference(rows, &r, w * cycle_s)).collect()),
            Err(e) => {
                failures.push(format!("seed {seed}: {e}"));
                None
            }
        })
        .collect();
    Ok(EarlyResult { rms, failures })
}

/// RMS over `a`'s samples with t ≤ `window` of a.f_res − b.f_res, b linearly interpolated at a's
/// times (b is the finer series), over the RMS of b there.
fn rms_difference(a: &[Sample], b: &[Sample], window: f64) -> f64 {
    let (mut sum, mut norm, mut j) = (0.0, 0.0, 0usize);
    for s in a.iter().filter(|s| s.t_s <= window) {
        while j + 2 < b.len() && b[j + 1].t_s < s.t_s {
            j += 1;
        }
        let (b0, b1) = (&b[j], &b[(j + 1).min(b.len() - 1)]);
        let w = if b1.t_s > b0.t_s { ((s.t_s - b0.t_s) / (b1.t_s - b0.t_s)).clamp(0.0, 1.0) } else { 0.0 };
        let fb = b0.f_res_dyn + w * (b1.f_res_dyn - b0.f_res_dyn);
        sum += (s.f_res_dyn - fb).powi(2);
        norm += fb * fb;
    }
    (sum / norm).sqrt()
}

/// Two-sided 95 % Student t quantile for `df` degrees of freedom.
fn t95(df: usize) -> f64 {
    const T: [f64; 12] = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179];
    match df {
        0 => f64::NAN,
        1..=12 => T[df - 1],
        13..=20 => 2.12,
        21..=40 => 2.05,
        _ => 1.96,
    }
}

/// |mean(d)| / |scale| and its 95 % half-width for paired differences d.
fn mean_error(d: &[f64], scale: f64) -> (f64, f64) {
    let n = d.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let m = mean(d);
    let ci = if n < 2 {
        f64::NAN
    } else {
        let var = d.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1) as f64;
        t95(n - 1) * (var / n as f64).sqrt()
    };
    ((m / scale).abs(), (ci / scale).abs())
}

/// One point from the (setting, reference) statistics of the seeds where both ran.
fn ensemble_point(cell: &str, knob: &str, setting: f64, is_default: bool, pairs: &[(&Stats, &Stats, f64)], reference: &[&Stats], failures: Vec<String>) -> Point {
    let mu_ref = mean(&reference.iter().map(|r| r.mu_eff).collect::<Vec<_>>());
    let sd_ref = mean(&reference.iter().map(|r| r.sd).collect::<Vec<_>>());
    let (mu_eff_error, mu_eff_ci) = mean_error(&pairs.iter().map(|(t, r, _)| t.mu_eff - r.mu_eff).collect::<Vec<_>>(), mu_ref);
    let (sd_error, sd_ci) = mean_error(&pairs.iter().map(|(t, r, _)| t.sd - r.sd).collect::<Vec<_>>(), sd_ref);
    let pool = |v: &dyn Fn(&Stats) -> &Vec<f64>, which: usize| -> Vec<f64> {
        pairs.iter().flat_map(|p| if which == 0 { v(p.0).clone() } else { v(p.1).clone() }).collect()
    };
    let labels: Vec<Region> = pairs.iter().map(|p| p.0.region).collect();
    let majority = Tally::of(&labels).region();
    let reference_majority = Tally::of(&reference.iter().map(|r| r.region).collect::<Vec<_>>()).region();
    let label_share = match reference_majority.region() {
        Some(r) if !labels.is_empty() => labels.iter().filter(|&&l| l == r).count() as f64 / labels.len() as f64,
        _ => 0.0,
    };
    Point {
        cell: cell.to_string(),
        knob: knob.into(),
        setting,
        is_default,
        seeds: pairs.len(),
        wall_s: slipmap_classify::features::median(&mut pairs.iter().map(|p| p.2).collect::<Vec<_>>()),
        mu_eff_error,
        mu_eff_ci,
        sd_error,
        sd_ci,
        ks_intervals: ks(&pool(&|s| &s.intervals, 0), &pool(&|s| &s.intervals, 1)),
        ks_drops: ks(&pool(&|s| &s.drops, 0), &pool(&|s| &s.drops, 1)),
        majority,
        reference_majority,
        label_share,
        divergence: Vec::new(),
        failures,
    }
}

/// Two-sample Kolmogorov–Smirnov distance (1 when one sample is empty and the other not).
fn ks(a: &[f64], b: &[f64]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return if a.is_empty() && b.is_empty() { 0.0 } else { 1.0 };
    }
    let (mut a, mut b) = (a.to_vec(), b.to_vec());
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0, 0, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

/// Check the options (before anything is locked or run).
pub fn validate(a: &AccuracyOptions) -> Result<(), StudyError> {
    if !(a.duration.is_finite() && a.duration > 0.0) || a.seeds == 0 {
        return Err(StudyError::Invalid(format!(
            "--duration must be > 0 s and --seeds ≥ 1 (got --duration {} s, --seeds {})",
            a.duration, a.seeds
        )));
    }
    Ok(())
}

/// The points of a finished study, from `OUT/accuracy.json` (to redraw its plot).
pub fn read_points(out: &Path) -> Result<Vec<Point>, StudyError> {
    let path = out.join("accuracy.json");
    let v = crate::read_json(&path)?;
    if v["schema"] != SCHEMA {
        return Err(StudyError::Invalid(format!(
            "{}: `schema` is {}, this slipmap reads {SCHEMA} (rerun `slipmap accuracy` without --replot)",
            path.display(),
            v["schema"]
        )));
    }
    serde_json::from_value(v["points"].clone()).map_err(|e| StudyError::Invalid(format!("{}: `points`: {e}", path.display())))
}

/// The study's results: its points (for the plot) and its table (also in `OUT/accuracy.md`).
pub struct AccuracyStudy {
    pub points: Vec<Point>,
    pub markdown: String,
}

/// A unit of work: one full run, or one seed's early shears at every dt (with the scene they
/// start from, so that its hash covers the preset and the cell).
enum Job<'a> {
    Run(&'a Scene),
    Early(usize, u64, Scene),
}

/// The layout of OUT/runs (independent of the study's JSON schema).
const RUNS_LAYOUT: &str = "slipmap-accuracy-runs/1";

/// The name of a job's stored result: it covers what the result depends on — the scene and the
/// engine, not the classifier (the labels are made afresh from the stored signals).
fn job_hash(job: &Job) -> String {
    let text = match job {
        Job::Run(scene) => format!("run\n{}", scene.to_toml()),
        Job::Early(_, _, base) => format!("early\n{:?} {:?}\n{}", DIVERGENCE_WINDOWS, KNOBS[0].settings, base.to_toml()),
    };
    let key = format!("{RUNS_LAYOUT}\n{}\n{text}", slipmap_engine::ENGINE_VERSION);
    slipmap_sweep::key::signal_digest(key.as_bytes())[..32].to_string()
}

/// A job's stored result, or run it and store it. A failure is a result too (stored, so a
/// rerun does not repeat a run that hits the guard).
fn stored<T: Serialize + for<'de> Deserialize<'de>>(dir: &Path, hash: &str, run: impl FnOnce() -> Result<T, String>) -> Result<Result<T, String>, StudyError> {
    let path = dir.join(format!("{hash}.json"));
    if let Ok(text) = std::fs::read_to_string(&path) {
        if let Ok(v) = serde_json::from_str::<Result<T, String>>(&text) {
            return Ok(v);
        }
        // A torn or foreign file: run again and replace it.
    }
    let r = run();
    slipmap_sweep::atomic::write_json(&path, &r, "an accuracy run")?;
    Ok(r)
}

/// Run (or resume) the study, write `OUT/accuracy.json` and `OUT/accuracy.md`; `ran` is told
/// after each job (of `total` in all).
pub fn run(a: &AccuracyOptions, ran: &(dyn Fn(usize) + Sync)) -> Result<AccuracyStudy, StudyError> {
    validate(a)?;
    let runs_dir = a.out.join("runs");
    std::fs::create_dir_all(&runs_dir).map_err(|e| StudyError::Invalid(format!("{}: cannot create: {e}", runs_dir.display())))?;
    // Every distinct scene runs once (the knobs' defaults coincide); the length knob reuses the
    // default run's prefixes.
    let mut keys = Vec::new();
    for cell in 0..PROBE_CELLS.len() {
        for seed in 1..=a.seeds {
            for (k, knob) in KNOBS.iter().enumerate().take(4) {
                for &s in knob.settings {
                    keys.push(((cell, seed, k, s.to_bits()), scene_for(cell, seed, knob, s, a.duration)?));
                }
            }
        }
    }
    let mut unique: Vec<(String, &Scene)> = keys.iter().map(|(_, sc)| (sc.to_toml(), sc)).collect();
    unique.sort_by(|x, y| x.0.cmp(&y.0));
    unique.dedup_by(|x, y| x.0 == y.0);
    let mut jobs: Vec<Job> = unique.iter().map(|(_, sc)| Job::Run(sc)).collect();
    for cell in 0..PROBE_CELLS.len() {
        for seed in 1..=a.seeds {
            jobs.push(Job::Early(cell, seed, scene_for(cell, seed, &KNOBS[0], KNOBS[0].default, 1.0)?));
        }
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(a.jobs.max(1)).build().map_err(|e| StudyError::Run(e.to_string()))?;
    let total = jobs.len();
    // A run that fails (the d/4 guard at a too coarse step, say) is a result, not an abort.
    type Done = (Option<Result<StoredRun, String>>, Option<Result<EarlyResult, String>>);
    let done: Vec<Done> = pool.install(|| {
        jobs.par_iter()
            .with_max_len(1)
            .map(|job| {
                let hash = job_hash(job);
                let r = match job {
                    Job::Run(scene) => stored(&runs_dir, &hash, || run_one(scene)).map(|r| (Some(r), None)),
                    Job::Early(cell, seed, _) => stored(&runs_dir, &hash, || early_one(*cell, *seed)).map(|r| (None, Some(r))),
                };
                ran(total);
                r
            })
            .collect::<Result<Vec<_>, StudyError>>()
    })?;
    // Every stored signal analysed with this classifier (in parallel: a few ms each).
    let analysed_runs: Vec<Result<RunResult, String>> =
        pool.install(|| done[..unique.len()].par_iter().map(|d| d.0.as_ref().expect("a run job").as_ref().map(analysed).map_err(|e| e.clone())).collect());
    let by_scene: std::collections::BTreeMap<&str, &Result<RunResult, String>> =
        unique.iter().zip(&analysed_runs).map(|((text, _), r)| (text.as_str(), r)).collect();
    let early: Vec<&Result<EarlyResult, String>> = done[unique.len()..].iter().map(|d| d.1.as_ref().expect("an early job")).collect();
    let mut runs = std::collections::BTreeMap::new();
    for (key, scene) in &keys {
        runs.insert(*key, by_scene[scene.to_toml().as_str()]);
    }
    let get = |cell: usize, seed: u64, k: usize, s: f64| runs[&(cell, seed, k, s.to_bits())];
    let full = length_fractions().len() - 1;
    let mut points = Vec::new();
    for (cell, (cell_name, _, _)) in PROBE_CELLS.iter().enumerate() {
        let default_scene = scene_for(cell, 1, &KNOBS[0], 50.0, a.duration)?;
        let auto_every = Plan::new(&default_scene, None).map_err(|e| StudyError::Run(e.to_string()))?.preflight.sample_every as f64;
        for (k, knob) in KNOBS.iter().enumerate() {
            let default = if knob.name == "sample_every_steps" { auto_every } else { knob.default };
            // The reference ensemble: every seed whose reference run finished.
            let ref_run = |seed: u64| if knob.name == "length_fraction" { get(cell, seed, 0, 50.0) } else { get(cell, seed, k, knob.reference) };
            let reference: Vec<&Stats> = (1..=a.seeds).filter_map(|seed| ref_run(seed).as_ref().ok()).map(|r| &r.prefixes[full]).collect();
            for (si, &s) in knob.settings.iter().enumerate() {
                let mut pairs = Vec::new();
                let mut failures = Vec::new();
                for seed in 1..=a.seeds {
                    let this = if knob.name == "length_fraction" { get(cell, seed, 0, 50.0) } else { get(cell, seed, k, s) };
                    match (this, ref_run(seed)) {
                        (Ok(t), Ok(r)) => {
                            let (prefix, wall) = if knob.name == "length_fraction" { (&t.prefixes[si], t.wall_s * s) } else { (&t.prefixes[full], t.wall_s) };
                            pairs.push((prefix, &r.prefixes[full], wall));
                        }
                        (Err(e), _) => failures.push(format!("seed {seed}: {e}")),
                        (_, Err(e)) => failures.push(format!("seed {seed}, reference: {e}")),
                    }
                }
                let mut p = ensemble_point(cell_name, knob.name, s, s == default, &pairs, &reference, failures);
                if knob.name == "dt_fraction" {
                    p.divergence = divergence(&early[cell * a.seeds as usize..(cell + 1) * a.seeds as usize], si);
                    for e in early[cell * a.seeds as usize..(cell + 1) * a.seeds as usize].iter() {
                        match e {
                            Ok(e) if e.rms[si].is_none() => p.failures.extend(e.failures.iter().filter(|f| f.contains(&format!("dt_fraction {s}:"))).map(|f| format!("early shear: {f}"))),
                            Err(e) => p.failures.push(format!("early shear: {e}")),
                            _ => {}
                        }
                    }
                }
                points.push(p);
            }
        }
    }
    // The single-run floor: two different packings at the default setting differ by this much.
    for (cell, (cell_name, _, _)) in PROBE_CELLS.iter().enumerate() {
        let mut d_mu = Vec::new();
        let mut d_sd = Vec::new();
        let mut walls = Vec::new();
        let ok: Vec<&RunResult> = (1..=a.seeds).filter_map(|s| get(cell, s, 0, 50.0).as_ref().ok()).collect();
        for i in 0..ok.len() {
            for j in i + 1..ok.len() {
                let (x, y) = (&ok[i].prefixes[full], &ok[j].prefixes[full]);
                d_mu.push(((x.mu_eff - y.mu_eff) / y.mu_eff).abs());
                d_sd.push(((x.sd - y.sd) / y.sd).abs());
                walls.push(ok[i].wall_s);
            }
        }
        if d_mu.is_empty() {
            continue;
        }
        let med = |v: &mut Vec<f64>| slipmap_classify::features::median(v);
        let labels: Vec<Region> = ok.iter().map(|r| r.prefixes[full].region).collect();
        let tally = Tally::of(&labels);
        points.push(Point {
            cell: cell_name.to_string(),
            knob: SEED_FLOOR.into(),
            setting: 0.0,
            is_default: false,
            seeds: ok.len(),
            wall_s: med(&mut walls),
            mu_eff_error: med(&mut d_mu),
            mu_eff_ci: f64::NAN,
            sd_error: med(&mut d_sd),
            sd_ci: f64::NAN,
            ks_intervals: f64::NAN,
            ks_drops: f64::NAN,
            majority: tally.region(),
            reference_majority: tally.region(),
            label_share: tally.share(),
            divergence: Vec::new(),
            failures: Vec::new(),
        });
    }
    let json = serde_json::json!({
        "schema": SCHEMA,
        "engine_version": slipmap_engine::ENGINE_VERSION,
        "classifier_version": slipmap_classify::CLASSIFIER_VERSION,
        "preset": "paper",
        "duration_s": a.duration,
        "seeds": a.seeds,
        "reference": "per knob, its finest setting (dt_fraction 200, stiffness ×4, skin 0.05 d, every 5 steps, the full length)",
        "divergence_windows_cycles": DIVERGENCE_WINDOWS,
        "points": points,
    });
    slipmap_sweep::atomic::write_json(&a.out.join("accuracy.json"), &json, "accuracy.json")?;
    let markdown = markdown(&points, a);
    slipmap_sweep::atomic::write_atomic(&a.out.join("accuracy.md"), markdown.as_bytes())?;
    Ok(AccuracyStudy { points, markdown })
}

/// The dt setting `si`'s early divergence per window: median over the seeds whose early shears ran.
fn divergence(early: &[&Result<EarlyResult, String>], si: usize) -> Vec<f64> {
    DIVERGENCE_WINDOWS
        .iter()
        .enumerate()
        .map(|(w, _)| {
            let mut v: Vec<f64> = early
                .iter()
                .filter_map(|e| e.as_ref().ok().and_then(|e| e.rms[si].as_ref()).map(|r| r[w]))
                .filter(|d| d.is_finite())
                .collect();
            if v.is_empty() {
                f64::NAN
            } else {
                slipmap_classify::features::median(&mut v)
            }
        })
        .collect()
}

fn markdown(points: &[Point], a: &AccuracyOptions) -> String {
    let mut s = format!(
        "# Accuracy against cost (`slipmap accuracy --seeds {} --duration {}`)\n\n\
         Each point is an ensemble of seeds 1–{}. Errors of the ensemble mean: |mean over seeds of \
         (setting − reference)| / |reference mean|, ± its 95 % confidence half-width (Student t); an \
         error whose interval reaches 0 is not resolved. KS: all seeds' event intervals (drop sizes) \
         pooled, against the reference's. Label: the ensemble majority (the reference's in brackets) \
         and the share of seeds giving the reference's majority. Wall time: median shear phase of one \
         run on one core. `*` = default (the sweeps' quick and full setting). dt divergence: the same \
         packing sheared one expected cycle at each dt, RMS of F_res − F_res(t_c/200) over RMS \
         F_res(t_c/200), over the first 0.1 cycle and the whole cycle (deterministic: one packing). \
         `seed_to_seed`: one run against another seed's run at the defaults (median over pairs) — \
         what a single-run comparison cannot see through.\n\n\
         | cell | knob | setting | wall (s) | μ_eff error | σ error | KS intervals | KS drops | label (ref) | share | dt divergence 0.1 / 1 cycle |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
        a.seeds, a.duration, a.seeds
    );
    let pm = |e: f64, ci: f64| if ci.is_finite() { format!("{e:.3} ± {ci:.3}") } else { format!("{e:.3}") };
    for p in points {
        if p.seeds == 0 {
            s += &format!("| {} | {} | {} | failed: {} | | | | | | | |\n", p.cell, p.knob, p.setting, p.failures.join("; "));
            continue;
        }
        let div = if p.divergence.is_empty() {
            String::new()
        } else {
            p.divergence.iter().map(|d| if d.is_finite() { format!("{d:.2e}") } else { "failed".into() }).collect::<Vec<_>>().join(" / ")
        };
        let ks = |v: f64| if v.is_finite() { format!("{v:.2}") } else { String::new() };
        s += &format!(
            "| {} | {} | {}{} | {:.2} | {} | {} | {} | {} | {} ({}) | {:.0} % | {} |\n",
            p.cell,
            p.knob,
            p.setting,
            if p.is_default { " *" } else { "" },
            p.wall_s,
            pm(p.mu_eff_error, p.mu_eff_ci),
            pm(p.sd_error, p.sd_ci),
            ks(p.ks_intervals),
            ks(p.ks_drops),
            p.majority,
            p.reference_majority,
            100.0 * p.label_share,
            div
        );
    }
    let failed: Vec<String> = points.iter().filter(|p| p.seeds > 0 && !p.failures.is_empty()).map(|p| format!("- {} {} {}: {}", p.cell, p.knob, p.setting, p.failures.join("; "))).collect();
    if !failed.is_empty() {
        s += &format!("\nRuns left out (failed):\n{}\n", failed.join("\n"));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64, f: f64) -> Sample {
        Sample { step: 0, t_s: t, f_res_dyn: f, f_y_dyn: 1.0, f_spring_dyn: 0.0, x_cover_cm: 0.0, y_cover_cm: 0.0, vx_cover_cm_s: 0.0 }
    }

    #[test]
    fn the_rms_difference_interpolates_the_finer_series() {
        // b is the constant 2 sampled finely; a is 2.5 sampled coarsely off b's times: 0.5 / 2.
        let b: Vec<Sample> = (0..=100).map(|k| row(k as f64 * 0.01, 2.0)).collect();
        let a: Vec<Sample> = (0..=10).map(|k| row(k as f64 * 0.1 + 0.003, 2.5)).collect();
        assert!((rms_difference(&a, &b, 0.95) - 0.25).abs() < 1e-12);
        // b interpolated: the line f = 1 + t against itself is no difference at any time.
        let line: Vec<Sample> = (0..=100).map(|k| row(k as f64 * 0.01, 1.0 + k as f64 * 0.01)).collect();
        let on: Vec<Sample> = (0..=10).map(|k| row(k as f64 * 0.1 + 0.003, 1.0 + k as f64 * 0.1 + 0.003)).collect();
        assert!(rms_difference(&on, &line, 0.95) < 1e-12);
        // Only the window counts: a difference after it is ignored.
        let mut late = a.clone();
        late[10].f_res_dyn += 100.0;
        assert!((rms_difference(&late, &b, 0.95) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn the_ensemble_error_has_a_student_interval() {
        // Differences 1, 2, 3 on a reference mean of 10: error 0.2, half-width t(2) · 1/√3 / 10.
        let (e, ci) = mean_error(&[1.0, 2.0, 3.0], 10.0);
        assert!((e - 0.2).abs() < 1e-12);
        assert!((ci - 4.303 / 3f64.sqrt() / 10.0).abs() < 1e-9);
        let (e, ci) = mean_error(&[1.0], 10.0);
        assert!((e - 0.1).abs() < 1e-12 && ci.is_nan());
    }
}

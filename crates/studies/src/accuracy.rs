//! The accuracy study (`slipmap accuracy`): what accuracy costs in wall time (a work-precision study).
//!
//! Two cells of the `paper` preset (K_c = 10 at 2 d/s; K_c = ∞ at 50 d/s), several seeds. One knob
//! is moved at a time from the defaults; each setting's signal is compared with the finest setting
//! of that knob on the same seed: μ_eff, σ(F_res), the KS distance of the event intervals and of the
//! drop sizes, and whether the region label agrees. Every run is timed. Writes
//! `OUT/accuracy.json`, `OUT/accuracy.md` and `OUT/accuracy.png` (error against wall time, log-log,
//! one panel per knob, defaults marked).
//!
//! Knobs: dt = t_c / {10, 20, 35, 50, 100, 200}; contact stiffness × {0.25 … 4} with g scaled alike
//! (the reduced-gravity equivalence, PHYSICS.md §4: the static overlap m g / k_n is kept) and γ × √s
//! (the damping ratio kept); Verlet skin; output interval; simulated length (prefixes of the
//! default run).

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;
use slipmap_classify::{classify, features, Region, ShearSignal, Thresholds};
use slipmap_engine::{prepare, shear, Plan, Scene, SignalBuffer};

use crate::StudyError;

/// What the study runs.
#[derive(Clone, Debug)]
pub struct AccuracyOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Seeds per cell.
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

/// The pseudo-knob of the seed-to-seed scatter at the defaults (every pair of seeds).
pub const SEED_FLOOR: &str = "seed_to_seed";

/// What one run gives.
#[derive(Clone, Debug)]
struct RunResult {
    wall_s: f64,
    mu_eff: f64,
    sd: f64,
    intervals: Vec<f64>,
    drops: Vec<f64>,
    region: Region,
}

#[derive(Serialize, serde::Deserialize)]
pub struct Point {
    pub cell: String,
    pub knob: String,
    pub setting: f64,
    pub is_default: bool,
    pub seeds: usize,
    /// Median over seeds of the wall time of one run (s).
    #[serde(deserialize_with = "nan_if_null")]
    pub wall_s: f64,
    /// Median over seeds of |Δμ_eff| / μ_eff,ref.
    #[serde(deserialize_with = "nan_if_null")]
    pub mu_eff_error: f64,
    /// Median over seeds of |Δσ| / σ_ref.
    #[serde(deserialize_with = "nan_if_null")]
    pub sd_error: f64,
    /// Median over seeds of the KS distance to the reference (0–1).
    #[serde(deserialize_with = "nan_if_null")]
    pub ks_intervals: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub ks_drops: f64,
    /// Fraction of seeds whose region equals the reference's.
    #[serde(deserialize_with = "nan_if_null")]
    pub label_agreement: f64,
    /// Runs that failed (their seeds are left out of the medians).
    pub failures: Vec<String>,
}

/// JSON writes a NaN (a point whose every seed failed) as null; read it back as NaN.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    <Option<f64> as serde::Deserialize>::deserialize(d).map(|v| v.unwrap_or(f64::NAN))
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

fn run_one(scene: &Scene) -> Result<(f64, Vec<slipmap_engine::Sample>), String> {
    let plan = Plan::new(scene, None).map_err(|e| e.to_string())?;
    let packing = prepare(&plan).map_err(|e| format!("preparing: {e}"))?;
    // The cost of the shear only (the preparation is shared by every drive of a sweep).
    let t0 = Instant::now();
    let mut sig = SignalBuffer::default();
    shear(&plan, &packing, &mut sig).map_err(|e| format!("shearing: {e}"))?;
    Ok((t0.elapsed().as_secs_f64(), sig.rows))
}

/// Statistics of the stationary part (after the first fifth) of the first `fraction` of a signal.
fn analyse(rows: &[slipmap_engine::Sample], fraction: f64, wall_s: f64) -> RunResult {
    let n = ((rows.len() as f64) * fraction).round() as usize;
    let rows = &rows[(n / 5).min(n)..n];
    let f: Vec<f64> = rows.iter().map(|r| r.f_res_dyn).collect();
    let fy: Vec<f64> = rows.iter().map(|r| r.f_y_dyn).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let m = mean(&f);
    let sd = (f.iter().map(|v| (v - m).powi(2)).sum::<f64>() / f.len().max(1) as f64).sqrt();
    let th = Thresholds::default();
    let (mut intervals, mut drops, mut region) = (Vec::new(), Vec::new(), Region::Undetermined);
    if f.len() >= slipmap_classify::MIN_SAMPLES {
        let dt = (rows[rows.len() - 1].t_s - rows[0].t_s) / (rows.len() - 1) as f64;
        // The classifier's own main slips, on its own denoised signal.
        let r = classify(&ShearSignal { t0: rows[0].t_s, dt, values: f.clone() }, &th);
        let x = &r.detail.denoised;
        intervals = r.detail.events.windows(2).map(|w| (w[1].peak - w[0].peak) as f64 * dt).collect();
        drops = r.detail.events.iter().map(|e| x[e.peak] - x[e.trough]).collect();
        region = r.region;
    }
    RunResult { wall_s: wall_s * fraction, mu_eff: m / mean(&fy), sd, intervals, drops, region }
}

/// The errors of each run of `pairs` against its reference (median over the pairs), as one point.
fn compare(cell: &str, knob: &str, setting: f64, is_default: bool, pairs: &[(RunResult, RunResult)], failures: Vec<String>) -> Point {
    let col = |f: &dyn Fn(&RunResult, &RunResult) -> f64| features::median(&mut pairs.iter().map(|(t, r)| f(t, r)).collect::<Vec<_>>());
    Point {
        cell: cell.to_string(),
        knob: knob.into(),
        setting,
        is_default,
        seeds: pairs.len(),
        wall_s: col(&|t, _| t.wall_s),
        mu_eff_error: col(&|t, r| ((t.mu_eff - r.mu_eff) / r.mu_eff).abs()),
        sd_error: col(&|t, r| ((t.sd - r.sd) / r.sd).abs()),
        ks_intervals: col(&|t, r| ks(&t.intervals, &r.intervals)),
        ks_drops: col(&|t, r| ks(&t.drops, &r.drops)),
        label_agreement: pairs.iter().filter(|(t, r)| t.region == r.region).count() as f64 / pairs.len() as f64,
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
        return Err(StudyError::Invalid("--duration must be > 0 s and --seeds ≥ 1".into()));
    }
    Ok(())
}

/// The points of a finished study, from `OUT/accuracy.json` (to redraw its plot).
pub fn read_points(out: &Path) -> Result<Vec<Point>, StudyError> {
    let v = crate::read_json(&out.join("accuracy.json"))?;
    serde_json::from_value(v["points"].clone())
        .map_err(|e| StudyError::Invalid(format!("{}: `points`: {e}", out.join("accuracy.json").display())))
}

/// The study's results: its points (for the plot) and its table (also in `OUT/accuracy.md`).
pub struct AccuracyStudy {
    pub points: Vec<Point>,
    pub markdown: String,
}

/// Run the study, write `OUT/accuracy.json` and `OUT/accuracy.md`; `ran` is told after each run
/// (of `runs` in all).
pub fn run(a: &AccuracyOptions, ran: &(dyn Fn(usize) + Sync)) -> Result<AccuracyStudy, StudyError> {
    validate(a)?;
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
    let pool = rayon::ThreadPoolBuilder::new().num_threads(a.jobs.max(1)).build().map_err(|e| StudyError::Run(e.to_string()))?;
    let total = unique.len();
    // A run that fails (the d/4 guard at a too coarse step, say) is a result, not an abort.
    let done: Vec<(String, Result<(f64, Vec<slipmap_engine::Sample>), String>)> = pool.install(|| {
        unique
            .par_iter()
            .with_max_len(1)
            .map(|(text, scene)| {
                let r = run_one(scene);
                ran(total);
                (text.clone(), r)
            })
            .collect()
    });
    let by_scene: std::collections::BTreeMap<_, _> = done.into_iter().collect();
    let mut runs = std::collections::BTreeMap::new();
    for (key, scene) in &keys {
        runs.insert(*key, &by_scene[&scene.to_toml()]);
    }
    let get = |cell: usize, seed: u64, k: usize, s: f64| runs[&(cell, seed, k, s.to_bits())];
    let mut points = Vec::new();
    for (cell, (cell_name, _, _)) in PROBE_CELLS.iter().enumerate() {
        let default_scene = scene_for(cell, 1, &KNOBS[0], 50.0, a.duration)?;
        let auto_every = Plan::new(&default_scene, None).map_err(|e| StudyError::Run(e.to_string()))?.preflight.sample_every as f64;
        for (k, knob) in KNOBS.iter().enumerate() {
            let default = if knob.name == "sample_every_steps" { auto_every } else { knob.default };
            for &s in knob.settings {
                let mut per_seed = Vec::new();
                let mut failures = Vec::new();
                for seed in 1..=a.seeds {
                    let (this, reference) = if knob.name == "length_fraction" {
                        (get(cell, seed, 0, 50.0), get(cell, seed, 0, 50.0))
                    } else {
                        (get(cell, seed, k, s), get(cell, seed, k, knob.reference))
                    };
                    match (this, reference) {
                        (Ok((w, rows)), Ok((rw, rr))) => {
                            let frac = if knob.name == "length_fraction" { s } else { 1.0 };
                            per_seed.push((analyse(rows, frac, *w), analyse(rr, 1.0, *rw)));
                        }
                        (Err(e), _) => failures.push(format!("seed {seed}: {e}")),
                        (_, Err(e)) => failures.push(format!("seed {seed}, reference: {e}")),
                    }
                }
                points.push(compare(cell_name, knob.name, s, s == default, &per_seed, failures));
            }
        }
    }
    // The floor: two different packings at the default setting differ by this much, so a knob's
    // error at or below it is indistinguishable from a change of seed (the runs are chaotic).
    for (cell, (cell_name, _, _)) in PROBE_CELLS.iter().enumerate() {
        let mut pairs = Vec::new();
        for i in 1..=a.seeds {
            for j in i + 1..=a.seeds {
                if let (Ok((w, ri)), Ok((_, rj))) = (get(cell, i, 0, 50.0), get(cell, j, 0, 50.0)) {
                    pairs.push((analyse(ri, 1.0, *w), analyse(rj, 1.0, 0.0)));
                }
            }
        }
        if pairs.is_empty() {
            continue;
        }
        points.push(compare(cell_name, SEED_FLOOR, 0.0, false, &pairs, Vec::new()));
    }
    let json = serde_json::json!({
        "schema": "slipmap-accuracy/1",
        "engine_version": slipmap_engine::ENGINE_VERSION,
        "preset": "paper",
        "duration_s": a.duration,
        "seeds": a.seeds,
        "reference": "per knob, its finest setting (dt_fraction 200, stiffness ×4, skin 0.05 d, every 5 steps, the full length)",
        "points": points,
    });
    slipmap_sweep::atomic::write_json(&a.out.join("accuracy.json"), &json, "accuracy.json")?;
    let markdown = markdown(&points, a);
    slipmap_sweep::atomic::write_atomic(&a.out.join("accuracy.md"), markdown.as_bytes())?;
    Ok(AccuracyStudy { points, markdown })
}

fn markdown(points: &[Point], a: &AccuracyOptions) -> String {
    let mut s = format!(
        "# Accuracy against cost (`slipmap accuracy --seeds {} --duration {}`)\n\n\
         Errors against each knob's finest setting on the same seed (median over {} seeds); wall time of \
         the shear phase of one run on one core. `*` = default (= the sweeps' quick and full dt). \
         `seed_to_seed`: two different packings at the defaults (median over pairs of seeds): an error \
         at or below it cannot be told from a change of seed.\n\n\
         | cell | knob | setting | wall (s) | μ_eff error | σ error | KS intervals | KS drops | same label |\n\
         |---|---|---|---|---|---|---|---|---|\n",
        a.seeds, a.duration, a.seeds
    );
    for p in points {
        if p.seeds == 0 {
            s += &format!("| {} | {} | {} | failed: {} | | | | | |\n", p.cell, p.knob, p.setting, p.failures.join("; "));
            continue;
        }
        s += &format!(
            "| {} | {} | {}{} | {:.2} | {:.3} | {:.3} | {:.2} | {:.2} | {:.0} % |\n",
            p.cell,
            p.knob,
            p.setting,
            if p.is_default { " *" } else { "" },
            p.wall_s,
            p.mu_eff_error,
            p.sd_error,
            p.ks_intervals,
            p.ks_drops,
            100.0 * p.label_agreement
        );
    }
    s
}

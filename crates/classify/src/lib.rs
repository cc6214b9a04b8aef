//! # slipmap-classify
//!
//! Reads a shear-force signal — from a simulation or an experiment, in any units — and says which
//! of the paper's regions it belongs to (PHYSICS.md §7): **I** regular in time, noisy in shape;
//! **II** irregular in time and shape; **III** curved stick and slip stages, irregular in time;
//! **IV** regular in shape, irregular in time; **V** regular in shape and time. Or `undetermined`,
//! with how much more signal a judgement needs. No dependency on the engine.
//!
//! Parse ([`read_signal`]) → features ([`features`]) → three judgements (time, shape, curvature)
//! → a [`Region`] with a bootstrap confidence, in a [`Report`] that carries every feature next to
//! the threshold it was compared with. [`Streaming`] gives the same answer fed sample by sample
//! and says when the label has settled.
//!
//! ```
//! use slipmap_classify::{classify, Region, ShearSignal, Thresholds};
//!
//! // A clean periodic sawtooth: linear loading, sudden slip, every 1.0 time unit.
//! let dt = 0.01;
//! let values: Vec<f64> = (0..3000).map(|k| { let u = (k as f64 * dt) % 1.0; if u < 0.9 { u / 0.9 } else { (1.0 - u) / 0.1 } }).collect();
//! let report = classify(&ShearSignal { t0: 0.0, dt, values }, &Thresholds::default());
//! assert_eq!(report.region, Region::V);
//! ```

pub mod error;
pub mod features;
pub mod signal;

pub use error::SignalError;
pub use signal::{read_signal, read_signal_text, Column, Loaded, ReadOptions, ShearSignal, TextFormat, UsedColumn, MAX_GRID};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use features::{Event, Spectrum, StageFit};

/// Fewest samples any analysis accepts.
pub const MIN_SAMPLES: usize = 64;

/// The paper's regions, and the honest answer when the signal is too short.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub enum Region {
    I,
    II,
    III,
    IV,
    V,
    #[serde(rename = "undetermined")]
    Undetermined,
}

impl Region {
    pub const ALL: [Region; 5] = [Region::I, Region::II, Region::III, Region::IV, Region::V];
    pub fn name(self) -> &'static str {
        match self {
            Region::I => "I",
            Region::II => "II",
            Region::III => "III",
            Region::IV => "IV",
            Region::V => "V",
            Region::Undetermined => "undetermined",
        }
    }
}

impl std::fmt::Display for Region {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Every threshold of the decision. The paper gives no numbers: these were calibrated on the
/// labelled synthetic families of `tests/synthetic.rs` (calibration seeds 0–399) and scored on
/// separate seeds (see README, "Classifier").
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Thresholds {
    /// Running-median half width (samples) of the despiking filter.
    pub median_half: usize,
    /// Event hysteresis, in units of the noise floor.
    pub event_noise_factor: f64,
    /// Regular in time when the interval CV is below this …
    pub interval_cv: f64,
    /// … or the spectral peak stands this far above the red-noise background …
    pub spectral_prominence: f64,
    /// … and holds at least this share of the variance (guards against mains lines).
    pub spectral_share: f64,
    /// Regular in shape when the mean RMS distance of cycle shapes to their mean is below this.
    pub shape_spread: f64,
    /// A stage is curved when ΔBIC(line vs cubic) exceeds this …
    pub curvature_bic: f64,
    /// … and the cubic departs from the line by more than this fraction of the stage amplitude.
    pub curvature_effect: f64,
    /// Curved when more than this fraction of the tested stages are curved …
    pub curved_fraction: f64,
    /// … and bend the same way: |mean bend sign| over the curved stick (and slip) stages above
    /// this (random bends are irregular shape, not region III's curved stages).
    pub bend_consistency: f64,
    /// Judgements need at least this many events, cycles and spectral periods.
    pub min_events: usize,
    pub min_cycles: usize,
    pub min_periods: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds {
            median_half: 4,
            event_noise_factor: 8.0,
            interval_cv: 0.2,
            spectral_prominence: 20.0,
            spectral_share: 0.05,
            shape_spread: 0.09,
            curvature_bic: 10.0,
            curvature_effect: 0.08,
            curved_fraction: 0.5,
            bend_consistency: 0.6,
            min_events: 8,
            min_cycles: 6,
            min_periods: 8.0,
        }
    }
}

/// A feature and the threshold it was compared with.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Compared {
    pub value: f64,
    pub threshold: f64,
    /// How the value passes: "below" or "above" the threshold.
    pub passes_when: &'static str,
    pub passes: bool,
}

impl Compared {
    fn below(value: f64, threshold: f64) -> Self {
        Compared { value, threshold, passes_when: "below", passes: value < threshold }
    }
    fn above(value: f64, threshold: f64) -> Self {
        Compared { value, threshold, passes_when: "above", passes: value > threshold }
    }
}

/// One of the three judgements.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Judgement {
    Regular,
    Irregular,
    Curved,
    Straight,
    Undetermined,
}

/// Everything the classifier found (the `--json` schema, version 1).
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub schema: &'static str,
    pub region: Region,
    /// Fraction of bootstrap resamplings of the cycles that give the same region (0–1).
    pub confidence: f64,
    pub time: Judgement,
    pub shape: Judgement,
    pub curvature: Judgement,
    /// Why the label is what it is, in one sentence.
    pub reason: String,
    /// For `undetermined`: how many times longer the signal must be for a judgement.
    pub more_signal_needed: Option<f64>,
    pub samples: usize,
    pub duration: f64,
    pub dt: f64,
    pub noise_floor: f64,
    pub events: usize,
    pub cycles: usize,
    /// Slips per repeating cycle: 1, or 2–3 when a compound period (k different slips) repeats.
    pub events_per_cycle: usize,
    pub stages_tested: usize,
    pub periods: f64,
    pub interval_cv: Compared,
    pub spectral_prominence: Compared,
    pub spectral_share: Compared,
    pub spectral_peak_frequency: f64,
    pub spectral_q: f64,
    pub shape_spread: Compared,
    pub curved_fraction: Compared,
    pub bend_consistency: Compared,
    /// Coefficient of variation of the drop sizes (reported, not used: with a constant loading
    /// rate irregular waiting times give irregular drops even when the shape is regular).
    pub drop_cv: f64,
    #[serde(skip)]
    pub detail: Detail,
}

/// What the plot needs.
#[derive(Clone, Debug, Default)]
pub struct Detail {
    pub denoised: Vec<f64>,
    pub events: Vec<Event>,
    pub stages: Vec<StageFit>,
    pub spectrum: Option<Spectrum>,
}

/// Classify a uniformly sampled signal.
pub fn classify(signal: &ShearSignal, th: &Thresholds) -> Report {
    let x = features::running_median(&signal.values, th.median_half);
    let n = x.len();
    let sigma = features::noise_floor(&x);
    let ev = features::events(&x, th.event_noise_factor * sigma);
    let spec = features::spectrum(&x, signal.dt, 8);
    let shapes = features::cycle_shapes(&x, &ev);
    let mut stages = Vec::new();
    for w in ev.windows(2) {
        // Stick stage: previous trough → peak; slip stage: peak → trough.
        stages.extend(features::fit_stage(&x, w[0].trough, w[1].peak, th));
        stages.extend(features::fit_stage(&x, w[1].peak, w[1].trough, th));
    }
    let all_intervals: Vec<f64> = ev.windows(2).map(|w| (w[1].peak - w[0].peak) as f64).collect();
    // Cycles are compared one by one, or in groups of 2 or 3 when the period holds that many slips.
    let (events_per_cycle, dists, intervals) = features::grouped(&shapes, &all_intervals, th.min_cycles);
    let drops: Vec<f64> = ev.iter().map(|e| x[e.peak] - x[e.trough]).collect();
    let curved_flags: Vec<bool> = stages.iter().map(|s| s.curved).collect();
    let bend = bend_consistency(&stages);

    let decide = |intervals: &[f64], dists: &[f64], curved: &[bool]| decide(intervals, dists, curved, bend, &spec, th);
    let d = decide(&intervals, &dists, &curved_flags);

    // Confidence: resample cycles (intervals, shapes, stages) with replacement, deterministic.
    let confidence = if d.region == Region::Undetermined {
        0.0
    } else {
        let mut rng = ChaCha8Rng::seed_from_u64(0x5eed);
        let reps = 200;
        let mut same = 0;
        let pick = |v: &[f64], rng: &mut ChaCha8Rng| -> Vec<f64> { (0..v.len()).map(|_| v[rng.gen_range(0..v.len())]).collect() };
        for _ in 0..reps {
            let iv = if intervals.is_empty() { Vec::new() } else { pick(&intervals, &mut rng) };
            let ds = if dists.is_empty() { Vec::new() } else { pick(&dists, &mut rng) };
            let cf: Vec<bool> = if curved_flags.is_empty() {
                Vec::new()
            } else {
                (0..curved_flags.len()).map(|_| curved_flags[rng.gen_range(0..curved_flags.len())]).collect()
            };
            if decide(&iv, &ds, &cf).region == d.region {
                same += 1;
            }
        }
        same as f64 / reps as f64
    };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    Report {
        schema: "slipmap-classify/1",
        region: d.region,
        confidence,
        time: d.time,
        shape: d.shape,
        curvature: d.curvature,
        reason: d.reason,
        more_signal_needed: d.more,
        samples: n,
        duration: signal.duration(),
        dt: signal.dt,
        noise_floor: sigma,
        events: ev.len(),
        cycles: dists.len(),
        events_per_cycle,
        stages_tested: stages.len(),
        periods: spec.periods_in_record,
        interval_cv: Compared::below(features::cv(&intervals), th.interval_cv),
        spectral_prominence: Compared::above(spec.prominence, th.spectral_prominence),
        spectral_share: Compared::above(spec.share, th.spectral_share),
        spectral_peak_frequency: spec.peak_frequency,
        spectral_q: spec.q,
        shape_spread: Compared::below(mean(&dists), th.shape_spread),
        curved_fraction: Compared::above(
            curved_flags.iter().filter(|c| **c).count() as f64 / curved_flags.len().max(1) as f64,
            th.curved_fraction,
        ),
        bend_consistency: Compared::above(bend, th.bend_consistency),
        drop_cv: features::cv(&drops),
        detail: Detail { denoised: x, events: ev, stages, spectrum: Some(spec) },
    }
}

/// How consistently the curved stages bend: the mean bend sign of curved stick stages and of
/// curved slip stages (stages alternate stick, slip), the smaller of the two magnitudes when both
/// kinds have curved stages.
fn bend_consistency(stages: &[StageFit]) -> f64 {
    let mut out: Option<f64> = None;
    for rising in [true, false] {
        let b: Vec<f64> = stages.iter().filter(|s| s.curved && (s.line[1] > 0.0) == rising).map(|s| s.bend).collect();
        if b.len() >= 3 {
            let m = (b.iter().sum::<f64>() / b.len() as f64).abs();
            out = Some(out.map_or(m, |o: f64| o.min(m)));
        }
    }
    out.unwrap_or(0.0)
}

struct Decision {
    region: Region,
    time: Judgement,
    shape: Judgement,
    curvature: Judgement,
    reason: String,
    more: Option<f64>,
}

/// The decision rules (README, "Classifier"):
/// - time: regular if the interval CV (≥ min_events events) is below its threshold, or the
///   spectral peak is prominent over red noise, holds a real share of the variance and the record
///   holds ≥ min_periods of it; irregular if events suffice and neither holds; else undetermined.
/// - shape: regular / irregular by the spread of normalised cycle shapes (≥ min_cycles cycles).
/// - curvature: curved when more than `curved_fraction` of the stick and slip stages are.
/// - region: irregular time + curved → III; regular time → V (regular shape) or I (irregular
///   shape), curved or not (curved but regular in time is an inertial oscillation, which the paper
///   does not name); irregular time → IV (regular shape) or II (irregular shape).
fn decide(intervals: &[f64], dists: &[f64], curved: &[bool], bend: f64, spec: &Spectrum, th: &Thresholds) -> Decision {
    let n_events = intervals.len() + 1;
    let cv = features::cv(intervals);
    let spectral = spec.prominence > th.spectral_prominence
        && spec.share > th.spectral_share
        && spec.periods_in_record >= th.min_periods;
    let enough_events = intervals.len() + 1 >= th.min_events;
    let time = if enough_events && cv < th.interval_cv || spectral {
        Judgement::Regular
    } else if enough_events {
        Judgement::Irregular
    } else {
        Judgement::Undetermined
    };
    let spread = dists.iter().sum::<f64>() / dists.len().max(1) as f64;
    let shape = if dists.len() < th.min_cycles {
        Judgement::Undetermined
    } else if spread < th.shape_spread {
        Judgement::Regular
    } else {
        Judgement::Irregular
    };
    let frac = curved.iter().filter(|c| **c).count() as f64 / curved.len().max(1) as f64;
    let curvature = if curved.len() < th.min_cycles {
        Judgement::Undetermined
    } else if frac > th.curved_fraction && bend > th.bend_consistency {
        Judgement::Curved
    } else {
        Judgement::Straight
    };
    let undetermined = |why: String, more: f64| Decision {
        region: Region::Undetermined,
        time,
        shape,
        curvature,
        reason: why,
        more: Some(more),
    };
    if time == Judgement::Undetermined {
        let have = (n_events as f64).max(1.0);
        return undetermined(
            format!("{n_events} slip event(s) and no clear spectral peak: a time judgement needs {} events", th.min_events),
            th.min_events as f64 / have,
        );
    }
    if time == Judgement::Irregular && curvature == Judgement::Curved {
        return Decision { region: Region::III, time, shape, curvature, reason: format!("irregular in time (interval CV {cv:.2}) with curved stages ({:.0} % curved)", 100.0 * frac), more: None };
    }
    if shape == Judgement::Undetermined {
        return undetermined(
            format!("{} cycle(s): a shape judgement needs {}", dists.len(), th.min_cycles),
            th.min_cycles as f64 / (dists.len() as f64).max(1.0),
        );
    }
    let region = match (time, shape) {
        (Judgement::Regular, Judgement::Regular) => Region::V,
        (Judgement::Regular, _) => Region::I,
        (_, Judgement::Regular) => Region::IV,
        _ => Region::II,
    };
    let reason = format!(
        "{} in time ({}), {} in shape (spread {spread:.3})",
        if time == Judgement::Regular { "regular" } else { "irregular" },
        if spectral { format!("spectral peak {:.0}× red noise", spec.prominence) } else { format!("interval CV {cv:.2}") },
        if shape == Judgement::Regular { "regular" } else { "irregular" },
    );
    Decision { region, time, shape, curvature, reason, more: None }
}

/// The streaming form: push samples as they are produced; the label is recomputed on the
/// samples so far every time the record grows by a quarter, and is *settled* when the last three
/// evaluations agree with confidence ≥ 0.8. The final answer is `classify` on all samples, so it
/// equals the batch form exactly.
#[derive(Clone, Debug)]
pub struct Streaming {
    th: Thresholds,
    t0: Option<f64>,
    dt: Option<f64>,
    values: Vec<f64>,
    next_eval: usize,
    history: Vec<(usize, Region, f64)>,
}

impl Streaming {
    pub fn new(th: Thresholds) -> Streaming {
        Streaming { th, t0: None, dt: None, values: Vec::new(), next_eval: 256, history: Vec::new() }
    }

    /// Add one sample (uniform spacing: the spacing of the first two samples is used). True when
    /// this sample triggered an evaluation (only then can `settled` or `held` change).
    pub fn push(&mut self, t: f64, f: f64) -> bool {
        match (self.t0, self.dt) {
            (None, _) => self.t0 = Some(t),
            (Some(t0), None) => self.dt = Some(t - t0),
            _ => {}
        }
        self.values.push(f);
        if self.values.len() >= self.next_eval && self.dt.is_some() {
            let r = self.report();
            self.history.push((self.values.len(), r.region, r.confidence));
            self.next_eval = self.values.len() + (self.values.len() / 4).max(64);
            return true;
        }
        false
    }

    /// The label on all samples so far (identical to the batch classifier's).
    pub fn report(&self) -> Report {
        let sig = ShearSignal { t0: self.t0.unwrap_or(0.0), dt: self.dt.unwrap_or(1.0), values: self.values.clone() };
        classify(&sig, &self.th)
    }

    /// True when the last three evaluations gave the same determined region with confidence ≥ 0.8.
    pub fn settled(&self) -> Option<Region> {
        let h = &self.history;
        if h.len() < 3 {
            return None;
        }
        let last = &h[h.len() - 3..];
        let r = last[0].1;
        (r != Region::Undetermined && last.iter().all(|e| e.1 == r && e.2 >= 0.8)).then_some(r)
    }

    /// The label of the trailing run of evaluations that agree on one determined region with
    /// confidence ≥ 0.8, how many evaluations that run has, and how many samples it spans (from its
    /// first evaluation to the last). None when the last evaluation is not such a label.
    /// The sweeps' stopping rule asks how long a label has *held*, in cycles, from this.
    pub fn held(&self) -> Option<(Region, usize, usize)> {
        let sure = |e: &(usize, Region, f64)| e.1 != Region::Undetermined && e.2 >= 0.8;
        let last = *self.history.last().filter(|e| sure(e))?;
        let run = self.history.iter().rev().take_while(|e| sure(e) && e.1 == last.1).count();
        let first = self.history[self.history.len() - run];
        Some((last.1, run, last.0 - first.0))
    }

    /// (samples, region, confidence) at each evaluation.
    pub fn history(&self) -> &[(usize, Region, f64)] {
        &self.history
    }
}

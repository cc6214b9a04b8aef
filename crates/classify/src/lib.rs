//! # slipmap-classify
//!
//! Reads a shear-force signal — from a simulation or an experiment, in any units — and says which
//! of the paper's regions it belongs to (PHYSICS.md §7): **I** regular in time, noisy in shape;
//! **II** irregular in time and shape; **III** curved stick and slip stages, irregular in time;
//! **IV** regular in shape, irregular in time; **V** regular in shape and time. Or `steady` (no
//! stick-slip), or `undetermined`, with how much longer the record or how much finer the sampling
//! must be. No dependency on the engine.
//!
//! Parse ([`read_signal`]) → a narrow spectral line riding on the record (a mains line) taken out
//! ([`features::narrow_line`]) → features ([`features`]: main slips apart from secondary drops, the
//! period from the autocorrelation, cycle shapes, stick-stage curvature) → three judgements (time,
//! shape, curvature) → a [`Region`] with a stability measured over perturbed analyses and a
//! confidence, that stability calibrated on simulated signals ([`calibrated_confidence`]), in a
//! [`Report`] (schema [`SCHEMA`]) that carries every feature next to the threshold it was compared
//! with. [`Streaming`] gives the same answer fed sample by sample and says when the label has
//! settled.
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
pub mod stationarity;

pub use error::SignalError;
pub use signal::{read_signal, read_signal_text, Column, Loaded, ReadOptions, ShearSignal, TextFormat, UsedColumn, MAX_GRID};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use features::{Event, Periodicity, StageFit};

/// Fewest samples any analysis accepts.
pub const MIN_SAMPLES: usize = 64;

/// The `--json` schema this crate writes (README, "`--json` schema").
pub const SCHEMA: &str = "slipmap-classify/2";

/// A label this confident or more is *sure*: the streaming classifier settles and holds only on
/// sure labels, and the plots draw less confident ones pale.
pub const SURE_CONFIDENCE: f64 = 0.8;

/// Version of the decision procedure: bump it whenever the same signal and the same
/// [`Thresholds`] could get another answer (a feature computed differently, a new rule). With
/// [`Thresholds::digest`] it identifies a label, so a sweep relabels its stored signals when either
/// changes (and simulates nothing). 2.1: the stationarity check (ringdowns, start transients).
/// 2.2: the slips' direction (rising slips analysed negated) and the loading-trend test.
/// 2.3: start transients searched in records of fewer than 16 cycles when their last half is
/// periodic (windows one period long), when at least `min_periods` periods follow the transient.
/// 2.4: curvature judged only when the slips are resolved (`min_slip_samples`: a spike train's
/// jumps are not region III's smooth stages).
/// 2.5: one cycle (a stage before the first main slip or after the last longer than `lone_stage`
/// times every interval) is undetermined; the confidence also asks each half of the record.
/// 2.6: the cut-at-slips shape spread weights each cycle by its rise (a small cycle's normalised
/// shape carries its noise: IV at unequal waits, defect c).
/// 2.7: steady sliding needs a noise floor below `steady_noise_level` of the mean force; a record
/// with no slip above a noise that large is under-sampled (undetermined), not steady; the
/// confidence is multiplied by the autocorrelation's margin (`Report::autocorrelation_margin`:
/// near its threshold, a label resting on it is a coin toss); a ringdown into a loading ramp is
/// one cycle (undetermined); main slips in bursts (`burst_cv`, `burst_gap`) count their bursts
/// as cycles (fewer than `min_events` is undetermined; samples per cycle between bursts), when
/// they are separate slip events (`burst_active`); steady needs a fluctuation below
/// `steady_max_fluctuation` of the mean force; a slower cycle held 4–8 times lowers the
/// confidence of a label read at the main slips' scale.
/// 2.8: a ringdown is an oscillation: its first half has a period (a shrinking envelope of
/// irregular bursts is not steady sliding).
/// 2.9: the confidence is calibrated on simulated signals ([`calibrated_confidence`]): the
/// stability (2.8's confidence, now `Report::stability`) mapped, by how much of the perturbed
/// analyses dissent, to the share of labels right on the by-eye simulated galleries. No label
/// changes; only the confidence.
/// 2.10: a narrow spectral line holding under 5 % of the variance (a mains line) is taken out
/// before the analysis ([`features::narrow_line`], `Report::narrow_line`): its ripple on a loading
/// ramp no longer counts as main slips nor changes the shape of small cycles (region IV 90 → 98 %
/// on the evaluation seeds).
/// 2.11: a regular shape at irregular times whose stick stages have rounded turns is curved
/// (`Thresholds::rounded_turns`, [`features::rounded_turns`]): region III's rounded S-shaped
/// stages, nearly straight between their 10 % and 90 % levels, were IV; the confidence map is
/// refitted on the galleries' new labels (the unanimous kind unchanged, 28 of 29).
/// 2.12: a rebound after a slip is not a main slip ([`features::main_slips`] rule 4,
/// `Thresholds::rebound_fallback`, `Thresholds::rebound_time`), and each stick stage starts where
/// the loading starts, after a rebound or ringing swing absorbed into the slip before it
/// (`Event::settled`); the confidence map is refitted on the galleries' new labels (the unanimous
/// kind unchanged, 28 of 29).
/// 2.13: short records (`Thresholds::min_short_events` and the fields after it): five to seven
/// main slips, or a period held five to eight times, are judged where the statistic lies beyond
/// its threshold by 1.645 of its own standard errors (the autocorrelation by Fisher's z, the
/// interval CV, the mean shape distance), else undetermined as before; a start transient may be
/// dropped when `min_short_periods` periods follow it (was `min_periods`); the confidence map
/// refitted (unanimous kind 31 of 32).
/// 2.14: a short record's period must be the main slips' cycle (their median interval at least a
/// third of it); a slower cycle under many faster slips is judged at the slips' scale, as in 2.12.
/// No label of the by-eye galleries moves against 2.13.
/// 2.15: no label moves; a short record left undetermined by its shape says how much longer a
/// record would be judged without the margin (`more_signal_needed`, its reason).
pub const CLASSIFIER_VERSION: &str = "slipmap-classify/2.15";

/// The calibration of the confidence on simulated signals (classifier 2.9; README, "Confidence"):
/// (largest dissent, confidence). The dissent is `1 − stability`, the share of the analyses (10
/// perturbations and the bootstrap, the margin folded in) that do not give the label. Three kinds
/// of evidence, fixed before the fit: unanimous (less than half of one of the 11 analyses
/// dissents), one to four analyses dissent, more. Each kind's confidence is the share of its labels
/// that agree with the eye on the union of the two simulated calibration galleries (tests/gallery
/// and tests/simcal; classifier 2.13's and 2.14's labels and stabilities): 31 of 32, 34 of 52, 4 of 15
/// (2.12's: 28 of 29, 33 of 48, 5 of 18; 2.11's: 28 of 29, 32 of 47, 6 of 20; 2.8's labels, the
/// map of 2.9–2.10: 28 of 29, 27 of 48, 5 of 19). Fitted
/// on one gallery and scored on the other, the unanimous labels are right 12 of 13 (fit on the
/// gallery, 19 of 19) and 19 of 19 (fit on simcal, 12 of 13). On the synthetic families the two
/// lower kinds are right more often than they say (the map is conservative there).
pub const CONFIDENCE_CALIBRATION: [(f64, f64); 3] = [(0.5 / 11.0, 31.0 / 32.0), (4.5 / 11.0, 34.0 / 52.0), (1.0, 4.0 / 15.0)];

/// The confidence of a determined label of stability `stability` (0–1): its evidence kind's
/// share of labels right on simulated signals ([`CONFIDENCE_CALIBRATION`]). 0 stays 0.
pub fn calibrated_confidence(stability: f64) -> f64 {
    if !(stability > 0.0) {
        return 0.0;
    }
    let dissent = 1.0 - stability.min(1.0);
    CONFIDENCE_CALIBRATION.iter().find(|(most, _)| dissent <= *most).map_or(CONFIDENCE_CALIBRATION[2].1, |k| k.1)
}

/// The paper's regions, steady sliding (no stick-slip), and the honest answer when the signal is
/// too short or too coarsely sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub enum Region {
    I,
    II,
    III,
    IV,
    V,
    /// No stick-slip: no main slip stands above the noise, or the force fluctuates by a small
    /// fraction of its mean (see [`Thresholds::steady_fluctuation`]).
    #[serde(rename = "steady")]
    Steady,
    #[serde(rename = "undetermined")]
    Undetermined,
}

impl Region {
    /// The paper's five stick-slip regions.
    pub const ALL: [Region; 5] = [Region::I, Region::II, Region::III, Region::IV, Region::V];
    /// Every determined outcome: the five regions and steady sliding.
    pub const OUTCOMES: [Region; 6] = [Region::I, Region::II, Region::III, Region::IV, Region::V, Region::Steady];
    pub fn name(self) -> &'static str {
        match self {
            Region::I => "I",
            Region::II => "II",
            Region::III => "III",
            Region::IV => "IV",
            Region::V => "V",
            Region::Steady => "steady",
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
/// labelled synthetic families of `tests/synthetic.rs` (calibration seeds) and scored on separate
/// seeds (see README, "Classifier").
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Thresholds {
    /// Largest half width (samples) of the despiking running median.
    pub max_median_half: usize,
    /// The median's half width is (samples per cycle) / this, between 1 and `max_median_half`: a
    /// filter must not erase a cycle sampled at 10–12 points (METHODS §7, "sampling").
    pub samples_per_median_half: f64,
    /// Candidate drops: hysteresis in units of the noise floor.
    pub event_noise_factor: f64,
    /// Main slips: hysteresis as a fraction of the 90th-percentile candidate drop …
    pub main_size_fraction: f64,
    /// … and at least this fraction of the signal's p5–p95 spread.
    pub main_spread_fraction: f64,
    /// A rebound inside a fall smaller than this times both drops around it is a shoulder.
    pub shoulder_ratio: f64,
    /// A rebound this many times faster than the loading ramps is a ringing.
    pub ringing_rate: f64,
    /// Rebound (classifier 2.12, [`features::main_slips`] rule 4): a drop undoing less than this
    /// fraction of the rise before it …
    pub rebound_fallback: f64,
    /// … whose rise lasts less than this fraction of the loading stage after it, and smaller than
    /// the slip before it, is the swing after that slip, not a cycle.
    pub rebound_time: f64,
    /// Regular in time (periodic) when the autocorrelation at the period is above this …
    pub autocorrelation: f64,
    /// … or the CV of the intervals between main slips is below this.
    pub interval_cv: f64,
    /// Regular in shape, periodic signal: mean RMS distance of the folded periods to their mean
    /// (over its range) below this.
    pub fold_spread: f64,
    /// Regular in shape, cut at main slips: mean RMS distance of the normalised cycles below this.
    pub shape_spread: f64,
    /// A stick stage is curved when ΔBIC(line vs cubic) exceeds this …
    pub curvature_bic: f64,
    /// … and the cubic departs from the line by more than this fraction of the stage's rise.
    pub curvature_effect: f64,
    /// Curved when more than this fraction of the stick stages are curved …
    pub curved_fraction: f64,
    /// … and bend the same way: |mean bend sign| over the curved stick stages above this (random
    /// bends are irregular shape, not region III's curved stages).
    pub bend_consistency: f64,
    /// … or (classifier 2.11), when the cycles have a regular shape, the median stick stage's turns
    /// are rounded: the smaller of its top and bottom turns ([`features::rounded_turns`]) above
    /// this fraction of its 10 %→90 % time. Only on a regular shape: on cycles of random forms a
    /// long turn is one cycle's plateau or one-sided bend (region II's stair-like slips), not a
    /// form the stages share (calibration: without that condition II fell from 100 to 70 %).
    pub rounded_turns: f64,
    /// Curvature is judged only when the median main slip falls from 90 % to 10 % of its drop
    /// over at least this many samples ([`features::slip_samples`]): region III is smooth, and a
    /// slip over fewer samples is a jump (a spike train's edge) around which no stage's curvature
    /// is resolved (issue 11, defect e).
    pub min_slip_samples: f64,
    /// Steady sliding when (p95 − p5 of the detrended, denoised force) / |median force| is below
    /// this …
    pub steady_fluctuation: f64,
    /// … or the median main slip is smaller than this many times the raw signal's noise floor;
    /// but a record that passes a steady test (or the ringdown test) while its linear trend changes
    /// the force by more than this many times the p5–p95 spread of what the line leaves is one
    /// loading stage, shorter than a cycle: undetermined, not steady.
    pub steady_slip_to_noise: f64,
    /// … and either steady test holds only while the raw noise floor is below this fraction of
    /// |median force|: the noise's p5–p95 (3.3σ) then stays below the mean force, so the
    /// fluctuation is "small compared with its mean" (LABELLING.md's steady). A force that varies
    /// from one sample to the next by as much as its mean, with no drop above that, is no steady
    /// sliding but a record whose variation the sampling does not resolve (a contact-spike train
    /// at 2–5 samples per washboard period, gallery g03 and g09): undetermined, under-sampled.
    pub steady_noise_level: f64,
    /// … and with a noise below that, steady needs a fluctuation (p95 − p5 of the detrended,
    /// denoised force over |median force|) below this: a spread as large as the mean force is not
    /// "small compared with its mean" whatever the slips (a smooth decline with no slip detected,
    /// simulated calibration gallery c40: 143 %, undetermined by eye). Such a record goes on to the
    /// time judgement (too few slips: undetermined).
    pub steady_max_fluctuation: f64,
    pub loading_trend: f64,
    /// Ringdown (steady): the envelopes of the quarters decay, the last below this fraction of
    /// the first ([`stationarity::is_ringdown`]).
    pub ringdown_ratio: f64,
    /// Start transient: a tenth of the record is off when its envelope differs from the last
    /// half's by more than this factor …
    pub stationary_envelope: f64,
    /// … or its level by more than this many of the last half's envelopes …
    pub stationary_level: f64,
    /// … or (periodic last half) its correlation one period later is below this fraction of the
    /// last half's.
    pub stationary_correlation: f64,
    /// Bursts (classifier 2.7): the main slips are clustered when the CV of their intervals is
    /// above this (1 is a Poisson process's: more irregular than random means clustered) …
    pub burst_cv: f64,
    /// … and a burst is the slips less than this many median intervals apart: a record's cycles
    /// are its bursts (the grains' force fluctuating through each slip of the cover, METHODS §7),
    /// so fewer than `min_events` of them is too short for a time judgement …
    pub burst_gap: f64,
    /// … when the bursts are separate slip events: together (each from its first slip to its
    /// last) they last less than this fraction of the span of the main slips, the rest being
    /// loading. Slips filling more of the record are an intermittent activity whose own slips are
    /// the events (irregular in time and shape, II by eye: simulated calibration gallery c13, c29,
    /// c64, gallery g34).
    pub burst_active: f64,
    /// Fewer samples per cycle than this: under-sampled.
    pub min_samples_per_cycle: f64,
    /// Judgements need at least this many main slips, cycles and periods.
    pub min_events: usize,
    pub min_cycles: usize,
    pub min_periods: f64,
    /// Short records (classifier 2.13): with fewer main slips than `min_events` (periods than
    /// `min_periods`) but at least these many, a judgement is made only where its statistic lies
    /// beyond its threshold by `short_margin_z` of its own sampling error: the autocorrelation at
    /// the period by Fisher's z over the periods held, the interval CV by its standard error at
    /// the threshold (c·√(1/2n + c²/n) over n intervals, c = `interval_cv`), the shape spread by
    /// the standard error of the mean distance. Between the two counts the eye still decides (the
    /// simulated galleries' spring forces: five to seven cycles of a quick cell), and so may the
    /// classifier where the few cycles it has cannot be on the other side of the threshold.
    pub min_short_events: usize,
    pub min_short_periods: f64,
    /// … and a shape (or curvature) judgement on a short record needs this many cycles.
    pub min_short_cycles: usize,
    /// One-sided normal quantile of the short-record margin (1.645: 95 %).
    pub short_margin_z: f64,
    /// One cycle (undetermined): the stage before the first main slip, or after the last, is
    /// longer than this many times the longest interval between main slips — the record's
    /// stick-slip cycle is at least that long, and what the main slips cut is something smaller
    /// inside it (the ringing after the one slip, say).
    pub lone_stage: f64,
}

impl Thresholds {
    /// A stable digest of every threshold (SHA-256 of their JSON, field order fixed by the struct,
    /// floats written round-trip; 32 hex digits): equal thresholds, equal digest, on any machine.
    ///
    /// ```
    /// use slipmap_classify::Thresholds;
    /// let a = Thresholds::default();
    /// let mut b = a.clone();
    /// b.autocorrelation += 0.01;
    /// assert_eq!(a.digest(), Thresholds::default().digest());
    /// assert_ne!(a.digest(), b.digest());
    /// ```
    pub fn digest(&self) -> String {
        use sha2::{Digest, Sha256};
        let json = serde_json::to_string(self).expect("thresholds always serialise");
        Sha256::digest(json.as_bytes()).iter().take(16).map(|b| format!("{b:02x}")).collect()
    }
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds {
            max_median_half: 4,
            samples_per_median_half: 15.0,
            event_noise_factor: 8.0,
            main_size_fraction: 0.1,
            main_spread_fraction: 0.08,
            shoulder_ratio: 0.25,
            ringing_rate: 3.0,
            rebound_fallback: 0.5,
            rebound_time: 0.5,
            autocorrelation: 0.4,
            interval_cv: 0.2,
            fold_spread: 0.06,
            shape_spread: 0.09,
            curvature_bic: 10.0,
            curvature_effect: 0.08,
            curved_fraction: 0.5,
            bend_consistency: 0.6,
            rounded_turns: 0.35,
            min_slip_samples: 2.0,
            steady_fluctuation: 0.02,
            steady_slip_to_noise: 6.0,
            steady_noise_level: 0.3,
            steady_max_fluctuation: 1.0,
            loading_trend: 5.0,
            ringdown_ratio: 1.0 / 3.0,
            stationary_envelope: 1.3,
            stationary_level: 0.25,
            stationary_correlation: 0.5,
            burst_cv: 1.0,
            burst_gap: 3.0,
            burst_active: 0.5,
            min_samples_per_cycle: 8.0,
            min_events: 8,
            min_cycles: 6,
            min_periods: 8.0,
            min_short_events: 5,
            min_short_periods: 5.0,
            min_short_cycles: 4,
            short_margin_z: 1.645,
            lone_stage: 3.0,
        }
    }
}

/// A feature and the threshold it was compared with. `value` is `null` when the feature could not
/// be computed, and then it never passes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Compared {
    pub value: Option<f64>,
    pub threshold: f64,
    /// How the value passes: "below" or "above" the threshold.
    pub passes_when: &'static str,
    pub passes: bool,
}

impl Compared {
    fn finite(v: f64) -> Option<f64> {
        v.is_finite().then_some(v)
    }
    fn below(value: f64, threshold: f64) -> Self {
        let value = Self::finite(value);
        Compared { value, threshold, passes_when: "below", passes: value.is_some_and(|v| v < threshold) }
    }
    fn above(value: f64, threshold: f64) -> Self {
        let value = Self::finite(value);
        Compared { value, threshold, passes_when: "above", passes: value.is_some_and(|v| v > threshold) }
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

/// Everything the classifier found (the `--json` schema, [`SCHEMA`]).
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub schema: &'static str,
    pub region: Region,
    /// The share of labels like this one (by `stability`'s evidence kind) that are right on
    /// simulated signals ([`calibrated_confidence`]; README, "Confidence"); 0 when undetermined.
    pub confidence: f64,
    /// How often the label survives perturbations of what it depends on, times
    /// `autocorrelation_margin` (0–1; classifier 2.8's confidence); 0 when undetermined.
    pub stability: f64,
    /// The probability that the autocorrelation at the period is on the side of its threshold the
    /// label rests on (Fisher z over the periods held; 1 when the label does not rest on it).
    pub autocorrelation_margin: f64,
    pub time: Judgement,
    pub shape: Judgement,
    pub curvature: Judgement,
    /// Why the label is what it is, in one sentence.
    pub reason: String,
    /// For `undetermined`, a record too short: how many times longer it must be.
    pub more_signal_needed: Option<f64>,
    /// For `undetermined`, too few samples per cycle: how many times finer the sampling must be.
    pub finer_sampling_needed: Option<f64>,
    pub samples: usize,
    pub duration: f64,
    pub dt: f64,
    /// Noise floor of the denoised signal, and of the raw one (force units).
    pub noise_floor: f64,
    pub raw_noise_floor: f64,
    /// Half width (samples) of the running median used.
    pub filter_half_width: usize,
    /// Samples per stick-slip cycle (the period, or the median interval between main slips).
    pub samples_per_cycle: Option<f64>,
    /// The period found (time units) and how: "autocorrelation" or "main-slip intervals".
    pub period: Option<f64>,
    pub period_method: Option<&'static str>,
    /// Autocorrelation at the period (regular in time above its threshold).
    pub autocorrelation: Compared,
    /// Main slips, and the drops counted as secondary (shoulders, ringing, rebounds).
    pub events: usize,
    pub secondary_events: usize,
    pub cycles: usize,
    /// Main slips per repeating cycle: 1, or 2–3 when a compound cycle repeats.
    pub events_per_cycle: usize,
    pub stages_tested: usize,
    /// Periods of `period` held by the record.
    pub periods: Option<f64>,
    pub interval_cv: Compared,
    pub shape_spread: Compared,
    /// "folded at the period" or "cut at main slips".
    pub shape_method: Option<&'static str>,
    pub curved_fraction: Compared,
    pub bend_consistency: Compared,
    /// Median over the stick stages of the smaller turn's time over the 10 %→90 % time (classifier
    /// 2.11): above its threshold the stages are rounded, curved (region III) though straight
    /// between their 10 % and 90 % levels.
    pub rounded_turns: Compared,
    /// Median samples of a main slip's fall from 90 % to 10 % of its drop: curvature is judged
    /// only above the threshold (slips resolved, not jumps).
    pub slip_samples: Compared,
    /// Steady-sliding tests: relative fluctuation, and median main slip over the raw noise floor.
    pub fluctuation: Compared,
    pub slip_to_noise: Compared,
    /// Raw noise floor over |median force|: the steady tests hold only below its threshold
    /// (classifier 2.7); above it a record with no slip over the noise is under-sampled.
    pub noise_level: Compared,
    /// The linear trend's change over the record in p5–p95 spreads of what it leaves: above its
    /// threshold a record that looks steady is one loading stage (undetermined).
    pub loading_trend: Compared,
    /// Which way the slips go: "falling" (slow rise, fast drop: a spring force) or "rising" (fast
    /// rise, slow fall: the grains' force on a washboard). A rising record is analysed negated;
    /// `detail` is given back in the record's own sign.
    pub slip_direction: &'static str,
    /// Coefficient of variation of the main drop sizes (reported, not used: with a constant
    /// loading rate irregular waiting times give irregular drops even when the shape is regular).
    pub drop_cv: Option<f64>,
    /// The stationarity check: the ringdown's envelope ratio, and the start transient dropped
    /// (every other feature is measured on what follows it; `samples` and `duration` are the whole
    /// record's).
    pub stationarity: stationarity::Stationarity,
    /// The narrow spectral line taken out before the analysis (a mains line), or null
    /// ([`features::narrow_line`]; classifier 2.10).
    pub narrow_line: Option<RemovedLine>,
    #[serde(skip)]
    pub detail: Detail,
}

/// A narrow line subtracted from the record before the analysis ([`features::narrow_line`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RemovedLine {
    /// Its period, in the record's time unit.
    pub period: f64,
    /// The share of the detrended record's variance it held.
    pub share: f64,
    /// Its bin's power over the median of the bins around it.
    pub prominence: f64,
}

/// What the plot needs.
#[derive(Clone, Debug, Default)]
pub struct Detail {
    pub denoised: Vec<f64>,
    /// Main slips.
    pub events: Vec<Event>,
    /// Secondary drops (shoulders, ringing, rebounds inside a cycle).
    pub secondary: Vec<Event>,
    pub stages: Vec<StageFit>,
    pub periodicity: Option<Periodicity>,
    /// When there is no period: why, and the autocorrelation looked at (for the plot).
    pub no_period: Option<features::NoPeriod>,
}

/// The measurements of one analysis (the base one, or a perturbed one for the confidence).
struct Measures {
    x: Vec<f64>,
    half: usize,
    sigma: f64,
    /// p5–p95 spread of x.
    spread: f64,
    main: Vec<Event>,
    secondary: Vec<Event>,
    periodicity: Option<Periodicity>,
    /// When not periodic: a period fitting at least `min_periods / 2` times (the signal's own
    /// slower cycle, held too few times for a time judgement), if its autocorrelation passes.
    slow: Option<Periodicity>,
    /// Intervals (samples) between main-slip peaks, grouped by `events_per_cycle` when cut.
    intervals: Vec<f64>,
    events_per_cycle: usize,
    /// Each cycle's shape distance and its weight (the stick stage's rise when cut at main slips:
    /// a small cycle's normalised shape carries its noise; 1 when folded).
    dists: Vec<(f64, f64)>,
    folded: bool,
    /// Judged by the short-record rules ([`Thresholds::min_short_events`]): folded at a period held
    /// fewer than `min_periods` times, or cut at fewer than `min_events` main slips.
    short: bool,
    stages: Vec<StageFit>,
    fluctuation: f64,
    slip_to_noise: f64,
    /// The raw noise floor over |median force|.
    noise_level: f64,
    /// The linear trend's change over the p5–p95 spread of what it leaves.
    trend: f64,
    drops: Vec<f64>,
    /// Median samples of a main slip's fall from 90 % to 10 % of its drop.
    slip_samples: f64,
}

/// What a perturbed analysis changes (README, "Confidence").
#[derive(Clone, Copy, Debug, PartialEq)]
struct Perturbation {
    event_scale: f64,
    half_delta: i64,
    trim_start: f64,
    trim_end: f64,
    curvature_scale: f64,
}

const BASE: Perturbation = Perturbation { event_scale: 1.0, half_delta: 0, trim_start: 0.0, trim_end: 0.0, curvature_scale: 1.0 };

/// The perturbations the confidence is measured over: the event thresholds, the filter width,
/// dropping a tenth of either end, the stage-fit thresholds, and each half of the record alone (a
/// label that holds on barely enough cycles does not hold on half of them: issue 11, a confidence
/// that means something).
const PERTURBATIONS: [Perturbation; 10] = [
    Perturbation { event_scale: 0.6, ..BASE },
    Perturbation { event_scale: 1.6, ..BASE },
    Perturbation { half_delta: -1, ..BASE },
    Perturbation { half_delta: 1, ..BASE },
    Perturbation { trim_start: 0.1, ..BASE },
    Perturbation { trim_end: 0.1, ..BASE },
    Perturbation { curvature_scale: 0.7, ..BASE },
    Perturbation { curvature_scale: 1.4, ..BASE },
    Perturbation { trim_start: 0.5, ..BASE },
    Perturbation { trim_end: 0.5, ..BASE },
];

/// Bootstrap resamplings of the cycles (intervals, shape distances, stage fits) in the confidence.
const BOOTSTRAP: usize = 100;

/// The filter's half width for a cycle of `spc` samples.
fn half_width(spc: Option<f64>, th: &Thresholds) -> usize {
    spc.map_or(th.max_median_half, |s| ((s / th.samples_per_median_half).round() as usize).clamp(1, th.max_median_half))
}

/// Samples per cycle: the period when periodic, else the median interval between main slips.
fn samples_per_cycle(periodicity: &Option<Periodicity>, main: &[Event], th: &Thresholds) -> Option<f64> {
    match periodicity {
        Some(p) if p.at_period > th.autocorrelation => Some(p.period),
        _ if main.len() >= 3 => match bursts(main, th) {
            // Slips in bursts: a cycle is a burst (the slips inside one are not under-sampled cycles).
            Some(b) if b.between.is_finite() => Some(b.between),
            _ => {
                let iv: Vec<f64> = main.windows(2).map(|w| (w[1].peak - w[0].peak) as f64).collect();
                Some(features::quantile(&iv, 0.5))
            }
        },
        _ => None,
    }
}

/// Main slips that come in bursts: how many bursts, the CV of the slips' intervals, and the median
/// interval between burst starts (samples; NaN with one burst).
struct Bursts {
    count: usize,
    cv: f64,
    between: f64,
    /// The bursts' total duration (first to last slip of each) over the span of all main slips.
    active: f64,
}

/// The main slips' bursts (see [`Thresholds::burst_cv`]): None when the slips are not clustered
/// (interval CV at most `burst_cv`), fewer than three, or active over `burst_active` of their span.
fn bursts(main: &[Event], th: &Thresholds) -> Option<Bursts> {
    if main.len() < 3 {
        return None;
    }
    let iv: Vec<f64> = main.windows(2).map(|w| (w[1].peak - w[0].peak) as f64).collect();
    let cv = features::cv(&iv);
    if !(cv > th.burst_cv) {
        return None;
    }
    let gap = th.burst_gap * features::quantile(&iv, 0.5);
    let starts: Vec<usize> = std::iter::once(main[0].peak).chain(main.windows(2).filter(|w| (w[1].peak - w[0].peak) as f64 > gap).map(|w| w[1].peak)).collect();
    let between: Vec<f64> = starts.windows(2).map(|w| (w[1] - w[0]) as f64).collect();
    let inside: f64 = main.windows(2).map(|w| (w[1].peak - w[0].peak) as f64).filter(|&d| d <= gap).sum();
    let span = (main[main.len() - 1].peak - main[0].peak) as f64;
    let active = inside / span;
    (active < th.burst_active).then(|| Bursts { count: starts.len(), cv, between: features::quantile(&between, 0.5), active })
}

/// (p95 − p5 of the detrended signal) / |median force|: how much the force fluctuates relative to
/// its level; and the linear trend's change over the record in units of that p95 − p5 (floored at
/// the noise floor `sigma`): how much one loading stage the record is.
fn fluctuation_and_trend(x: &[f64], level: f64, sigma: f64) -> (f64, f64) {
    let (rest, change) = features::detrended(x);
    let spread = features::spread_5_95(&rest);
    let fluctuation = if level != 0.0 { spread / level.abs() } else { f64::INFINITY };
    (fluctuation, change.abs() / spread.max(sigma))
}

/// The stronger of two periodicities (higher autocorrelation at the period).
/// The main slips of the narrowest-filtered signal `x1` (the first pass, before the filter width
/// is chosen from the samples per cycle; the stationarity check uses it too).
pub(crate) fn first_pass_main_slips(x1: &[f64], th: &Thresholds) -> Vec<features::Event> {
    features::main_slips(
        x1,
        th.event_noise_factor * features::noise_floor(x1),
        th.main_size_fraction,
        th.main_spread_fraction * features::spread_5_95(x1),
        th.shoulder_ratio,
        th.ringing_rate,
        th.rebound_fallback,
        th.rebound_time,
    )
    .0
}

fn stronger(a: Option<Periodicity>, b: Option<Periodicity>) -> Option<Periodicity> {
    match (a, b) {
        (Some(a), Some(b)) => Some(if b.at_period > a.at_period { b } else { a }),
        (a, b) => a.or(b),
    }
}

/// Measure a denoised signal `x` (raw noise floor `sigma_raw`, median of the raw force `level`).
fn measure(raw_periodicity: &Option<Periodicity>, x: Vec<f64>, half: usize, sigma_raw: f64, level: f64, th: &Thresholds, p: &Perturbation, known: Option<(f64, f64, f64, f64)>) -> Measures {
    let sigma = known.map_or_else(|| features::noise_floor(&x), |k| k.0);
    let spread = known.map_or_else(|| features::spread_5_95(&x), |k| k.2);
    let (main, secondary) = features::main_slips(
        &x,
        th.event_noise_factor * p.event_scale * sigma,
        th.main_size_fraction * p.event_scale,
        th.main_spread_fraction * p.event_scale * spread,
        th.shoulder_ratio,
        th.ringing_rate,
        th.rebound_fallback,
        th.rebound_time,
    );
    // On the denoised signal (impulsive spikes would swamp the autocorrelation's lag 0) and on the
    // raw one (a filter may erase a coarsely sampled period): the stronger of the two.
    let periodicity = stronger(features::periodicity(&x, th.min_periods), raw_periodicity.clone());
    let folded_long = periodicity.as_ref().is_some_and(|q| q.at_period > th.autocorrelation);
    let slow = if folded_long { None } else { features::periodicity(&x, th.min_periods / 2.0).filter(|q| q.at_period > th.autocorrelation) };
    // A short record's period (classifier 2.13): held `min_short_periods` to `min_periods` times,
    // its autocorrelation above the threshold by `short_margin_z` standard errors, and the cycle
    // of the main slips — at most three of them per period, as a compound cycle has (their median
    // interval at least a third of it). It is then the record's period, folded as a long record's
    // is. A slower cycle under many faster slips is no short record: the record is judged at the
    // slips' scale, and that cycle held so few times only lowers the confidence
    // (`autocorrelation_margin`) — the grains' force of figure 3 at K_c = 10, 100 d/s, some 70
    // contact spikes per cover–spring cycle held 6.4 times, was I for seeds 1–3 and II for 11–13
    // when the rule did not ask for the slips' cycle.
    let held = |q: &Periodicity| x.len() as f64 / q.period;
    let all_intervals: Vec<f64> = main.windows(2).map(|w| (w[1].peak - w[0].peak) as f64).collect();
    let median_interval = features::quantile(&all_intervals, 0.5);
    let short_period = slow.as_ref().is_some_and(|q| {
        held(q) >= th.min_short_periods && fisher_z(q.at_period, held(q), th.autocorrelation) > th.short_margin_z && !(median_interval < q.period / 3.0)
    });
    let (periodicity, slow) = if short_period { (slow, None) } else { (periodicity, slow) };
    let folded = folded_long || short_period;
    let short = short_period || (!folded && main.len() < th.min_events);
    let (events_per_cycle, dists, intervals) = if let (true, Some(q)) = (folded, &periodicity) {
        let med = median_interval;
        let k = if med.is_finite() && med > 0.0 { (q.period / med).round().clamp(1.0, 3.0) as usize } else { 1 };
        (k, features::folded_distances(&x, q.period).into_iter().map(|d| (d, 1.0)).collect(), all_intervals)
    } else {
        let (shapes, rises): (Vec<Vec<f64>>, Vec<f64>) = features::cycle_shapes_and_rises(&x, &main).into_iter().unzip();
        let (k, d, iv) = features::grouped(&shapes, &all_intervals, th.min_cycles);
        let w = rises.chunks_exact(k).map(|c| c.iter().sum::<f64>());
        (k, d.into_iter().zip(w).collect(), iv)
    };
    let stages: Vec<StageFit> = main
        .windows(2)
        // Each stick stage from where the loading starts (`settled`: after a rebound absorbed into
        // the slip before it, classifier 2.12).
        .filter_map(|w| {
            let prev = features::Event { trough: w[0].settled, ..w[0] };
            features::fit_stick(&x, prev.trough, w[1].peak).map(|s| StageFit { rounding: features::rounded_turns(&x, &prev, &w[1], &s), ..s })
        })
        .collect();
    let drops: Vec<f64> = main.iter().map(|e| x[e.peak] - x[e.trough]).collect();
    let (fluctuation, trend) = known.map_or_else(|| fluctuation_and_trend(&x, level, sigma), |k| (k.1, k.3));
    let slip_to_noise = features::quantile(&drops, 0.5) / sigma_raw;
    let noise_level = if level != 0.0 { sigma_raw / level.abs() } else { f64::INFINITY };
    let slips: Vec<f64> = main.iter().filter_map(|e| features::slip_samples(&x, e)).collect();
    let slip_samples = features::quantile(&slips, 0.5);
    Measures { x, half, sigma, spread, main, secondary, periodicity, slow, intervals, events_per_cycle, dists, folded, short, stages, fluctuation, slip_to_noise, noise_level, trend, drops, slip_samples }
}

/// Classify a uniformly sampled signal: the slips' direction first
/// ([`features::increment_skewness`]; a record whose slips rise is analysed negated, so every rule
/// below sees slow loading and fast slips), then the stationarity check ([`stationarity`]): a
/// ringdown is steady sliding, a start transient is dropped; then the analysis of what remains.
pub fn classify(signal: &ShearSignal, th: &Thresholds) -> Report {
    // A narrow line riding on the record (a mains line) is taken out first: its ripple on a loading
    // ramp drops like a small slip, and on a small cycle it changes the shape (classifier 2.10).
    let line = features::narrow_line(&signal.values);
    let mut r = match &line {
        Some(l) => classify_by_direction(&ShearSignal { t0: signal.t0, dt: signal.dt, values: features::without_line(&signal.values, l) }, th),
        None => classify_by_direction(signal, th),
    };
    r.narrow_line = line.map(|l| RemovedLine { period: l.period * signal.dt, share: l.share, prominence: l.prominence });
    if let Some(l) = &line {
        r.reason += &format!(
            " (a narrow line taken out first: period {:.1} samples, {:.1} % of the variance, {:.0}× the spectrum around it)",
            l.period,
            100.0 * l.share,
            l.prominence
        );
    }
    (r.stability, r.confidence) = (r.confidence, calibrated_confidence(r.confidence));
    r
}

/// [`classify`] before the calibration of the confidence (`confidence` holds the stability).
fn classify_by_direction(signal: &ShearSignal, th: &Thresholds) -> Report {
    if features::increment_skewness(&signal.values) <= 0.0 {
        return classify_falling(signal, th);
    }
    let negated = ShearSignal { t0: signal.t0, dt: signal.dt, values: signal.values.iter().map(|v| -v).collect() };
    let mut r = classify_falling(&negated, th);
    // Back in the record's own sign (the plot draws these on the record).
    r.slip_direction = "rising";
    r.detail.denoised.iter_mut().for_each(|v| *v = -*v);
    for s in &mut r.detail.stages {
        s.line.iter_mut().chain(s.cubic.iter_mut()).for_each(|c| *c = -*c);
    }
    r
}

/// [`classify`] on a record whose slips fall.
fn classify_falling(signal: &ShearSignal, th: &Thresholds) -> Report {
    let n = signal.values.len();
    let mut st = stationarity::assess(&signal.values, th);
    // A trend with a decaying wiggle on it (a spring loading from rest) is one loading stage, not a
    // ringdown: the analysis below says so.
    // A ringdown whose last quarter is a loading ramp (a trend above `loading_trend` spreads of
    // what it leaves there) is a slip, its ringing, and the next stick stage still loading: one
    // cycle, not steady sliding (classifier 2.7; the simulated calibration gallery's c07 and c10,
    // undetermined by eye: "decaying ringing, then a smooth rising ramp with no further slip").
    let mut ramp_after = None;
    if st.ringdown {
        let x1 = features::running_median(&signal.values, 1);
        let (_, trend) = fluctuation_and_trend(&x1, features::quantile(&x1, 0.5), features::noise_floor(&x1));
        // A ringdown is an oscillation dying away: its first half, where the oscillation is large,
        // has a period (autocorrelation above its threshold at a lag fitting min_periods / 4 times
        // in it). Irregular bursts whose envelope happens to shrink are not one (the grains' force
        // of simulated calibration gallery c05, c51, II by eye; classifier 2.7).
        let oscillates = features::periodicity(&x1[..n / 2], th.min_periods / 2.0).is_some_and(|p| p.at_period > th.autocorrelation);
        if trend > th.loading_trend {
            st.ringdown = false;
            st.reason = format!("{}; but a trend of {trend:.0} spreads of what it leaves: one loading stage, not a ringdown", st.reason);
        } else if !oscillates {
            st.ringdown = false;
            st.reason = format!("{}; but its first half has no period: a shrinking envelope, not an oscillation dying away", st.reason);
        } else {
            let tail = &x1[3 * n / 4..];
            let (_, tail_trend) = fluctuation_and_trend(tail, features::quantile(tail, 0.5), features::noise_floor(tail));
            ramp_after = (tail_trend > th.loading_trend).then_some(tail_trend);
        }
    }
    if let Some(tail_trend) = ramp_after {
        let reason = format!(
            "one cycle: a ringdown (the envelope decays quarter by quarter to {:.2} of the first's) into a loading ramp (the last quarter's trend changes the force by {tail_trend:.0}× the spread of what it leaves, above {}): a slip and the next stick stage, longer than the record",
            st.envelope_ratio.unwrap_or(f64::NAN),
            th.loading_trend
        );
        return decided_by_stationarity(signal, th, st, Region::Undetermined, 0.0, Some(th.min_events as f64), reason);
    }
    if st.ringdown {
        // The confidence: the ringdown test again without the first, or the last, tenth.
        let tenth = n / 10;
        let again = [&signal.values[tenth..], &signal.values[..n - tenth]]
            .iter()
            .filter(|v| stationarity::assess(v, th).ringdown)
            .count();
        let reason = format!(
            "steady sliding: a ringdown, the fluctuation's envelope decays quarter by quarter to {:.2} of the first's (below {:.2})",
            st.envelope_ratio.unwrap_or(f64::NAN),
            th.ringdown_ratio
        );
        return decided_by_stationarity(signal, th, st, Region::Steady, (1 + again) as f64 / 3.0, None, reason);
    }
    if st.dropped_samples == 0 {
        let mut r = analyse(signal, th);
        r.stationarity = st;
        return r;
    }
    let a = st.dropped_samples;
    let rest = ShearSignal { t0: signal.t0 + a as f64 * signal.dt, dt: signal.dt, values: signal.values[a..].to_vec() };
    let mut r = analyse(&rest, th);
    // Back on the whole record: how much longer it must be, the sample counts, the plot's indices.
    r.more_signal_needed = r.more_signal_needed.map(|m| (a as f64 + m * (n - a) as f64) / n as f64);
    r.samples = n;
    r.duration = signal.duration();
    let mut denoised = features::running_median(&signal.values[..a], r.filter_half_width);
    denoised.append(&mut r.detail.denoised);
    r.detail.denoised = denoised;
    for e in r.detail.events.iter_mut().chain(r.detail.secondary.iter_mut()) {
        (e.peak, e.trough, e.settled) = (e.peak + a, e.trough + a, e.settled + a);
    }
    for s in &mut r.detail.stages {
        (s.start, s.end) = (s.start + a, s.end + a);
    }
    r.reason = format!("{} (after a start transient: the first {:.0} % dropped)", r.reason, 100.0 * a as f64 / n as f64);
    r.stationarity = st;
    r
}

/// The analysis of `signal` with the outcome the stationarity check decided (a ringdown: steady;
/// a ringdown into a loading ramp: undetermined): the judgements undetermined, no autocorrelation
/// margin, the given confidence, reason and signal needed.
fn decided_by_stationarity(signal: &ShearSignal, th: &Thresholds, st: stationarity::Stationarity, region: Region, confidence: f64, more: Option<f64>, reason: String) -> Report {
    let mut r = analyse(signal, th);
    let u = Judgement::Undetermined;
    (r.region, r.time, r.shape, r.curvature) = (region, u, u, u);
    (r.confidence, r.autocorrelation_margin) = (confidence, 1.0);
    (r.more_signal_needed, r.finer_sampling_needed) = (more, None);
    r.reason = reason;
    r.stationarity = st;
    r
}

/// The analysis of a stationary record.
fn analyse(signal: &ShearSignal, th: &Thresholds) -> Report {
    let raw = &signal.values;
    let n = raw.len();
    let sigma_raw = features::noise_floor(raw);
    let level = features::quantile(raw, 0.5);
    // First pass with the narrowest filter, for the samples per cycle; then the filter they ask for.
    let raw_periodicity = features::periodicity(raw, th.min_periods);
    let x1 = features::running_median(raw, 1);
    let first_periodicity = stronger(features::periodicity(&x1, th.min_periods), raw_periodicity.clone());
    let first_main = first_pass_main_slips(&x1, th);
    let half = half_width(samples_per_cycle(&first_periodicity, &first_main, th), th);
    let x = if half == 1 { x1 } else { features::running_median(raw, half) };
    let base = measure(&raw_periodicity, x, half, sigma_raw, level, th, &BASE, None);
    let d = decide(&base, &base.intervals, &base.dists, &base.stages, th, 1.0);

    let confidence = if d.region == Region::Undetermined {
        0.0
    } else {
        let mut agree = 0.0;
        for p in &PERTURBATIONS {
            let m = if p.half_delta != 0 {
                let h = (half as i64 + p.half_delta).max(0) as usize;
                let x = features::running_median(raw, h);
                measure(&raw_periodicity, x, h, sigma_raw, level, th, p, None)
            } else if p.trim_start > 0.0 || p.trim_end > 0.0 {
                let a = (p.trim_start * n as f64) as usize;
                let b = n - (p.trim_end * n as f64) as usize;
                measure(&features::periodicity(&raw[a..b], th.min_periods), base.x[a..b].to_vec(), half, sigma_raw, level, th, p, Some((base.sigma, base.fluctuation, base.spread, base.trend)))
            } else if p.event_scale != 1.0 {
                measure(&raw_periodicity, base.x.clone(), half, sigma_raw, level, th, p, Some((base.sigma, base.fluctuation, base.spread, base.trend)))
            } else {
                // Stage-fit thresholds only: the same measures, decided again.
                let got = decide(&base, &base.intervals, &base.dists, &base.stages, th, p.curvature_scale);
                agree += f64::from(got.region == d.region);
                continue;
            };
            let got = decide(&m, &m.intervals, &m.dists, &m.stages, th, p.curvature_scale);
            agree += f64::from(got.region == d.region);
        }
        // Bootstrap of the cycles, deterministic.
        let mut rng = ChaCha8Rng::seed_from_u64(0x5eed);
        let pick = |v: &[f64], rng: &mut ChaCha8Rng| -> Vec<f64> { (0..v.len()).map(|_| v[rng.gen_range(0..v.len())]).collect() };
        let mut same = 0;
        for _ in 0..BOOTSTRAP {
            let iv = if base.intervals.is_empty() { Vec::new() } else { pick(&base.intervals, &mut rng) };
            let ds: Vec<(f64, f64)> = (0..base.dists.len()).map(|_| base.dists[rng.gen_range(0..base.dists.len())]).collect();
            let st: Vec<StageFit> = (0..base.stages.len()).map(|_| base.stages[rng.gen_range(0..base.stages.len())]).collect();
            same += usize::from(decide(&base, &iv, &ds, &st, th, 1.0).region == d.region);
        }
        (agree + same as f64 / BOOTSTRAP as f64) / (PERTURBATIONS.len() + 1) as f64
    };
    // Near the autocorrelation's threshold the label is a coin toss the perturbations above do not
    // see (none of them moves the autocorrelation much): the confidence is also the probability
    // that the estimate is on the side the label took (classifier 2.8).
    let margin = if d.region == Region::Undetermined { 1.0 } else { autocorrelation_margin(&base, &d, th) };
    let confidence = confidence * margin;

    let curved_th = (th.curvature_bic, th.curvature_effect);
    let mut stages = base.stages.clone();
    for s in &mut stages {
        s.curved = s.delta_bic > curved_th.0 && s.effect > curved_th.1;
    }
    let periodic = base.folded;
    let spc = samples_per_cycle(&base.periodicity, &base.main, th);
    let period = if periodic { base.periodicity.as_ref().map(|p| p.period) } else if base.main.len() >= 3 { spc } else { None };
    Report {
        schema: SCHEMA,
        region: d.region,
        confidence,
        stability: confidence,
        autocorrelation_margin: margin,
        time: d.time,
        shape: d.shape,
        curvature: d.curvature,
        reason: d.reason,
        more_signal_needed: d.more,
        finer_sampling_needed: d.finer,
        samples: n,
        duration: signal.duration(),
        dt: signal.dt,
        noise_floor: base.sigma,
        raw_noise_floor: sigma_raw,
        filter_half_width: base.half,
        samples_per_cycle: spc,
        period: period.map(|p| p * signal.dt),
        period_method: period.map(|_| if periodic { "autocorrelation" } else { "main-slip intervals" }),
        autocorrelation: Compared::above(base.periodicity.as_ref().map_or(f64::NAN, |p| p.at_period), th.autocorrelation),
        events: base.main.len(),
        secondary_events: base.secondary.len(),
        cycles: base.dists.len(),
        events_per_cycle: base.events_per_cycle,
        stages_tested: stages.len(),
        periods: period.map(|p| n as f64 / p),
        interval_cv: Compared::below(features::cv(&base.intervals), th.interval_cv),
        shape_spread: Compared::below(spread_of(&base.dists), if periodic { th.fold_spread } else { th.shape_spread }),
        shape_method: (!base.dists.is_empty()).then_some(if periodic { "folded at the period" } else { "cut at main slips" }),
        curved_fraction: Compared::above(
            if stages.is_empty() { f64::NAN } else { stages.iter().filter(|s| s.curved).count() as f64 / stages.len() as f64 },
            th.curved_fraction,
        ),
        bend_consistency: Compared::above(bend_consistency(&stages).unwrap_or(f64::NAN), th.bend_consistency),
        rounded_turns: Compared::above(median_rounding(&stages), th.rounded_turns),
        slip_samples: Compared { passes: base.slip_samples >= th.min_slip_samples, ..Compared::above(base.slip_samples, th.min_slip_samples) },
        fluctuation: Compared::below(base.fluctuation, th.steady_fluctuation),
        slip_to_noise: Compared::below(base.slip_to_noise, th.steady_slip_to_noise),
        noise_level: Compared::below(base.noise_level, th.steady_noise_level),
        loading_trend: Compared::above(base.trend, th.loading_trend),
        slip_direction: "falling",
        drop_cv: Compared::finite(features::cv(&base.drops)),
        stationarity: stationarity::Stationarity { envelope_ratio: None, ringdown: false, dropped_samples: 0, reason: String::new() },
        narrow_line: None,
        detail: Detail {
            no_period: if base.periodicity.is_none() { features::periodicity_explained(&base.x, th.min_periods).err() } else { None },
            denoised: base.x,
            events: base.main,
            secondary: base.secondary,
            stages,
            periodicity: base.periodicity,
        },
    }
}

/// For a label regular in time by its period (I, V): the probability that the autocorrelation at
/// the period is above its threshold, from the number of periods N the record holds: Fisher's z,
/// atanh(r) ± 1/√(N − 3) (each period one sample of the cycle-to-cycle correlation), so
/// Φ((atanh r − atanh threshold) √(N − 3)). 1 for other labels, or with 4 periods or fewer. Times,
/// when the record is not periodic, the probability that a slower cycle it holds 4–8 times is not
/// real (see the body).
fn autocorrelation_margin(m: &Measures, d: &Decision, th: &Thresholds) -> f64 {
    let z = |r: f64, periods: f64| fisher_z(r, periods, th.autocorrelation);
    // A slower cycle than the main slips, held fewer than `min_periods` times, whose autocorrelation
    // passes: the record may be that cycle with the main slips as fluctuations on it (the grains'
    // force at K_c = 10, 50 d/s: a 2 s oscillation under 0.1 s spikes, I by eye where the slips
    // say II), a reading the record is too short to decide. The label at the slips' scale holds
    // with the probability that the slower cycle's correlation is in truth below the threshold.
    let slower = m.slow.as_ref().map_or(1.0, |q| {
        let held = m.x.len() as f64 / q.period;
        let median_interval = features::quantile(&m.main.windows(2).map(|w| (w[1].peak - w[0].peak) as f64).collect::<Vec<_>>(), 0.5);
        if held < th.min_periods && held > 4.0 && median_interval < 0.5 * q.period {
            normal_cdf(-z(q.at_period, held))
        } else {
            1.0
        }
    });
    let Some(p) = m.periodicity.as_ref() else { return slower };
    // Only a label regular in time by the period rests on the autocorrelation passing: below the
    // threshold, the "period" of an irregular record is often the first bump of a correlation
    // that never repeats, and how far below it sits says nothing about its timing.
    if !(d.time == Judgement::Regular && m.folded) {
        return slower;
    }
    let periods = m.x.len() as f64 / p.period;
    if !(periods > 4.0) {
        return slower;
    }
    slower * normal_cdf(z(p.at_period, periods).abs())
}

/// Fisher's z of a correlation `r` estimated over `periods` periods against `threshold`:
/// (atanh r − atanh threshold) √(periods − 3) (each period one sample of the cycle-to-cycle
/// correlation).
fn fisher_z(r: f64, periods: f64, threshold: f64) -> f64 {
    let clamp = |r: f64| r.clamp(-0.999, 0.999);
    (clamp(r).atanh() - clamp(threshold).atanh()) * (periods - 3.0).sqrt()
}

/// Which side of `threshold` a short record's statistic lies on, beyond `z` standard errors
/// `se`: Some(true) below, Some(false) above, None when the interval holds the threshold.
fn beyond(value: f64, se: f64, threshold: f64, z: f64) -> Option<bool> {
    if value + z * se < threshold {
        Some(true)
    } else if value - z * se > threshold {
        Some(false)
    } else {
        None
    }
}

/// The standard error of a sample CV over `n` intervals when the true CV is `cv` (normal
/// approximation, McKay): cv·√(1/(2n) + cv²/n).
fn cv_standard_error(cv: f64, n: usize) -> f64 {
    cv * (0.5 / n as f64 + cv * cv / n as f64).sqrt()
}

/// The standard error of the weighted mean distance of the cycles (weighted spread over the
/// square root of the effective count).
fn spread_standard_error(dists: &[(f64, f64)]) -> f64 {
    let mean = spread_of(dists);
    let (sw, sw2, swd2) = dists.iter().fold((0.0, 0.0, 0.0), |(a, b, c), &(d, w)| (a + w, b + w * w, c + w * (d - mean).powi(2)));
    let n_eff = sw * sw / sw2;
    (swd2 / sw).sqrt() / n_eff.sqrt()
}

/// Φ(z), the standard normal distribution function (Abramowitz & Stegun 7.1.26, |error| < 1.5e-7).
fn normal_cdf(z: f64) -> f64 {
    let x = z.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly = t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-x * x).exp();
    if z >= 0.0 { 0.5 * (1.0 + erf) } else { 0.5 * (1.0 - erf) }
}

/// The shape spread: the weighted mean of the cycles' distances (NaN without cycles).
fn spread_of(dists: &[(f64, f64)]) -> f64 {
    let (sw, swd) = dists.iter().fold((0.0, 0.0), |(a, b), &(d, w)| (a + w, b + w * d));
    swd / sw
}

/// Median of the stick stages' [`StageFit::rounding`] (NaN without stages).
fn median_rounding(stages: &[StageFit]) -> f64 {
    let r: Vec<f64> = stages.iter().map(|s| s.rounding).filter(|r| r.is_finite()).collect();
    features::quantile(&r, 0.5)
}

/// How consistently the curved stick stages bend: |mean bend sign| over them (None with fewer
/// than three curved stages).
fn bend_consistency(stages: &[StageFit]) -> Option<f64> {
    let b: Vec<f64> = stages.iter().filter(|s| s.curved).map(|s| s.bend).collect();
    (b.len() >= 3).then(|| (b.iter().sum::<f64>() / b.len() as f64).abs())
}

struct Decision {
    region: Region,
    time: Judgement,
    shape: Judgement,
    curvature: Judgement,
    reason: String,
    more: Option<f64>,
    finer: Option<f64>,
}

/// The decision rules (README, "The analysis"), in order:
/// - **steady** when the signal is not periodic and the force fluctuates by less than
///   `steady_fluctuation` of its median, or no slip at all was found, or the median
///   main slip is below `steady_slip_to_noise` raw noise floors — but with a raw noise floor of
///   `steady_noise_level` of the median force or more, under-sampled (undetermined) instead;
/// - **under-sampled** (undetermined) when a cycle has fewer than `min_samples_per_cycle` samples;
/// - time: regular if periodic (autocorrelation at the period above its threshold) or the CV of the
///   intervals between ≥ min_events main slips is below its threshold; irregular if there are
///   enough main slips; else undetermined (too short);
/// - shape: regular / irregular by the spread of the folded periods (periodic) or of the cycles cut
///   at main slips (≥ min_cycles cycles);
/// - curvature: curved when more than `curved_fraction` of the stick stages are, bending one way,
///   or (classifier 2.11) when the shape is regular and the median stage's turns are rounded;
/// - region: irregular time + curved → III; regular time → V (regular shape) or I (irregular);
///   irregular time → IV (regular shape) or II (irregular).
fn decide(m: &Measures, intervals: &[f64], dists: &[(f64, f64)], stages: &[StageFit], th: &Thresholds, curvature_scale: f64) -> Decision {
    let periodic = m.folded;
    let acf = m.periodicity.as_ref().map_or(f64::NAN, |p| p.at_period);
    let n_events = m.main.len();
    let out = |region, time, shape, curvature, reason: String| Decision { region, time, shape, curvature, reason, more: None, finer: None };
    let u = Judgement::Undetermined;
    // One loading stage (the spring still loading, no slip yet): a trend that dwarfs what it
    // leaves, whatever that is (noise, a mains line or ADC steps on the ramp, which may even be
    // periodic and drop by more than the noise: a ripple on a ramp is no stick-slip at the
    // record's scale). A trend is not steady sliding; the record is shorter than one cycle, and a
    // time judgement needs `min_events` of them.
    if m.trend > th.loading_trend {
        let mut d = out(
            Region::Undetermined,
            u,
            u,
            u,
            format!(
                "one loading stage, shorter than a cycle: the trend changes the force by {:.0}× the spread of what it leaves (a stick-slip only below {})",
                m.trend, th.loading_trend
            ),
        );
        d.more = Some(th.min_events as f64);
        return d;
    }
    if !periodic {
        let why = if m.fluctuation < th.steady_fluctuation {
            Some(format!("the force fluctuates by {:.1} % of its mean and has no period", 100.0 * m.fluctuation))
        } else if n_events == 0 {
            Some("no slip and no period".to_string())
        } else if m.slip_to_noise < th.steady_slip_to_noise {
            Some(format!("the median drop is {:.1}× the noise floor (stick-slip needs ≥ {}) and there is no period", m.slip_to_noise, th.steady_slip_to_noise))
        } else {
            None
        };
        if let Some(why) = why {
            // No slip above the noise, but a noise as large as the mean force is no steady
            // sliding: what varies from one sample to the next is not resolved (a stick-slip of
            // two or three samples per cycle would look the same). The fluctuation test cannot
            // pass at such a noise level (its p5–p95 is several noise floors).
            if m.noise_level >= th.steady_noise_level {
                let mut d = out(
                    Region::Undetermined,
                    u,
                    u,
                    u,
                    format!(
                        "under-sampled or unresolved: {why}, but the noise floor is {:.0} % of the mean force (steady sliding only below {:.0} %): the force varies from one sample to the next as much as stick-slip would, a cycle of 2–3 samples would look the same",
                        100.0 * m.noise_level,
                        100.0 * th.steady_noise_level
                    ),
                );
                // A cycle of two samples at most was seen: at least min_samples_per_cycle / 2 finer.
                d.finer = Some(th.min_samples_per_cycle / 2.0);
                return d;
            }
            if m.fluctuation < th.steady_max_fluctuation {
                return out(Region::Steady, u, u, u, format!("steady sliding: {why}"));
            }
        }
    }
    // Slips in bursts, too few bursts: the record holds that many cycles, too few to judge.
    if !periodic {
        if let Some(b) = bursts(&m.main, th).filter(|b| b.count < th.min_events) {
            let mut d = out(
                Region::Undetermined,
                u,
                u,
                u,
                format!(
                    "{n_events} main slips in {} burst(s) (interval CV {:.2}, above {}: clustered; a burst holds the slips less than {}× the median interval apart, and the bursts last {:.0} % of the slips' span, under {:.0} %: separate slip events): {} cycle(s), a time judgement needs {}",
                    b.count, b.cv, th.burst_cv, th.burst_gap, 100.0 * b.active, 100.0 * th.burst_active, b.count, th.min_events
                ),
            );
            d.more = Some(th.min_events as f64 / b.count as f64);
            return d;
        }
    }
    if let Some(spc) = samples_per_cycle(&m.periodicity, &m.main, th) {
        if spc < th.min_samples_per_cycle {
            let mut d = out(
                Region::Undetermined,
                u,
                u,
                u,
                format!("under-sampled: {spc:.1} samples per cycle, needs ≥ {}", th.min_samples_per_cycle),
            );
            d.finer = Some(th.min_samples_per_cycle / spc);
            return d;
        }
    }
    // One cycle: a stage before the first main slip (or after the last) longer than every interval
    // between them by `lone_stage` is a cycle the record holds once; the slips inside are smaller
    // than the stick-slip (a ringdown after the one slip) and judge nothing.
    if n_events >= 2 {
        let longest = m.main.windows(2).map(|w| w[1].peak - w[0].peak).max().unwrap_or(0) as f64;
        let (lead, tail) = (m.main[0].peak as f64, (m.x.len() - 1 - m.main[n_events - 1].trough) as f64);
        let stage = lead.max(tail);
        if stage > th.lone_stage * longest {
            let mut d = out(
                Region::Undetermined,
                u,
                u,
                u,
                format!(
                    "one cycle: a stage of {:.0} % of the record {} the main slips, {:.1}× the longest interval between them (at most {})",
                    100.0 * stage / m.x.len() as f64,
                    if lead >= tail { "before" } else { "after" },
                    stage / longest,
                    th.lone_stage
                ),
            );
            d.more = Some((th.min_events as f64 * stage / m.x.len() as f64).max(1.0));
            return d;
        }
    }
    let cv = features::cv(intervals);
    let enough_events = n_events >= th.min_events;
    // A short record's judgements (classifier 2.13, [`Thresholds::min_short_events`]) only where
    // the few cycles it holds put the statistic beyond its threshold by its sampling error.
    let side = |v: Option<bool>| match v {
        Some(true) => Judgement::Regular,
        Some(false) => Judgement::Irregular,
        None => Judgement::Undetermined,
    };
    // The interval CV's standard error at the threshold (a test of "CV = interval_cv" against
    // either side: its error at the sample's own CV would make a small CV from few intervals look
    // sure; the synthetic very short IV family, 2.13's first form).
    let cv_se = cv_standard_error(th.interval_cv, intervals.len());
    let time = if periodic || enough_events && cv < th.interval_cv {
        Judgement::Regular
    } else if enough_events {
        Judgement::Irregular
    } else if m.short && n_events >= th.min_short_events {
        side(beyond(cv, cv_se, th.interval_cv, th.short_margin_z))
    } else {
        Judgement::Undetermined
    };
    let spread = spread_of(dists);
    let spread_th = if periodic { th.fold_spread } else { th.shape_spread };
    let min_cycles = if m.short { th.min_short_cycles } else { th.min_cycles };
    let shape = if dists.len() < min_cycles {
        Judgement::Undetermined
    } else if m.short {
        side(beyond(spread, spread_standard_error(dists), spread_th, th.short_margin_z))
    } else if spread < spread_th {
        Judgement::Regular
    } else {
        Judgement::Irregular
    };
    let curved: Vec<StageFit> = stages
        .iter()
        .map(|s| StageFit { curved: s.delta_bic > th.curvature_bic * curvature_scale && s.effect > th.curvature_effect * curvature_scale, ..*s })
        .collect();
    let frac = curved.iter().filter(|s| s.curved).count() as f64 / curved.len().max(1) as f64;
    let bend = bend_consistency(&curved).unwrap_or(0.0);
    // A slip over fewer than `min_slip_samples` is a jump: not region III's smooth stages, and no
    // curvature to judge around it (a spike train analysed negated has its decays for stick stages).
    let jumps = !(m.slip_samples >= th.min_slip_samples);
    let curvature = if curved.len() < min_cycles || jumps {
        Judgement::Undetermined
    } else if (frac > th.curved_fraction && bend > th.bend_consistency)
        || (shape == Judgement::Regular && median_rounding(&curved) > th.rounded_turns * curvature_scale)
    {
        Judgement::Curved
    } else {
        Judgement::Straight
    };
    let undetermined = |why: String, more: f64| Decision { region: Region::Undetermined, time, shape, curvature, reason: why, more: Some(more), finer: None };
    if time == Judgement::Undetermined {
        let short = if n_events >= th.min_short_events {
            format!(
                ", or {}–{} whose interval CV lies beyond {} by {} standard errors of {cv_se:.2} (CV {cv:.2})",
                th.min_short_events,
                th.min_events - 1,
                th.interval_cv,
                th.short_margin_z
            )
        } else {
            String::new()
        };
        return undetermined(
            format!("{n_events} main slip(s) and no period: a time judgement needs {} slips or {} periods{short}", th.min_events, th.min_periods),
            th.min_events as f64 / (n_events as f64).max(1.0),
        );
    }
    let held = m.periodicity.as_ref().map_or(0.0, |p| m.x.len() as f64 / p.period);
    let time_why = match (periodic, m.short) {
        (true, false) => format!("autocorrelation {acf:.2} at the period {:.1} samples", m.periodicity.as_ref().map_or(0.0, |p| p.period)),
        (true, true) => format!(
            "autocorrelation {acf:.2} at the period {:.1} samples; a short record of {held:.1} periods, above {} by {:.1} standard errors",
            m.periodicity.as_ref().map_or(0.0, |p| p.period),
            th.autocorrelation,
            fisher_z(acf, held, th.autocorrelation)
        ),
        (false, false) => format!("interval CV {cv:.2} over {n_events} main slips"),
        (false, true) => format!("interval CV {cv:.2} over {n_events} main slips, a short record: beyond {} by {} standard errors of {cv_se:.2}", th.interval_cv, th.short_margin_z),
    };
    if time == Judgement::Irregular && curvature == Judgement::Curved {
        let how = if frac > th.curved_fraction && bend > th.bend_consistency {
            format!("curved loading ({:.0} % of stick stages curved)", 100.0 * frac)
        } else {
            format!("rounded stages (regular shape, median turn {:.2} of the 10-90 % time, above {:.2})", median_rounding(&curved), th.rounded_turns * curvature_scale)
        };
        return out(Region::III, time, shape, curvature, format!("irregular in time ({time_why}) with {how}"));
    }
    if shape == Judgement::Undetermined {
        if m.short && dists.len() >= min_cycles {
            // A longer record (`min_events` slips or `min_periods` periods) is judged without the
            // margin: that is the signal needed.
            let more = if periodic { th.min_periods / held } else { th.min_events as f64 / (n_events as f64).max(1.0) };
            return undetermined(
                format!(
                    "a short record: its {} cycles' shape spread {spread:.3} ± {:.3} does not lie beyond {spread_th} by {} standard errors (from {} slips or {} periods on, no margin is asked)",
                    dists.len(),
                    spread_standard_error(dists),
                    th.short_margin_z,
                    th.min_events,
                    th.min_periods
                ),
                more.max(1.0),
            );
        }
        return undetermined(
            format!("{} cycle(s): a shape judgement needs {min_cycles}", dists.len()),
            min_cycles as f64 / (dists.len() as f64).max(1.0),
        );
    }
    let region = match (time, shape) {
        (Judgement::Regular, Judgement::Regular) => Region::V,
        (Judgement::Regular, _) => Region::I,
        (_, Judgement::Regular) => Region::IV,
        _ => Region::II,
    };
    let mut reason = format!(
        "{} in time ({time_why}), {} in shape (spread {spread:.3}, {})",
        if time == Judgement::Regular { "regular" } else { "irregular" },
        if shape == Judgement::Regular { "regular" } else { "irregular" },
        if periodic { "folded at the period" } else { "cut at main slips" },
    );
    if jumps && time == Judgement::Irregular && curved.len() >= min_cycles && frac > th.curved_fraction && bend > th.bend_consistency {
        reason += &format!(
            "; not III: stages fit curved ({:.0} %), but the slips are jumps ({:.1} samples from 90 to 10 %, under {})",
            100.0 * frac,
            m.slip_samples,
            th.min_slip_samples
        );
    }
    out(region, time, shape, curvature, reason)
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
        (r != Region::Undetermined && last.iter().all(|e| e.1 == r && e.2 >= SURE_CONFIDENCE)).then_some(r)
    }

    /// The label of the trailing run of evaluations that agree on one determined region with
    /// confidence ≥ 0.8, how many evaluations that run has, and how many samples it spans (from its
    /// first evaluation to the last). None when the last evaluation is not such a label.
    /// The sweeps' stopping rule asks how long a label has *held*, in cycles, from this.
    pub fn held(&self) -> Option<(Region, usize, usize)> {
        let sure = |e: &(usize, Region, f64)| e.1 != Region::Undetermined && e.2 >= SURE_CONFIDENCE;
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

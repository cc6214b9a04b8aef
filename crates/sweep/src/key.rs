//! What a cell's results depend on, in two keys, so that a classifier change costs a relabel and
//! never a re-simulation, and never leaves a stale label.
//!
//! - The [`SimulationKey`] names everything the simulated signal depends on: the resolved scene
//!   (seed, drive, duration and dt inside), the engine version, the run-length rule and what it
//!   gave (discarded start, expected cycle), and the stop rule with all it depends on (the hold
//!   rule, the signal it watches, the streaming classifier's version and thresholds). Its hash is
//!   the cell's name in the store (`cells/<hash>.json`, `.csv`).
//! - The [`LabelKey`] names everything a label depends on: the signal's content (SHA-256 of the
//!   cell's CSV) and the classifier (its version and the digest of its thresholds).
//!
//! A stored cell whose simulation key matches but whose label key names another classifier is
//! relabelled from its stored signal.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use slipmap_classify::Thresholds;

use crate::stopping::HoldRule;
use crate::sweep_plan::SignalChoice;

/// A classifier: its version and the digest of its thresholds.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClassifierId {
    /// `slipmap_classify::CLASSIFIER_VERSION`.
    pub version: String,
    /// `Thresholds::digest`.
    pub thresholds_digest: String,
}

impl ClassifierId {
    pub fn of(th: &Thresholds) -> ClassifierId {
        ClassifierId { version: slipmap_classify::CLASSIFIER_VERSION.into(), thresholds_digest: th.digest() }
    }
}

/// The bandwidth of the force sensor through which the grains' force is also classified
/// (`grains-lowpass`, README "What is classified"): the cutoff of a second-order Butterworth
/// low-pass (crate::cell::sensor_lowpass).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Bandwidth {
    /// Cutoff = this many times the cell's expected stick-slip frequency 1/T
    /// (`sweep_plan::run_length`): the sensor follows that many harmonics of a cycle.
    PerCycle(f64),
    /// Cutoff in Hz, whatever the cell.
    Hz(f64),
}

impl Bandwidth {
    /// The cutoff (Hz) for a cell whose expected cycle is `cycle_s` (s).
    pub fn cutoff_hz(self, cycle_s: f64) -> f64 {
        match self {
            Bandwidth::PerCycle(k) => k / cycle_s,
            Bandwidth::Hz(f) => f,
        }
    }
}

/// The sweeps' sensor: ten harmonics of the expected cycle. It keeps a stick-slip sawtooth's shape
/// and removes the millisecond contact spikes of cycles longer than about 0.1 s.
pub const SENSOR_BANDWIDTH: Bandwidth = Bandwidth::PerCycle(10.0);

/// The classifier that labels a sweep's stored signals (the default one unless a caller, a test
/// say, passes other thresholds), and the sensor bandwidth of the low-passed grains' force.
#[derive(Clone, Debug, PartialEq)]
pub struct Labeller {
    pub thresholds: Thresholds,
    pub bandwidth: Bandwidth,
}

impl Default for Labeller {
    fn default() -> Labeller {
        Labeller { thresholds: Thresholds::default(), bandwidth: SENSOR_BANDWIDTH }
    }
}

impl Labeller {
    pub fn id(&self) -> ClassifierId {
        ClassifierId::of(&self.thresholds)
    }

    /// Whether labels of `key` are this labeller's (same classifier and sensor bandwidth).
    pub fn made(&self, key: &LabelKey) -> bool {
        key.classifier == self.id() && key.bandwidth == Some(self.bandwidth)
    }
}

/// The run-length rule (PHYSICS.md §5, `sweep_plan::run_length`) and what it gave this cell; the
/// duration and ramp it chose are in the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunLengthKey {
    /// `sweep_plan::CELL_RULES`.
    pub rule: String,
    /// Seconds discarded at the start (s).
    pub discard_s: f64,
    /// Expected stick-slip cycle (s).
    pub cycle_s: f64,
}

/// The early-stop rule and everything it depends on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StopKey {
    /// Hold needed per region I…V, in expected cycles.
    pub hold: HoldRule,
    /// The force the streaming classifier watches.
    pub watched: SignalChoice,
    /// The streaming classifier.
    pub streaming: ClassifierId,
}

/// Everything a cell's simulated signal depends on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimulationKey {
    /// The resolved scene (TOML).
    pub scene: String,
    pub engine_version: String,
    pub run_length: RunLengthKey,
    /// The early-stop rule; none when the cell runs its planned length.
    pub stop: Option<StopKey>,
}

/// Everything a cell's labels depend on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelKey {
    /// SHA-256 of the cell's signal file (64 hex digits).
    pub signal_sha256: String,
    pub classifier: ClassifierId,
    /// The sensor bandwidth of the low-passed grains' force; none in cells labelled before it
    /// existed (they are relabelled).
    #[serde(default)]
    pub bandwidth: Option<Bandwidth>,
}

/// Both keys, as a cell records them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellKey {
    pub simulation: SimulationKey,
    pub label: LabelKey,
}

/// 32 hex digits of the SHA-256 of a key's JSON.
fn short_hash<T: Serialize>(key: &T) -> String {
    let json = serde_json::to_string(key).expect("keys always serialise");
    Sha256::digest(json.as_bytes()).iter().take(16).map(|b| format!("{b:02x}")).collect()
}

impl SimulationKey {
    /// The cell's name in the store.
    pub fn hash(&self) -> String {
        short_hash(self)
    }
}

impl LabelKey {
    pub fn hash(&self) -> String {
        short_hash(self)
    }
}

/// SHA-256 of a signal's bytes (64 hex digits).
pub fn signal_digest(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

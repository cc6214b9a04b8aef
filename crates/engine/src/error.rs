//! Typed errors of the engine. Each carries the file, field and value it is about.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A scene that cannot be read, parsed or accepted.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SceneError {
    #[error("{file}: cannot read the scene: {reason}")]
    Read { file: String, reason: String },
    #[error("{file}: not valid TOML: {reason}")]
    Syntax { file: String, reason: String },
    #[error("{file}: unknown field `{field}`; accepted here: {accepted}")]
    UnknownField { file: String, field: String, accepted: String },
    #[error("{file}: wrong type: {reason}")]
    Type { file: String, reason: String },
    #[error("{file}: field `{field}` = {value} is not accepted; expected {accepted}")]
    Invalid { file: String, field: String, value: String, accepted: String },
}

/// A scene that parses but must not be run (pre-flight refusal).
#[derive(Debug, Error, Clone, PartialEq, Serialize, Deserialize)]
#[error("refused by the pre-flight: {reason}\n  fix: {fix}")]
pub struct Refusal {
    pub reason: String,
    pub fix: String,
}

/// A run that went wrong while stepping: the state is not trustworthy from here on.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RunError {
    #[error(
        "non-finite state at step {step} (t = {time_s:.6} s): disk {disk} has position ({x}, {y}); \
         likely cause: time step too large for the contact stiffness or the cover spring"
    )]
    NonFinite { step: u64, time_s: f64, disk: usize, x: f64, y: f64 },
    #[error(
        "overlap beyond d/4 at step {step} (t = {time_s:.6} s): disks {i} and {j} ({}, {}) overlap by \
         {overlap_d:.3} d (limit {} d); likely cause: an impact faster than the contact stiffness \
         can stop (a high drive rate: lower the rate or raise Y or k_n), a load too large for the \
         stiffness (lower g or the cover mass), or a time step too large",
        overloads.first().map_or("?", |o| o.kind.name()),
        overloads.first().map_or("?", |o| if o.impact { "an impact" } else { "a slow overload" }),
        crate::OVERLAP_LIMIT_D
    )]
    Overlap { step: u64, time_s: f64, i: usize, j: usize, overlap_d: f64, overloads: Vec<Overload> },
    #[error("the packing does not match this scene: {reason}")]
    Packing { reason: String },
    #[error("stopped by the output sink: {reason}")]
    Sink { reason: String },
    #[error("cannot start {threads} threads for the pair kernel: {reason}")]
    Threads { threads: usize, reason: String },
}

/// Any engine failure.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EngineError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Refused(#[from] Refusal),
    #[error(transparent)]
    Run(#[from] RunError),
}

/// Which bodies a pair joins.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PairKind {
    GrainGrain,
    /// A grain and a disk of a blade column hanging from the cover.
    GrainBlade,
    /// A grain and a disk of the cover row.
    GrainCover,
    /// A grain and a frozen bottom disk.
    GrainBottom,
}

impl PairKind {
    pub fn name(self) -> &'static str {
        match self {
            PairKind::GrainGrain => "grain-grain",
            PairKind::GrainBlade => "grain-blade",
            PairKind::GrainCover => "grain-cover",
            PairKind::GrainBottom => "grain-bottom",
        }
    }
}

/// A pair beyond the overlap limit when the guard stopped a run, worst first in
/// [`RunError::Overlap`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Overload {
    pub i: usize,
    pub j: usize,
    pub kind: PairKind,
    /// Overlap / d̄.
    pub overlap_d: f64,
    /// Speed at which the pair approaches (cm/s, > 0 closing).
    pub approach_cm_s: f64,
    /// An impact: the contact's force is not balanced on the grain — the net contact force on it
    /// is at least half the pair's spring force, so the grain is being stopped, not held.
    /// Otherwise a slow overload: a load, balanced through the grain, that the contact's
    /// stiffness cannot carry within d/4.
    pub impact: bool,
}

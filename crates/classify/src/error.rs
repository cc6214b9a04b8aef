//! Typed errors of the classifier; each names the file and what is wrong with it.

use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum SignalError {
    #[error("{file}: cannot read: {reason}")]
    Read { file: String, reason: String },
    #[error("{file}: {reason}")]
    Empty { file: String, reason: String },
    #[error("{file}: {reason}")]
    Format { file: String, reason: String },
    #[error("{file}: column `{column}` does not exist; available: {available}")]
    Column { file: String, column: String, available: String },
    #[error("{file}: row {row}: value {value} is not finite (NaN or inf); every time and force must be a finite number (for a force written as NaN meaning a missing value, `--interpolate-nan` fills it)")]
    NonFinite { file: String, row: usize, value: f64 },
    #[error("{file}: row {row}: {reason}; time must increase strictly")]
    Time { file: String, row: usize, reason: String },
    #[error("{file}: {samples} samples; the analysis needs at least {needed}")]
    TooShort { file: String, samples: usize, needed: usize },
}

//! Files that are either complete or absent.

use std::fs;
use std::path::Path;

use crate::error::{Error, IoPath, Result};

/// Write then rename, so a reader never sees half a file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    fs::write(&tmp, bytes).writing(&tmp)?;
    fs::rename(&tmp, path).map_err(|source| Error::Rename { path: path.into(), source })?;
    Ok(())
}

/// `value` as pretty JSON, written atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T, what: &'static str) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|source| Error::Serialise { what, source })?;
    write_atomic(path, text.as_bytes())
}

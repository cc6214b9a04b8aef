//! Where a result came from, as LAMMPS' log records it: the command line, when it started, which
//! slipmap (version and git commit, when the binary was built from a checkout) and on which CPU.

use std::time::{SystemTime, UNIX_EPOCH};

use serde::Serialize;

/// Git commit of the checkout the binary was built from (build.rs; uncommitted changes are not
/// marked); absent when built outside a git checkout.
pub const GIT_COMMIT: Option<&str> = option_env!("SLIPMAP_GIT_COMMIT");

#[derive(Clone, Debug, Serialize)]
pub struct Provenance {
    /// The command line, program name first.
    pub command_line: Vec<String>,
    /// Start time, UTC, ISO 8601 (`2026-12-14T23:55:41Z`).
    pub started_utc: String,
    pub slipmap_version: &'static str,
    pub git_commit: Option<&'static str>,
    /// CPU model (from /proc/cpuinfo where there is one) and logical CPUs.
    pub cpu: String,
    pub logical_cpus: usize,
}

impl Provenance {
    pub fn now() -> Provenance {
        let secs = SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
        Provenance {
            command_line: std::env::args().collect(),
            started_utc: iso8601_utc(secs),
            slipmap_version: env!("CARGO_PKG_VERSION"),
            git_commit: GIT_COMMIT,
            cpu: cpu_model(),
            logical_cpus: std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        }
    }
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| t.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split_once(':')).map(|(_, v)| v.trim().to_string()))
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// Seconds since 1970 as `YYYY-MM-DDTHH:MM:SSZ` (proleptic Gregorian; Hinnant's civil-from-days).
pub fn iso8601_utc(secs: u64) -> String {
    let days = (secs / 86400) as i64;
    let rem = secs % 86400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z", rem / 3600, rem % 3600 / 60, rem % 60)
}

#[cfg(test)]
mod tests {
    use super::iso8601_utc;

    #[test]
    fn utc_dates_are_calendar_dates() {
        assert_eq!(iso8601_utc(0), "1970-01-01T00:00:00Z");
        // 2000-02-29 (a leap day of a century leap year) 12:34:56.
        assert_eq!(iso8601_utc(951_827_696), "2000-02-29T12:34:56Z");
        assert_eq!(iso8601_utc(1_798_761_599), "2026-12-31T23:59:59Z");
    }
}

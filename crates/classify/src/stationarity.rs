//! Stationarity (README, "The analysis", point 0): is the record one stationary process, or does
//! it start with a transient the eye skips, or is it a decaying oscillation (a ringdown towards
//! steady sliding)? The paper's own records discard a start; here the start to discard is found
//! from the record.
//!
//! The record (3-sample running median, linear trend of its last half removed) is cut into
//! windows a tenth of it long or two cycles if longer (the period, or the median interval between
//! main slips), each starting half a window after the one before; with fewer than 16 cycles (the
//! last half then holds too few such windows to show its own stationarity) the windows are one
//! period of the last half long (a whole period has the same envelope and level wherever it
//! starts), a transient is dropped only when at least `min_short_periods` periods follow it
//! (`min_periods` before classifier 2.13: fewer are now judged by the short-record rules), and
//! when the last half has no period no transient is searched. Each window has an envelope (p5–p95) and a level
//! (median); for a record whose last half is periodic, also the correlation of the window with
//! itself one period later (a window with no full period after it has none, and is judged on
//! envelope and level only).
//!
//! - **Ringdown** ([`is_ringdown`]): the envelopes of the four quarters decay one after the other,
//!   the last below `ringdown_ratio` × the first, and the decay either still runs at the end or
//!   has left a fluctuation that is small (a small fraction of the mean force, or near the noise
//!   floor). A fluctuation that dies away is no stick-slip (outcome `steady`); a large start
//!   followed by a stationary stick-slip of its own is a start transient (below).
//! - **Start transient**: the windows of the last half are the reference (their median envelope,
//!   level and correlation). A window is *off* when its envelope differs from the reference by more
//!   than a factor `stationary_envelope`, its level by more than `stationary_level` reference
//!   envelopes, or (periodic last half) its correlation at the period is below
//!   `stationary_correlation` × the reference's. When no reference window is off, the record is
//!   stationary from the end of the last off window that starts in the first half; everything
//!   before is dropped. When a reference window is off, the last half is not stationary either,
//!   and nothing is dropped (an irregular record stays whole).

use serde::Serialize;

use crate::features;
use crate::Thresholds;

/// What the stationarity check found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stationarity {
    /// Envelope (p5–p95) of the last quarter over the first's (null for records too short to
    /// cut into windows).
    pub envelope_ratio: Option<f64>,
    /// A ringdown (steady sliding).
    pub ringdown: bool,
    /// Samples dropped at the start as a transient (0 when the record is stationary).
    pub dropped_samples: usize,
    /// Why they were dropped (or why nothing was), one sentence.
    pub reason: String,
}

/// A window's shortest length, as a fraction of the record.
const WINDOW_FRACTION: f64 = 0.1;
/// Fewest samples a quarter of the record needs (half a window of the shortest record).
const MIN_WINDOW: usize = 16;

/// The ringdown test and the transient search on `raw` (see the module's documentation).
pub fn assess(raw: &[f64], th: &Thresholds) -> Stationarity {
    let n = raw.len();
    let x1 = features::running_median(raw, 1);
    // Windows hold at least two cycles (a window shorter than a cycle has an envelope and a level
    // that depend on where the cycle falls in it): the period when the record is periodic, else
    // the median interval between main slips.
    let cycle = match features::periodicity(&x1, th.min_periods) {
        Some(p) if p.at_period > th.autocorrelation => p.period,
        _ => {
            let main = crate::first_pass_main_slips(&x1, th);
            let iv: Vec<f64> = main.windows(2).map(|p| (p[1].peak - p[0].peak) as f64).collect();
            if iv.is_empty() { 0.0 } else { features::quantile(&iv, 0.5) }
        }
    };
    let mut w = ((n as f64 * WINDOW_FRACTION).max(2.0 * cycle)) as usize;
    let none = |reason: &str| Stationarity { envelope_ratio: None, ringdown: false, dropped_samples: 0, reason: reason.into() };
    if n < 8 * MIN_WINDOW {
        return none("too short to cut into windows");
    }
    let x = detrended_by_last_half(&x1);
    let q: Vec<f64> = (0..4).map(|k| features::spread_5_95(&x[k * n / 4..(k + 1) * n / 4])).collect();
    let ratio = if q[0] > 0.0 { q[3] / q[0] } else { 1.0 };
    let keep = |reason: String| Stationarity { envelope_ratio: Some(ratio), ringdown: false, dropped_samples: 0, reason };
    if is_ringdown(&q, raw, th) {
        return Stationarity { ringdown: true, ..keep(format!("ringdown: the envelope of the last quarter is {ratio:.2} of the first's, decaying quarter by quarter")) };
    }
    // The period of the last half (fitting min_periods / 2 times in it, min_periods in the record).
    let period = features::periodicity(&x[n / 2..], th.min_periods / 2.0).filter(|p| p.at_period > th.autocorrelation).map(|p| p.period.round() as usize);
    // With fewer than 16 cycles, two-cycle windows are too few in the last half (at least 7 are
    // needed) for its own stationarity to be judged. A periodic last half still can be (classifier
    // 2.3): a window exactly one period long has the same envelope and level wherever it starts,
    // so windows of one period, every half period, number at least 7 in a last half of 4 periods
    // or more. An aperiodic short record stays whole.
    let short = w > n / 8;
    if short {
        match period {
            Some(p) if p > 0 => w = p,
            _ => return keep(format!("fewer than 16 cycles of {cycle:.0} samples and no period in the last half: no start transient searched")),
        }
    }
    let step = (w / 2).max(1);
    let starts: Vec<usize> = (0..).map(|k| k * step).take_while(|&s| s + w <= n).collect();
    let env: Vec<f64> = starts.iter().map(|&s| features::spread_5_95(&x[s..s + w])).collect();
    let level: Vec<f64> = starts.iter().map(|&s| features::quantile(&x[s..s + w], 0.5)).collect();
    let first_half = starts.iter().take_while(|&&s| s < n / 2).count();
    // Reference: the last half's windows.
    let reference = first_half..starts.len();
    let med = |v: &[f64]| features::quantile(v, 0.5);
    let (env_ref, level_ref) = (med(&env[reference.clone()]), med(&level[reference.clone()]));
    if env_ref <= 0.0 {
        return keep("stationary (no fluctuation in the last half)".into());
    }
    let corr: Vec<f64> = match period {
        Some(p) if p > 0 => starts.iter().map(|&s| lag_correlation(&x, s, w, p)).collect(),
        _ => vec![f64::NAN; starts.len()],
    };
    let known: Vec<f64> = corr[reference.clone()].iter().copied().filter(|c| c.is_finite()).collect();
    let corr_ref = med(&known);
    let off = |k: usize| {
        let e = env[k] / env_ref;
        e > th.stationary_envelope
            || e < 1.0 / th.stationary_envelope
            || (level[k] - level_ref).abs() > th.stationary_level * env_ref
            || corr[k] < th.stationary_correlation * corr_ref
    };
    if reference.clone().any(off) {
        return keep("the last half is not stationary itself: nothing dropped".into());
    }
    match (0..first_half).rev().find(|&k| off(k)) {
        Some(k) => {
            let dropped = starts[k] + w;
            // A short record keeps its start when what would follow holds fewer than
            // `min_short_periods` periods: the time judgement could not be made on it, and the
            // windows (one period each) are too few to tell a transient from a slow drift of the
            // level.
            if short && ((n - dropped) as f64) < th.min_short_periods * w as f64 {
                return keep(format!(
                    "fewer than 16 cycles: a start transient ends at {:.0} %, but fewer than {} periods would follow: nothing dropped",
                    100.0 * dropped as f64 / n as f64,
                    th.min_short_periods
                ));
            }
            let why = if corr[k] < th.stationary_correlation * corr_ref {
                format!("its correlation at the last half's period is {:.2} against {:.2}", corr[k], corr_ref)
            } else if (level[k] - level_ref).abs() > th.stationary_level * env_ref {
                format!("its level differs from the last half's by {:.2} envelopes", (level[k] - level_ref).abs() / env_ref)
            } else {
                format!("its envelope is {:.2}× the last half's", env[k] / env_ref)
            };
            Stationarity {
                envelope_ratio: Some(ratio),
                ringdown: false,
                dropped_samples: dropped,
                reason: format!("start transient: the first {:.0} % dropped (the window ending there is off: {why})", 100.0 * dropped as f64 / n as f64),
            }
        }
        None => keep("stationary".into()),
    }
}

/// A quarter's envelope may exceed the previous one's by this factor and still count as decaying.
const DECAY_TOLERANCE: f64 = 1.1;
/// The decay still runs at the end when the last quarter's envelope is below this fraction of the
/// third's.
const STILL_DECAYING: f64 = 0.8;

/// The ringdown rule on the envelopes `q` of the four quarters: they decay quarter by quarter
/// (each at most `DECAY_TOLERANCE` × the one before, or small), the last is below `ringdown_ratio` × the
/// first, and either the decay still runs at the end (`STILL_DECAYING`) or what is left is small:
/// below `steady_fluctuation` of the median force or `steady_slip_to_noise` raw noise floors.
pub fn is_ringdown(q: &[f64], raw: &[f64], th: &Thresholds) -> bool {
    let (level, sigma) = (features::quantile(raw, 0.5).abs(), features::noise_floor(raw));
    let small = |e: f64| e < th.steady_fluctuation * level || e < th.steady_slip_to_noise * sigma;
    // Once a quarter is small, the next need only be small too (noise does not decay).
    let decaying = q.windows(2).all(|p| p[1] <= DECAY_TOLERANCE * p[0] || small(p[1])) && q[3] < th.ringdown_ratio * q[0];
    decaying && (q[3] < STILL_DECAYING * q[2] || small(q[3]))
}

/// `x` less the least-squares line of its last half (so a drift is not a change of level).
fn detrended_by_last_half(x: &[f64]) -> Vec<f64> {
    let h = x.len() / 2;
    let tail = &x[h..];
    let m = tail.len() as f64;
    let (tm, xm) = ((m - 1.0) / 2.0, tail.iter().sum::<f64>() / m);
    let (sty, stt) = tail.iter().enumerate().fold((0.0, 0.0), |(a, b), (k, v)| (a + (k as f64 - tm) * (v - xm), b + (k as f64 - tm).powi(2)));
    let slope = if stt > 0.0 { sty / stt } else { 0.0 };
    x.iter().enumerate().map(|(k, v)| v - xm - slope * (k as f64 - h as f64 - tm)).collect()
}

/// Pearson correlation of x[s..s+w] with x one `lag` later (as much of the window as has a sample
/// one lag later); NaN with fewer than 8 pairs.
fn lag_correlation(x: &[f64], s: usize, w: usize, lag: usize) -> f64 {
    let end = (s + w).min(x.len().saturating_sub(lag));
    if end < s + 8 {
        return f64::NAN;
    }
    let (a, b) = (&x[s..end], &x[s + lag..end + lag]);
    let m = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / m, b.iter().sum::<f64>() / m);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (p, q) in a.iter().zip(b) {
        sab += (p - ma) * (q - mb);
        saa += (p - ma).powi(2);
        sbb += (q - mb).powi(2);
    }
    if saa > 0.0 && sbb > 0.0 { sab / (saa * sbb).sqrt() } else { f64::NAN }
}

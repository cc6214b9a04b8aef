//! The measurements behind a label (METHODS.md §1–3): denoising, noise floor, slip events,
//! the spectrum against a red-noise background, cycle shapes and stage curvature.
//! Every feature is scale-free: it does not change if time or force are multiplied by a constant.

use rustfft::{num_complex::Complex, FftPlanner};
use serde::Serialize;

use crate::Thresholds;

/// Running median over `2 * half + 1` samples (edges use the available window): removes the
/// impulsive spikes of real recordings, where a MAD filter fails on quantised data (METHODS §3).
pub fn running_median(x: &[f64], half: usize) -> Vec<f64> {
    let n = x.len();
    let mut out = Vec::with_capacity(n);
    let mut win: Vec<f64> = Vec::with_capacity(2 * half + 1);
    for i in 0..n {
        let (a, b) = (i.saturating_sub(half), (i + half + 1).min(n));
        win.clear();
        win.extend_from_slice(&x[a..b]);
        let m = win.len() / 2;
        win.select_nth_unstable_by(m, |p, q| p.total_cmp(q));
        out.push(win[m]);
    }
    out
}

/// The median (the upper one for an even count); NaN for an empty slice. Reorders `v`.
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let m = v.len() / 2;
    v.select_nth_unstable_by(m, |p, q| p.total_cmp(q));
    v[m]
}

/// White-noise level of a denoised signal from its second differences (insensitive to linear
/// loading ramps): σ = 1.4826 MAD(Δ²x)/√6, floored at half the smallest non-zero step (the
/// quantisation of an ADC record) and at 1e-4 of the 5–95 % range.
pub fn noise_floor(x: &[f64]) -> f64 {
    let mut d2: Vec<f64> = x.windows(3).map(|w| (w[2] - 2.0 * w[1] + w[0]).abs()).collect();
    let sigma = 1.4826 * median(&mut d2) / 6f64.sqrt();
    let q = x
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let mut s: Vec<f64> = x.to_vec();
    s.sort_unstable_by(|a, b| a.total_cmp(b));
    let range = s[s.len() * 95 / 100] - s[s.len() * 5 / 100];
    let q = if q.is_finite() { 0.5 * q } else { 0.0 };
    sigma.max(q).max(1e-4 * range).max(f64::MIN_POSITIVE)
}

/// A slip event: the force falls from `peak` to `trough` (sample indices).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Event {
    pub peak: usize,
    pub trough: usize,
}

/// Slip events by hysteresis against the noise floor (METHODS §1, methods 1 and 5): a drop counts
/// when the force falls more than `h` below its running maximum, and a new loading ramp must rise
/// more than `h` above the running minimum before the next drop can start.
pub fn events(x: &[f64], h: f64) -> Vec<Event> {
    let mut out = Vec::new();
    let (mut loading, mut imax, mut imin) = (true, 0usize, 0usize);
    // Start in whichever phase the record begins.
    for (i, &v) in x.iter().enumerate() {
        if loading {
            if v > x[imax] {
                imax = i;
            } else if x[imax] - v > h {
                loading = false;
                imin = i;
            }
        } else if v < x[imin] {
            imin = i;
        } else if v - x[imin] > h {
            out.push(Event { peak: imax, trough: imin });
            loading = true;
            imax = i;
        }
    }
    // The first "event" may be the record starting mid-drop from an arbitrary level: it is kept
    // only if a loading ramp preceded it (peak not at the very start).
    if out.first().is_some_and(|e| e.peak == 0) {
        out.remove(0);
    }
    out
}

/// Spectral judgement inputs: the Welch PSD's strongest peak against an AR(1) (red-noise) fit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spectrum {
    /// Peak frequency, in cycles per sample · (1/dt) — i.e. Hz if time is in seconds.
    pub peak_frequency: f64,
    /// PSD / AR(1) background at the peak (dimensionless).
    pub prominence: f64,
    /// Share of the variance within the peak's half-power width (0–1).
    pub share: f64,
    /// Q = f_peak / FWHM.
    pub q: f64,
    /// Periods of the peak frequency held by the record.
    pub periods_in_record: f64,
    /// Frequencies (as peak_frequency) and PSD, for the plot.
    #[serde(skip)]
    pub freqs: Vec<f64>,
    #[serde(skip)]
    pub psd: Vec<f64>,
    #[serde(skip)]
    pub background: Vec<f64>,
}

/// Welch periodogram (Hann, 50 % overlap, `segments` segments) of x, and its peak against the
/// AR(1) spectrum with the same lag-1 autocorrelation and total power (Fisher's g fails against
/// red noise, METHODS §2).
pub fn spectrum(x: &[f64], dt: f64, segments: usize) -> Spectrum {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let len = (2 * n / (segments + 1)).max(16).min(n);
    let step = (len / 2).max(1);
    let hann: Vec<f64> = (0..len).map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / len as f64).cos()).collect();
    let fft = FftPlanner::new().plan_fft_forward(len);
    let mut psd = vec![0.0; len / 2 + 1];
    let mut buf = vec![Complex::new(0.0, 0.0); len];
    let mut count = 0;
    let mut start = 0;
    while start + len <= n {
        for k in 0..len {
            buf[k] = Complex::new((x[start + k] - mean) * hann[k], 0.0);
        }
        fft.process(&mut buf);
        for (k, p) in psd.iter_mut().enumerate() {
            *p += buf[k].norm_sqr();
        }
        count += 1;
        start += step;
    }
    for p in &mut psd {
        *p /= count.max(1) as f64;
    }
    // AR(1) background with the same lag-1 autocorrelation, scaled to the same total power.
    let (mut c0, mut c1) = (0.0, 0.0);
    for k in 0..n {
        let a = x[k] - mean;
        c0 += a * a;
        if k + 1 < n {
            c1 += a * (x[k + 1] - mean);
        }
    }
    let rho = if c0 > 0.0 { (c1 / c0).clamp(-0.999999, 0.999999) } else { 0.0 };
    let mut bg: Vec<f64> = (0..psd.len())
        .map(|k| {
            let w = 2.0 * std::f64::consts::PI * k as f64 / len as f64;
            (1.0 - rho * rho) / (1.0 - 2.0 * rho * w.cos() + rho * rho)
        })
        .collect();
    let total: f64 = psd.iter().skip(1).sum();
    let total_bg: f64 = bg.iter().skip(1).sum();
    for b in &mut bg {
        *b *= total / total_bg.max(f64::MIN_POSITIVE);
    }
    // Peak: largest ratio over the bins above the lowest two (a peak in the first bins is a trend).
    let (mut kp, mut best) = (2.min(psd.len() - 1), 0.0);
    for k in 2..psd.len() {
        let r = psd[k] / bg[k].max(f64::MIN_POSITIVE);
        if r > best {
            best = r;
            kp = k;
        }
    }
    let half = 0.5 * psd[kp];
    let mut lo = kp;
    while lo > 1 && psd[lo - 1] > half {
        lo -= 1;
    }
    let mut hi = kp;
    while hi + 1 < psd.len() && psd[hi + 1] > half {
        hi += 1;
    }
    let share = psd[lo..=hi].iter().sum::<f64>() / total.max(f64::MIN_POSITIVE);
    let df = 1.0 / (len as f64 * dt);
    let fwhm = ((hi - lo + 1) as f64) * df;
    let f_peak = kp as f64 * df;
    Spectrum {
        peak_frequency: f_peak,
        prominence: best,
        share,
        q: f_peak / fwhm,
        periods_in_record: f_peak * n as f64 * dt,
        freqs: (0..psd.len()).map(|k| k as f64 * df).collect(),
        psd,
        background: bg,
    }
}

/// Coefficient of variation of the intervals between successive event peaks.
pub fn interval_cv(ev: &[Event]) -> f64 {
    let iv: Vec<f64> = ev.windows(2).map(|w| (w[1].peak - w[0].peak) as f64).collect();
    cv(&iv)
}

pub fn cv(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return f64::NAN;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64;
    var.sqrt() / m
}

/// Points per stick and per slip stage in the normalised cycle shape.
const STICK_POINTS: usize = 32;
const SLIP_POINTS: usize = 16;

/// One cycle's normalised shape: its stick stage (previous trough → peak) and its slip stage
/// (peak → trough), each rescaled to unit duration and unit amplitude separately (so a regular
/// shape stays regular when waiting times vary, METHODS §7), resampled and concatenated.
pub fn cycle_shapes(x: &[f64], ev: &[Event]) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    for w in ev.windows(2) {
        let (a, p, b) = (w[0].trough, w[1].peak, w[1].trough);
        if p <= a + 1 || b <= p {
            continue;
        }
        let mut shape = resample_unit(&x[a..=p], STICK_POINTS);
        shape.extend(resample_unit(&x[p..=b], SLIP_POINTS));
        out.push(shape);
    }
    out
}

fn resample_unit(seg: &[f64], m: usize) -> Vec<f64> {
    let (lo, hi) = seg.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    (0..m)
        .map(|k| {
            let u = k as f64 / (m - 1) as f64 * (seg.len() - 1) as f64;
            let i = (u.floor() as usize).min(seg.len() - 2);
            let w = u - i as f64;
            ((seg[i] + w * (seg[i + 1] - seg[i])) - lo) / span
        })
        .collect()
}

/// RMS distance of each cycle shape to the mean shape (0 = identical shapes; ~0.3 = unrelated).
pub fn shape_distances(shapes: &[Vec<f64>]) -> Vec<f64> {
    if shapes.is_empty() {
        return Vec::new();
    }
    let m = shapes[0].len();
    let mut mean = vec![0.0; m];
    for s in shapes {
        for (a, b) in mean.iter_mut().zip(s) {
            *a += b / shapes.len() as f64;
        }
    }
    shapes
        .iter()
        .map(|s| (s.iter().zip(&mean).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / m as f64).sqrt())
        .collect()
}

/// Curvature of one stage: fit a line and a cubic (a symmetric S-shaped slip has no quadratic
/// term, METHODS §7) against normalised time; curved when ΔBIC = n ln(RSS₁/RSS₃) − 2 ln n is
/// above `bic` and the cubic departs from the line by more than `effect` of the stage amplitude.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StageFit {
    pub start: usize,
    pub end: usize,
    pub delta_bic: f64,
    /// max |cubic − line| / stage amplitude.
    pub effect: f64,
    /// Sign of the bend: +1 when the cubic runs above the line a quarter into the stage (for a
    /// rising stage: saturating loading), −1 below, relative to the stage's direction.
    pub bend: f64,
    pub curved: bool,
    /// Line: f = a + b u; cubic coefficients c0..c3, u ∈ [0, 1] over the stage.
    pub line: [f64; 2],
    pub cubic: [f64; 4],
}

pub fn fit_stage(x: &[f64], start: usize, end: usize, th: &Thresholds) -> Option<StageFit> {
    // The running median flattens the corners at each end over its half width: trim them.
    let (start, end) = (start + th.median_half, end.saturating_sub(th.median_half));
    if end <= start {
        return None;
    }
    let n = end + 1 - start;
    if n < 10 {
        return None;
    }
    let seg = &x[start..=end];
    let us: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
    let line = lstsq::<2>(&us, seg)?;
    let cubic = lstsq::<4>(&us, seg)?;
    let eval = |c: &[f64], u: f64| c.iter().rev().fold(0.0, |acc, &ci| acc * u + ci);
    let rss = |c: &[f64]| us.iter().zip(seg).map(|(&u, &y)| (y - eval(c, u)).powi(2)).sum::<f64>();
    let (r1, r3) = (rss(&line), rss(&cubic).max(f64::MIN_POSITIVE));
    let delta_bic = n as f64 * (r1 / r3).max(1.0).ln() - 2.0 * (n as f64).ln();
    let (lo, hi) = seg.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let amp = (hi - lo).max(f64::MIN_POSITIVE);
    let effect = us.iter().map(|&u| (eval(&cubic, u) - eval(&line, u)).abs()).fold(0.0, f64::max) / amp;
    let bend = ((eval(&cubic, 0.25) - eval(&line, 0.25)) * line[1].signum()).signum();
    Some(StageFit {
        start,
        end,
        delta_bic,
        effect,
        bend,
        curved: delta_bic > th.curvature_bic && effect > th.curvature_effect,
        line: [line[0], line[1]],
        cubic: [cubic[0], cubic[1], cubic[2], cubic[3]],
    })
}

/// Least squares polynomial fit of degree K−1 by the normal equations (K ≤ 4, u in [0, 1]).
fn lstsq<const K: usize>(u: &[f64], y: &[f64]) -> Option<[f64; K]> {
    let mut a = [[0.0; K]; K];
    let mut b = [0.0; K];
    for (&ui, &yi) in u.iter().zip(y) {
        let mut p = [1.0; K];
        for k in 1..K {
            p[k] = p[k - 1] * ui;
        }
        for r in 0..K {
            b[r] += p[r] * yi;
            for c in 0..K {
                a[r][c] += p[r] * p[c];
            }
        }
    }
    // Gaussian elimination with partial pivoting.
    for col in 0..K {
        let piv = (col..K).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..K {
            let f = a[r][col] / a[col][col];
            for c in col..K {
                a[r][c] -= f * a[col][c];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0.0; K];
    for r in (0..K).rev() {
        let s: f64 = (r + 1..K).map(|c| a[r][c] * x[c]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    Some(x)
}

/// Group consecutive cycles k at a time (k = 1, 2, 3): a periodic signal whose period holds k
/// different slips (a double-peaked washboard) is regular in shape and time as a group of k. Returns
/// the k with the smallest mean shape spread (ties: the smallest k), the group shapes' distances to
/// their mean, and the intervals between group starts.
pub fn grouped(shapes: &[Vec<f64>], intervals: &[f64], min_groups: usize) -> (usize, Vec<f64>, Vec<f64>) {
    let mut best = (1usize, shape_distances(shapes), intervals.to_vec());
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    for k in 2..=3 {
        let groups: Vec<Vec<f64>> = shapes.chunks_exact(k).map(|c| c.concat()).collect();
        if groups.len() < min_groups {
            break;
        }
        let d = shape_distances(&groups);
        // A grouping must halve the spread to be preferred: a real compound period does far
        // better than that, while grouping unrelated cycles barely changes the spread.
        if mean(&d) < 0.5 * mean(&best.1) {
            let iv: Vec<f64> = intervals.chunks_exact(k).map(|c| c.iter().sum()).collect();
            best = (k, d, iv);
        }
    }
    best
}

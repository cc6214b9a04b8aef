//! The measurements behind a label (METHODS.md §1–3, §7): denoising, noise floor, candidate drops
//! and main slips, periodicity from the autocorrelation, cycle shapes (folded at the period or cut
//! at main slips) and stick-stage curvature.
//! Every feature is scale-free: it does not change if time or force are multiplied by a constant.

use rustfft::{num_complex::Complex, FftPlanner};
use serde::Serialize;


/// Running median over `2 * half + 1` samples (edges use the available window): removes the
/// impulsive spikes of real recordings, where a MAD filter fails on quantised data (METHODS §3).
/// The window is kept sorted: each step replaces the outgoing sample by the incoming one and moves
/// it into place.
pub fn running_median(x: &[f64], half: usize) -> Vec<f64> {
    let n = x.len();
    if half == 0 || n <= 2 * half + 1 {
        return (0..n)
            .map(|i| {
                let mut w = x[i.saturating_sub(half)..(i + half + 1).min(n)].to_vec();
                median(&mut w)
            })
            .collect();
    }
    let mut out = Vec::with_capacity(n);
    let width = 2 * half + 1;
    // Leading edge: growing windows.
    for i in 0..half {
        let mut w = x[..i + half + 1].to_vec();
        out.push(median(&mut w));
    }
    let mut win: Vec<f64> = x[..width].to_vec();
    win.sort_unstable_by(|a, b| a.total_cmp(b));
    out.push(win[half]);
    for i in half + 1..n - half {
        let (old, new) = (x[i - half - 1], x[i + half]);
        let mut k = win.iter().position(|w| w.to_bits() == old.to_bits()).unwrap_or(0);
        win[k] = new;
        while k > 0 && win[k - 1].total_cmp(&win[k]).is_gt() {
            win.swap(k - 1, k);
            k -= 1;
        }
        while k + 1 < width && win[k + 1].total_cmp(&win[k]).is_lt() {
            win.swap(k + 1, k);
            k += 1;
        }
        out.push(win[half]);
    }
    // Trailing edge: shrinking windows.
    for i in n - half..n {
        let mut w = x[i - half..].to_vec();
        out.push(median(&mut w));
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

/// White-noise level of a signal from its second differences (insensitive to linear loading
/// ramps): σ = 1.4826 MAD(Δ²x)/√6, floored at half the smallest non-zero step (the quantisation of
/// an ADC record) and at 1e-4 of the full range. Long records take the MAD over every k-th second
/// difference (at most 2¹⁸ of them), which estimates it as well.
pub fn noise_floor(x: &[f64]) -> f64 {
    let stride = (x.len() >> 18).max(1);
    let mut d2: Vec<f64> = x.windows(3).step_by(stride).map(|w| (w[2] - 2.0 * w[1] + w[0]).abs()).collect();
    let sigma = 1.4826 * median(&mut d2) / 6f64.sqrt();
    let (mut q, mut lo, mut hi) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for w in x.windows(2) {
        let d = (w[1] - w[0]).abs();
        if d > 0.0 && d < q {
            q = d;
        }
    }
    for &v in x {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    let q = if q.is_finite() { 0.5 * q } else { 0.0 };
    let range = if hi > lo { hi - lo } else { 0.0 };
    let sigma = if sigma.is_finite() { sigma } else { 0.0 };
    sigma.max(q).max(1e-4 * range).max(f64::MIN_POSITIVE)
}

/// Which way the slips go (METHODS §7; issue 11, defect b): stick-slip loads slowly and slips
/// fast, so its increments are skewed towards the slip's direction — a long tail of a few large
/// falls for a spring force, of a few large rises for the grains' force on a cover riding a
/// washboard (fast rise, slow fall). Returns the skewness m₃/m₂^{3/2} of the increments
/// x[k + L] − x[k] at the lag L (1, 2, 4, … up to n/32) where it is largest in magnitude (the lag
/// at which the slips stand out of the noise best): negative for falling slips, positive for
/// rising ones, near 0 for a symmetric signal (a sine, noise). Long records use every k-th
/// increment (at most 2¹⁸ per lag).
pub fn increment_skewness(x: &[f64]) -> f64 {
    let n = x.len();
    let stride = (n >> 18).max(1);
    let mut best = 0.0f64;
    let mut lag = 1;
    while lag <= n / 32 {
        let (mut s1, mut count) = (0.0, 0.0);
        for k in (0..n - lag).step_by(stride) {
            s1 += x[k + lag] - x[k];
            count += 1.0;
        }
        let mean = s1 / count;
        let (mut m2, mut m3) = (0.0, 0.0);
        for k in (0..n - lag).step_by(stride) {
            let d = x[k + lag] - x[k] - mean;
            m2 += d * d;
            m3 += d * d * d;
        }
        let (m2, m3) = (m2 / count, m3 / count);
        let skew = if m2 > 0.0 { m3 / m2.powf(1.5) } else { 0.0 };
        if skew.is_finite() && skew.abs() > best.abs() {
            best = skew;
        }
        lag *= 2;
    }
    best
}

/// `x` less its least-squares line, and the line's change over the record (slope × (n − 1)).
pub fn detrended(x: &[f64]) -> (Vec<f64>, f64) {
    let n = x.len() as f64;
    let (tm, xm) = ((n - 1.0) / 2.0, x.iter().sum::<f64>() / n);
    let (sty, stt) = x.iter().enumerate().fold((0.0, 0.0), |(a, b), (k, v)| (a + (k as f64 - tm) * (v - xm), b + (k as f64 - tm).powi(2)));
    let slope = if stt > 0.0 { sty / stt } else { 0.0 };
    (x.iter().enumerate().map(|(k, v)| v - xm - slope * (k as f64 - tm)).collect(), slope * (n - 1.0))
}

/// A slip event: the force falls from `peak` to `trough` (sample indices); the next stick stage
/// starts at `settled` — the trough itself, or (classifier 2.12) the trough of the last rebound or
/// ringing swing absorbed into the slip ([`main_slips`] rules 3 and 4), after which the loading
/// starts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Event {
    pub peak: usize,
    pub trough: usize,
    pub settled: usize,
}

impl Event {
    /// A slip from `peak` to `trough` after which the loading starts at once.
    pub fn new(peak: usize, trough: usize) -> Event {
        Event { peak, trough, settled: trough }
    }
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
            out.push(Event::new(imax, imin));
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

/// How many samples a slip takes to fall from 90 % to 10 % of its drop (from the peak's level
/// less a tenth of the drop to the trough's plus a tenth, each crossing interpolated between
/// samples; None when the drop is not positive). The paper's region III is smooth, its slip stages
/// curved: a slip over one or two samples is a jump — a spike train's edge (issue 11, defect e) —
/// whose shape, and the curvature of the stages around it, the sampling does not resolve.
pub fn slip_samples(x: &[f64], e: &Event) -> Option<f64> {
    let drop = drop_of(x, e);
    if drop <= 0.0 || e.trough <= e.peak {
        return None;
    }
    let cross = |level: f64| (e.peak..e.trough).find(|&k| x[k + 1] < level).map(|k| k as f64 + (x[k] - level).max(0.0) / (x[k] - x[k + 1]));
    Some(cross(x[e.trough] + 0.1 * drop)? - cross(x[e.peak] - 0.1 * drop)?)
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

/// One cycle's normalised shape: its stick stage (from the last time the force is within 10 % of
/// the rise above the previous trough, so a ringing after that slip is left out, as in
/// [`fit_stick`]) to the peak, and its slip stage (peak → trough), each rescaled to unit duration
/// and unit amplitude separately (so a regular shape stays regular when waiting times vary,
/// METHODS §7), resampled and concatenated.
pub fn cycle_shapes(x: &[f64], ev: &[Event]) -> Vec<Vec<f64>> {
    cycle_shapes_and_rises(x, ev).into_iter().map(|c| c.0).collect()
}

/// [`cycle_shapes`], each with its stick stage's rise (force units).
pub fn cycle_shapes_and_rises(x: &[f64], ev: &[Event]) -> Vec<(Vec<f64>, f64)> {
    let mut out = Vec::new();
    for w in ev.windows(2) {
        let (a, p, b) = (w[0].settled, w[1].peak, w[1].trough);
        if p <= a + 1 || b <= p {
            continue;
        }
        let low = x[a] + 0.1 * (x[p] - x[a]);
        let a = (a..p).rev().find(|&k| x[k] <= low).unwrap_or(a);
        if p <= a + 1 {
            continue;
        }
        let mut shape = resample_unit(&x[a..=p], STICK_POINTS);
        shape.extend(resample_unit(&x[p..=b], SLIP_POINTS));
        out.push((shape, x[p] - x[a]));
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

/// Curvature of one stick (loading) stage, fitted between the last time the force is below 10 %
/// of the stage's rise and the first time it reaches 90 % of it (so a ringing after the previous
/// slip and the rounding just before the next one are not taken for curvature, METHODS §7): a
/// line and a cubic against normalised time (a symmetric S-shape has no quadratic term). Curved
/// (in the decision) when ΔBIC = n ln(RSS₁/RSS₃) − 2 ln n and the cubic's largest departure from
/// the line, as a fraction of the stage's rise, are both above their thresholds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StageFit {
    pub start: usize,
    pub end: usize,
    pub delta_bic: f64,
    /// max |cubic − line| / stage amplitude.
    pub effect: f64,
    /// Sign of the bend: +1 when a quadratic fit is concave (saturating loading), −1 convex.
    pub bend: f64,
    /// Set by the decision: both ΔBIC and effect above their thresholds.
    pub curved: bool,
    /// How rounded the stage's two turns are ([`rounded_turns`]; NaN until measured): the smaller
    /// of the time spent near the top and near the bottom, over the time from 10 % to 90 %.
    pub rounding: f64,
    /// Line: f = a + b u; cubic coefficients c0..c3, u ∈ [0, 1] over the fitted part.
    pub line: [f64; 2],
    pub cubic: [f64; 4],
}

/// Most points a stage is fitted on.
const FIT_POINTS: usize = 256;

/// Fewest samples a fitted stick stage needs.
pub const MIN_STAGE_SAMPLES: usize = 10;

/// Fit the stick stage from the trough at `trough` to the peak at `peak` (see [`StageFit`]).
pub fn fit_stick(x: &[f64], trough: usize, peak: usize) -> Option<StageFit> {
    if peak <= trough + 2 {
        return None;
    }
    let (lo, hi) = (x[trough], x[peak]);
    let rise = hi - lo;
    if rise <= 0.0 {
        return None;
    }
    let low = lo + 0.1 * rise;
    let start = (trough..=peak).rev().find(|&k| x[k] <= low).unwrap_or(trough);
    let high = lo + 0.9 * rise;
    let end = (start..=peak).find(|&k| x[k] >= high).unwrap_or(peak);
    let n = end + 1 - start;
    if end <= start || n < MIN_STAGE_SAMPLES {
        return None;
    }
    // Long stages are fitted on at most FIT_POINTS evenly strided samples (the fit's cost is per
    // point; the departure from a line is measured as well on 256 points as on 10⁴).
    let stride = n.div_ceil(FIT_POINTS);
    let seg: Vec<f64> = x[start..=end].iter().step_by(stride).copied().collect();
    let n = seg.len();
    let us: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
    let seg = &seg[..];
    let line = lstsq::<2>(&us, seg)?;
    let cubic = lstsq::<4>(&us, seg)?;
    let eval = |c: &[f64], u: f64| c.iter().rev().fold(0.0, |acc, &ci| acc * u + ci);
    let rss = |c: &[f64]| us.iter().zip(seg).map(|(&u, &y)| (y - eval(c, u)).powi(2)).sum::<f64>();
    let (r1, r3) = (rss(&line), rss(&cubic).max(f64::MIN_POSITIVE));
    let delta_bic = n as f64 * (r1 / r3).max(1.0).ln() - 2.0 * (n as f64).ln();
    let effect = us.iter().map(|&u| (eval(&cubic, u) - eval(&line, u)).abs()).fold(0.0, f64::max) / rise;
    // The bend's sign from a quadratic fit (concave, i.e. saturating, is +1): symmetric about the
    // middle of the stage, so the selection of the fitted part (it starts just after the force
    // leaves the 10 % level, and ends as it reaches 90 %) does not favour either sign.
    let bend = -lstsq::<3>(&us, seg)?[2].signum();
    Some(StageFit {
        start,
        end,
        delta_bic,
        effect,
        bend,
        curved: false,
        rounding: f64::NAN,
        line: [line[0], line[1]],
        cubic: [cubic[0], cubic[1], cubic[2], cubic[3]],
    })
}

/// How rounded the turns around a fitted stick stage are (classifier 2.11, region III's "smooth"
/// stages): a rounded S-shaped stage is nearly straight between its 10 % and 90 % levels (what
/// [`fit_stick`] fits), its curvature is in the turns. With the stage's own levels (its trough
/// `lo`, its peak `lo + rise`), the **top turn** is the time the force spends above 90 % of the rise
/// around the peak — from the stage's 90 % crossing up to the slip's 90 % crossing down — and the
/// **bottom turn** the time below 10 % around the trough — from the previous slip's 10 % crossing
/// down to the stage's 10 % crossing up; each over the stage's 10 %→90 % time. A straight ramp with
/// a fast slip spends 0.1/0.8 = 0.125 of that time in each band (plus the slip's share); a raised
/// cosine stick and slip 0.205/0.59 ≥ 0.35 of it, in both. The smaller of the two is returned: a
/// stage bent one way only (a saturating ramp, or a random bend) has one long turn, and a ringing
/// after the slip lengthens the bottom band only.
pub fn rounded_turns(x: &[f64], prev: &Event, next: &Event, fit: &StageFit) -> f64 {
    let (trough, peak) = (prev.trough, next.peak);
    let (lo, hi) = (x[trough], x[peak]);
    let rise = hi - lo;
    let (low, high) = (lo + 0.1 * rise, lo + 0.9 * rise);
    let span = fit.end.saturating_sub(fit.start) as f64;
    if span <= 0.0 || rise <= 0.0 {
        return f64::NAN;
    }
    let down_low = (prev.peak..=trough).find(|&k| x[k] <= low).unwrap_or(trough);
    let down_high = (peak..=next.trough.max(peak)).find(|&k| x[k] < high).unwrap_or(peak);
    let top = down_high.saturating_sub(fit.end) as f64 / span;
    let bottom = fit.start.saturating_sub(down_low) as f64 / span;
    top.min(bottom)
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

/// The drop of an event.
fn drop_of(x: &[f64], e: &Event) -> f64 {
    x[e.peak] - x[e.trough]
}

/// p95 − p5 of v (nearest rank), with one copy.
pub fn spread_5_95(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    let (k5, k95) = (((s.len() - 1) as f64 * 0.05).round() as usize, ((s.len() - 1) as f64 * 0.95).round() as usize);
    let (_, &mut lo, upper) = s.select_nth_unstable_by(k5, |a, b| a.total_cmp(b));
    let hi = if k95 > k5 { *upper.select_nth_unstable_by(k95 - k5 - 1, |a, b| a.total_cmp(b)).1 } else { lo };
    hi - lo
}

/// The q-quantile (0–1) of v (nearest rank); NaN for an empty slice.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    let k = ((s.len() - 1) as f64 * q).round() as usize;
    *s.select_nth_unstable_by(k, |a, b| a.total_cmp(b)).1
}

/// Main slips and secondary drops (METHODS §7, "secondary drops"). Four rules, at the scale of
/// the signal's own drops rather than of its noise:
///
/// 1. **Size**: the candidate drops (hysteresis at `h_noise`, [`events`]) give the scale of the
///    large drops, D₉₀ (their 90th percentile). The events are detected again with the hysteresis
///    `max(h_noise, size_fraction · D₉₀, floor)`: a drop smaller than that, or a rebound smaller
///    than that inside a fall, no longer splits a cycle. `floor` (a fraction of the signal's
///    p5–p95 spread) holds when noise drops outnumber the real ones so much that D₉₀ is a noise
///    drop.
/// 2. **Shoulder**: a fall interrupted by a rebound smaller than `shoulder_ratio` times both drops
///    around it is one slip (the two drops merge).
/// 3. **Ringing**: a rebound rising more than `ringing_rate` times faster than the loading ramps
///    (the median rate of the rises at least half the 90th-percentile rise) and by less than half
///    the drop before it is an oscillation after that slip, not a new loading stage (the rebound
///    and its fall are absorbed).
/// 4. **Rebound** (classifier 2.12, issue 11 item 2): a drop that (a) does not fall back — it
///    undoes less than `rebound_fallback` of the rise before it, where a stick-slip cycle, however
///    small, falls back about as far as it rose (IV's and III's drops equal their rises, II's are
///    0.5–1.5 of them) — (b) comes early in its cycle — its rise, from the previous slip's trough,
///    lasts less than `rebound_time` times the loading stage that follows it — and (c) is smaller
///    than the slip before it and rises less than that slip fell (it stays below the peak), is
///    the cover's swing after that slip (a spring force rebounding by a third of the drop and
///    settling a little, then loading), not a cycle of its own. Rule 3
///    does not catch it when the rebound is slow (half a swing of the cover, a tenth of the
///    cycle) or when the rebounds' rises, more than half the loading rise, are themselves among
///    the "loading ramps" rule 3 measures the rate against.
///    The rebound and its fall are absorbed as in rule 3 (the lower trough ends the slip: ending
///    it at the rebound's trough instead, where the loading starts, made the slip stages of the
///    calibration family's cycles differ wherever rule 4 and rule 3 each took some of them, IV →
///    II on a third of its calibration seeds); the next stick stage starts at the rebound's
///    trough ([`Event::settled`]). The same three tests, with a drop of at least `size_fraction`
///    of the slip's own, are applied to the candidate drops right after each main slip: a rebound
///    whose settling is below rule 1's size is no event, but still comes before the loading.
///    Thresholds set on the calibration seeds of `tests/families::spring_rebound` (README).
///
/// Secondary drops: the candidates that are not a main slip's own (that do not start at a main
/// slip's peak, and do not end at its trough unless they start at its peak or before it); a drop
/// inside a main slip (a shoulder's, a rebound's) ends at its trough but starts inside it.
///
/// Returns (main slips, secondary drops), in time order.
#[allow(clippy::too_many_arguments)]
pub fn main_slips(x: &[f64], h_noise: f64, size_fraction: f64, floor: f64, shoulder_ratio: f64, ringing_rate: f64, rebound_fallback: f64, rebound_time: f64) -> (Vec<Event>, Vec<Event>) {
    let candidates = events(x, h_noise);
    let drops: Vec<f64> = candidates.iter().map(|e| drop_of(x, e)).collect();
    if candidates.len() < 3 {
        return (candidates, Vec::new());
    }
    let d90 = quantile(&drops, 0.9);
    let h_main = h_noise.max(size_fraction * d90).max(floor);
    let mut main = if h_main > h_noise { events(x, h_main) } else { candidates.clone() };
    // Rules 2 and 3 on the zigzag of alternating troughs and peaks.
    let rise = |m: &[Event], i: usize| x[m[i].peak] - x[m[i - 1].trough];
    let rate = |m: &[Event], i: usize| rise(m, i) / (m[i].peak - m[i - 1].trough).max(1) as f64;
    loop {
        let n = main.len();
        if n < 3 {
            break;
        }
        let rises: Vec<f64> = (1..n).map(|i| rise(&main, i)).collect();
        let r90 = quantile(&rises, 0.9);
        let loading: Vec<f64> = (1..n).filter(|&i| rise(&main, i) >= 0.5 * r90).map(|i| rate(&main, i)).collect();
        let ref_rate = quantile(&loading, 0.5);
        let mut merged = false;
        let mut i = 1;
        while i < main.len() {
            let (r, d_prev, d) = (rise(&main, i), drop_of(x, &main[i - 1]), drop_of(x, &main[i]));
            let shoulder = r < shoulder_ratio * d_prev.min(d);
            let ringing = rate(&main, i) > ringing_rate * ref_rate && r < 0.5 * d_prev;
            // Rule 4: the rise to this drop's peak, and the loading stage after its trough (after
            // the last slip, what the record holds of it).
            let next = if i + 1 < main.len() { main[i + 1].peak } else { x.len() - 1 } - main[i].trough;
            let rebound = is_rebound(r, d, d_prev, main[i].peak - main[i - 1].trough, next, rebound_fallback, rebound_time);
            if shoulder || ringing || rebound {
                let (a, b) = (main[i - 1], main[i]);
                // The first peak stays (the rebound is lower: r < d_prev); the lower trough is the
                // end of the slip. The next stick stage starts after the later drop (classifier
                // 2.12): after a swing absorbed (rules 3 and 4), at its trough — a rebound stays
                // above the stage's 10 % level, so a fit from the slip's trough would take the
                // swing for curvature.
                let trough = if x[b.trough] < x[a.trough] { b.trough } else { a.trough };
                let settled = b.settled;
                main[i - 1] = Event { peak: a.peak, trough, settled };
                main.remove(i);
                merged = true;
            } else {
                i += 1;
            }
        }
        if !merged {
            break;
        }
    }
    // Rule 4 on the candidates (classifier 2.12): a rebound whose settling drop is below the
    // size rule (rule 1: a tenth of the large drops) is no event above, but its swing still comes
    // before the loading. The first candidates after a main slip's trough that are rebounds of it
    // by rule 4's three tests, and drop by at least `size_fraction` of that slip's own drop (the
    // size rule at the slip's scale, so that a noise drop early in a stage does not move its
    // start), move where the next stick stage starts to after them.
    for j in 0..main.len() {
        let next_peak = if j + 1 < main.len() { main[j + 1].peak } else { x.len() - 1 };
        let d_slip = drop_of(x, &main[j]);
        let mut settled = main[j].settled;
        // The candidates are in time order: the first one starting after the slip is found by
        // bisection (a pass over all of them per main slip would be quadratic on long records).
        let first = candidates.partition_point(|c| c.peak <= settled);
        for c in &candidates[first..] {
            if c.trough >= next_peak {
                break;
            }
            let (r, d) = (x[c.peak] - x[settled], drop_of(x, c));
            if d >= size_fraction * d_slip && is_rebound(r, d, d_slip, c.peak - settled, next_peak - c.trough, rebound_fallback, rebound_time) {
                settled = c.trough;
            } else {
                break;
            }
        }
        main[j].settled = settled;
    }
    // Secondary: the candidates that are no main slip's own (see above). A candidate starting at
    // a main peak is that slip's first part; one ending at a main trough is its own unless it
    // starts inside the slip (the drop after a shoulder's or a rebound's top).
    let own = |c: &Event| main.iter().any(|m| c.peak == m.peak || (c.trough == m.trough && !(m.peak < c.peak && c.peak < m.trough)));
    let secondary = candidates.into_iter().filter(|c| !own(c)).collect();
    (main, secondary)
}

/// Rule 4's three tests of [`main_slips`]: a drop `d` after a rise `r` (taking `t_rise` samples) that
/// follows a slip of drop `d_slip`, with `t_next` samples of loading after it, is that slip's
/// rebound when it (a) undoes less than `fallback` of its rise, (b) is smaller than the slip and
/// stays below its peak, and (c) rises in less than `time` times the loading stage after it.
fn is_rebound(r: f64, d: f64, d_slip: f64, t_rise: usize, t_next: usize, fallback: f64, time: f64) -> bool {
    d < fallback * r && d < d_slip && r < d_slip && (t_rise as f64) < time * t_next as f64
}

/// The signal's period from its autocorrelation (METHODS §2 and §7, "harmonic combs"): a periodic
/// signal of any form — sawtooth, washboard with shoulders, a harmonic-rich form, a sine — returns
/// close to 1 at its period, whatever its harmonic content, while a weak line (a mains line holding
/// 1 % of the variance) or red noise does not.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Periodicity {
    /// Period in samples (sub-sample, by parabolic interpolation of the peak).
    pub period: f64,
    /// Autocorrelation at the period (unbiased estimate, linear trend removed).
    pub at_period: f64,
    /// Lag spacing of `acf`, in samples (the signal is block-averaged for long records).
    #[serde(skip)]
    pub lag_step: f64,
    /// The autocorrelation at lags 0, lag_step, 2 lag_step, … (for the plot).
    #[serde(skip)]
    pub acf: Vec<f64>,
}

/// Largest series the autocorrelation's first pass works on (samples, after block-averaging).
const ACF_COARSE: usize = 1 << 14;
/// Coarse-pass lags per period below which the autocorrelation is recomputed more finely.
const ACF_MIN_LAGS: f64 = 24.0;

/// The fundamental period: among the local maxima of the autocorrelation after its first zero
/// crossing, at lags that fit at least `min_periods` times in the record, the first whose value is
/// at least 0.85 of the highest (so the fundamental wins over its multiples). None when the
/// autocorrelation never crosses zero in that range or has no maximum there.
pub fn periodicity(x: &[f64], min_periods: f64) -> Option<Periodicity> {
    periodicity_explained(x, min_periods).ok()
}

/// Why [`periodicity`] found no period, and the autocorrelation it looked at (empty when it was
/// not computed; lags `lag_step` samples apart), for the plot.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NoPeriod {
    pub why: String,
    pub lag_step: f64,
    pub acf: Vec<f64>,
}

/// [`periodicity`], saying why when there is no period.
pub fn periodicity_explained(x: &[f64], min_periods: f64) -> Result<Periodicity, NoPeriod> {
    let n = x.len();
    let q0 = n.div_ceil(ACF_COARSE).max(1);
    let first = periodicity_at(x, q0, min_periods)?;
    if q0 > 1 && first.period / (q0 as f64) < ACF_MIN_LAGS {
        let q1 = ((first.period / (2.0 * ACF_MIN_LAGS)).floor() as usize).clamp(1, q0);
        if q1 < q0 {
            return periodicity_at(x, q1, min_periods);
        }
    }
    Ok(first)
}

fn periodicity_at(x: &[f64], q: usize, min_periods: f64) -> Result<Periodicity, NoPeriod> {
    let y: Vec<f64> = x.chunks_exact(q).map(|c| c.iter().sum::<f64>() / q as f64).collect();
    let m = y.len();
    let not_computed = |why: String| NoPeriod { why, lag_step: q as f64, acf: Vec::new() };
    if m < 16 {
        return Err(not_computed(format!("{m} points after block-averaging, needs 16")));
    }
    // Remove the linear trend (a drift would correlate at every lag).
    let tm = (m - 1) as f64 / 2.0;
    let ym = y.iter().sum::<f64>() / m as f64;
    let (mut sty, mut stt) = (0.0, 0.0);
    for (k, v) in y.iter().enumerate() {
        sty += (k as f64 - tm) * (v - ym);
        stt += (k as f64 - tm).powi(2);
    }
    let slope = if stt > 0.0 { sty / stt } else { 0.0 };
    let len = (2 * m).next_power_of_two();
    let mut buf: Vec<Complex<f64>> = (0..len)
        .map(|k| if k < m { Complex::new(y[k] - ym - slope * (k as f64 - tm), 0.0) } else { Complex::new(0.0, 0.0) })
        .collect();
    let mut planner = FftPlanner::new();
    planner.plan_fft_forward(len).process(&mut buf);
    for c in &mut buf {
        *c = Complex::new(c.norm_sqr(), 0.0);
    }
    planner.plan_fft_inverse(len).process(&mut buf);
    let c0 = buf[0].re / m as f64;
    if c0 <= 0.0 {
        return Err(not_computed("the signal less its linear trend is constant".into()));
    }
    let kmax = ((m as f64 / min_periods).floor() as usize).min(m - 2);
    let acf: Vec<f64> = (0..=kmax + 1).map(|k| buf[k].re / (m - k) as f64 / c0).collect();
    let no_period = |why: String, acf: Vec<f64>| NoPeriod { why, lag_step: q as f64, acf };
    let Some(zero) = (1..=kmax).find(|&k| acf[k] <= 0.0) else {
        return Err(no_period(format!("it does not cross zero at lags that fit {min_periods} times in the record (fewer cycles, or a slow wander)"), acf));
    };
    let peaks: Vec<usize> = (zero + 1..=kmax).filter(|&k| acf[k] > 0.0 && acf[k] >= acf[k - 1] && acf[k] > acf[k + 1]).collect();
    let best = peaks.iter().map(|&k| acf[k]).fold(f64::NEG_INFINITY, f64::max);
    let Some(&k) = peaks.iter().find(|&&k| acf[k] >= 0.85 * best) else {
        return Err(no_period(format!("no positive maximum after its first zero crossing at lags that fit {min_periods} times in the record"), acf));
    };
    // Parabolic interpolation of the peak.
    let (a, b, c) = (acf[k - 1], acf[k], acf[k + 1]);
    let den = a - 2.0 * b + c;
    let delta = if den < 0.0 { (0.5 * (a - c) / den).clamp(-0.5, 0.5) } else { 0.0 };
    let at_period = (b - 0.25 * (a - c) * delta).min(1.0);
    Ok(Periodicity { period: (k as f64 + delta) * q as f64, at_period, lag_step: q as f64, acf })
}

/// Points per folded period.
const FOLD_POINTS: usize = 48;
/// Most periods compared when folding (evenly spread over a longer record).
const FOLD_MAX: usize = 200;

/// Shape regularity of a periodic signal: cut it into consecutive windows one period long, each
/// rescaled to zero mean and unit range (as the cycles cut at slips are: a varying amplitude is not
/// a varying shape) and aligned on the mean window by a shift of at most a quarter period (so a
/// slowly wandering phase does not count as a change of shape); the distance of each window is its
/// RMS difference from the mean window. Returns the distances.
pub fn folded_distances(x: &[f64], period: f64) -> Vec<f64> {
    let n = x.len();
    let m = FOLD_POINTS;
    let step = period / m as f64;
    let reach = m / 4;
    let margin = reach as f64 * step;
    let count = ((n as f64 - 1.0 - 2.0 * margin) / period).floor();
    if count < 2.0 {
        return Vec::new();
    }
    let count = count as usize;
    let stride = count.div_ceil(FOLD_MAX);
    let sample = |pos: f64| {
        let i = (pos.floor() as usize).min(n - 2);
        let w = pos - i as f64;
        x[i] + w * (x[i + 1] - x[i])
    };
    // Window k shifted by s steps, its mean removed; 2·reach extra points so shifts are slices.
    let windows: Vec<Vec<f64>> = (0..count)
        .step_by(stride)
        .map(|k| (0..m + 2 * reach).map(|j| sample(k as f64 * period + j as f64 * step)).collect())
        .collect();
    let at = |w: &[f64], s: usize| -> Vec<f64> {
        let v = &w[s..s + m];
        let mean = v.iter().sum::<f64>() / m as f64;
        let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| (a.min(y), b.max(y)));
        let range = (hi - lo).max(f64::MIN_POSITIVE);
        v.iter().map(|a| (a - mean) / range).collect()
    };
    let mut shifts = vec![reach; windows.len()];
    let mut template = vec![0.0; m];
    for pass in 0..3 {
        template.iter_mut().for_each(|t| *t = 0.0);
        for (w, &s) in windows.iter().zip(&shifts) {
            for (t, v) in template.iter_mut().zip(at(w, s)) {
                *t += v / windows.len() as f64;
            }
        }
        if pass == 2 {
            break;
        }
        for (w, s) in windows.iter().zip(shifts.iter_mut()) {
            *s = (0..=2 * reach)
                .min_by(|&a, &b| {
                    let e = |s: usize| at(w, s).iter().zip(&template).map(|(p, q)| (p - q).powi(2)).sum::<f64>();
                    e(a).total_cmp(&e(b))
                })
                .unwrap_or(reach);
        }
    }
    windows
        .iter()
        .zip(&shifts)
        .map(|(w, &s)| (at(w, s).iter().zip(&template).map(|(p, q)| (p - q).powi(2)).sum::<f64>() / m as f64).sqrt())
        .collect()
}

/// A narrow spectral line: a sinusoid of constant frequency and amplitude over the whole record
/// that holds a small share of its variance (a mains line, a pump's vibration: issue 11 item 7's
/// "weak mains line"). Found by [`narrow_line`], taken out by [`without_line`] before the
/// analysis (classifier 2.10).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Line {
    /// Period in samples (sub-sample).
    pub period: f64,
    /// Cosine and sine amplitudes at sample index k: a cos(2π k / period) + b sin(2π k / period).
    pub cos: f64,
    pub sin: f64,
    /// The share of the detrended record's variance it holds.
    pub share: f64,
    /// Its bin's power over the median power of the bins around it.
    pub prominence: f64,
}

/// The periodogram searched for a line covers at most this many samples (the record's first).
const LINE_SEARCH_SAMPLES: usize = 1 << 18;
/// Records shorter than this are not searched for a line (too few bins around it).
const LINE_MIN_SAMPLES: usize = 512;
/// Bins on each side of a candidate whose median is its background (the three next to it, its
/// own leakage, left out).
const LINE_BACKGROUND_BINS: usize = 32;
/// Largest peaks of the periodogram tried as a line.
const LINE_CANDIDATES: usize = 8;
/// A line stands this many times above its background. A periodogram bin of a smooth spectrum is
/// exponentially distributed about its local level: it exceeds R times the local median with
/// probability 2^−R, so no chance bump of aperiodic stick-slip or red noise reaches 100 (those of
/// the IV families reach 2–7), while a mains line holding 1 % of the variance stands 10²–10⁴
/// above it (the ratio grows with the record's length: 160–180 at 2,400 samples).
const LINE_PROMINENCE: f64 = 100.0;
/// A line holds less than this share of the variance: a larger one is part of the signal (an
/// oscillation, a ringdown, the grains passing at a constant rate), not something riding on it.
/// The mains line holds 1–2 %; the grains' force of the simulated calibration gallery has
/// lines of 5.8–8.5 % at its grain-passage period (c08, c11, c47, c50), which stay.
const LINE_MAX_SHARE: f64 = 0.05;
/// A peak at m times the frequency of a line at least as strong (m = 2 … this) is a harmonic of a
/// periodic signal, not a line riding on it.
const LINE_HARMONICS: usize = 16;

/// The most prominent narrow line of `x` that is not a harmonic of something stronger, or None.
/// The periodogram of the detrended record; a candidate peak (one of the most prominent) is a line when it
/// stands [`LINE_PROMINENCE`] times above the median of the bins around it, holds (with its two
/// neighbours) less than [`LINE_MAX_SHARE`] of the variance (on the first [`LINE_SEARCH_SAMPLES`]), and no line (a bin as prominent) at
/// 1/m of its frequency (m ≤ [`LINE_HARMONICS`]) is as strong. Its frequency is then refined by least squares (golden
/// section over ±1 bin, the fit of a cosine and a sine), so that subtracting it leaves no beat.
pub fn narrow_line(x: &[f64]) -> Option<Line> {
    let n = x.len();
    if n < LINE_MIN_SAMPLES {
        return None;
    }
    // The search on the first LINE_SEARCH_SAMPLES (a line runs through the whole record; a longer
    // periodogram would cost more than the rest of the analysis), the fit on all of it.
    let m = n.min(LINE_SEARCH_SAMPLES);
    let (y, _) = detrended(&x[..m]);
    let var = y.iter().map(|v| v * v).sum::<f64>() / m as f64;
    if var <= 0.0 {
        return None;
    }
    let mut buf: Vec<Complex<f64>> = y.iter().map(|&v| Complex::new(v, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(m).process(&mut buf);
    let half = m / 2;
    let p: Vec<f64> = buf[..=half].iter().map(|c| c.norm_sqr()).collect();
    let lo = LINE_BACKGROUND_BINS.max(4);
    if half <= 2 * lo {
        return None;
    }
    // Candidates: the local maxima above the lowest bins (where a trend's residue and red noise
    // sit) standing highest over their block's median power (blocks of 2 × LINE_BACKGROUND_BINS,
    // an O(n) first look: a weak line at a high frequency is far below the low-frequency bins).
    let block = 2 * LINE_BACKGROUND_BINS;
    let level: Vec<f64> = p.chunks(block).map(|c| quantile(c, 0.5).max(f64::MIN_POSITIVE)).collect();
    let height = |k: usize| p[k] / level[k / block];
    let mut peaks: Vec<usize> = (lo..half - 1).filter(|&k| p[k] > p[k - 1] && p[k] >= p[k + 1]).collect();
    let take = LINE_CANDIDATES.min(peaks.len());
    if take == 0 {
        return None;
    }
    peaks.select_nth_unstable_by(take - 1, |a, b| height(*b).total_cmp(&height(*a)));
    peaks.truncate(take);
    peaks.sort_by(|a, b| height(*b).total_cmp(&height(*a)));
    // A bin's power over the median of the bins around it.
    let prominence_of = |k: usize| {
        let around: Vec<f64> = (k.saturating_sub(LINE_BACKGROUND_BINS).max(1)..=(k + LINE_BACKGROUND_BINS).min(half)).filter(|j| j.abs_diff(k) > 2).map(|j| p[j]).collect();
        p[k] / quantile(&around, 0.5).max(f64::MIN_POSITIVE)
    };
    for k in peaks {
        let prominence = prominence_of(k);
        // A sinusoid of amplitude a has |Y_k|² = (a n / 2)² spread over its bin and the two next to
        // it, and a variance a² / 2.
        let share = 2.0 * (p[k - 1] + p[k] + p[k + 1]) / (m as f64 * m as f64) / var;
        let harmonic = (2..=LINE_HARMONICS).any(|m| {
            let j = (k as f64 / m as f64).round() as usize;
            j >= 2 && (j - 1..=j + 1).any(|i| p[i] >= p[k] && prominence_of(i) >= LINE_PROMINENCE)
        });
        if prominence < LINE_PROMINENCE || share >= LINE_MAX_SHARE || harmonic {
            continue;
        }
        // Refine the frequency (bins of the search) by the fit's explained power on the whole record.
        let y = if m < n { detrended(x).0 } else { y };
        let var = y.iter().map(|v| v * v).sum::<f64>() / n as f64;
        let explained = |bin: f64| sinusoid_fit(&y, m as f64 / bin).2;
        let (mut a, mut b) = (k as f64 - 1.0, k as f64 + 1.0);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
        let (mut fc, mut fd) = (explained(c), explained(d));
        // Until the bracket is 0.004 bins of the whole record wide (a phase drift of 0.025 rad over it).
        while (b - a) * (n as f64 / m as f64) > 0.004 {
            if fc > fd {
                (b, d, fd) = (d, c, fc);
                c = b - g * (b - a);
                fc = explained(c);
            } else {
                (a, c, fc) = (c, d, fd);
                d = a + g * (b - a);
                fd = explained(d);
            }
        }
        let period = m as f64 / (0.5 * (a + b));
        let (cos, sin, power) = sinusoid_fit(&y, period);
        return Some(Line { period, cos, sin, share: power / n as f64 / var, prominence });
    }
    None
}

/// Least-squares a cos(2π k / period) + b sin(2π k / period) to `y`: (a, b, explained sum of
/// squares). The cosine and sine are stepped by rotation (no trigonometry per sample).
fn sinusoid_fit(y: &[f64], period: f64) -> (f64, f64, f64) {
    let w = std::f64::consts::TAU / period;
    let (step_c, step_s) = (w.cos(), w.sin());
    let (mut c, mut s) = (1.0f64, 0.0f64);
    let (mut cc, mut ss, mut cs, mut yc, mut ys) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (k, &v) in y.iter().enumerate() {
        if k % 4096 == 0 {
            // Renormalise against rounding drift.
            (c, s) = ((w * k as f64).cos(), (w * k as f64).sin());
        }
        cc += c * c;
        ss += s * s;
        cs += c * s;
        yc += v * c;
        ys += v * s;
        (c, s) = (c * step_c - s * step_s, s * step_c + c * step_s);
    }
    let det = cc * ss - cs * cs;
    if det.abs() <= f64::MIN_POSITIVE {
        return (0.0, 0.0, 0.0);
    }
    let a = (yc * ss - ys * cs) / det;
    let b = (ys * cc - yc * cs) / det;
    (a, b, a * yc + b * ys)
}

/// `x` with `line` subtracted.
pub fn without_line(x: &[f64], line: &Line) -> Vec<f64> {
    let w = std::f64::consts::TAU / line.period;
    x.iter().enumerate().map(|(k, v)| v - line.cos * (w * k as f64).cos() - line.sin * (w * k as f64).sin()).collect()
}

#[cfg(test)]
mod line_tests {
    use super::*;

    /// A sawtooth of irregular waits (no line of its own) with a mains line of 1.5 % of its
    /// variance at 12.3 samples per period.
    fn irregular_sawtooth(with_line: bool) -> Vec<f64> {
        irregular_sawtooth_of(20_000, with_line)
    }

    fn irregular_sawtooth_of(n: usize, with_line: bool) -> Vec<f64> {
        let mut v = Vec::new();
        let mut state = 12345u64;
        let mut uniform = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        while v.len() < n {
            let f = 0.3 + 1.7 * uniform();
            let stick = (200.0 * f) as usize;
            v.extend((0..stick).map(|k| f * k as f64 / stick as f64));
            v.extend((0..4).map(|k| f * (1.0 - k as f64 / 4.0)));
        }
        let (y, _) = detrended(&v);
        let sd = (y.iter().map(|a| a * a).sum::<f64>() / y.len() as f64).sqrt();
        let a = sd * (2.0 * 0.015f64).sqrt();
        if with_line {
            for (k, x) in v.iter_mut().enumerate() {
                *x += a * (std::f64::consts::TAU * k as f64 / 12.3 + 0.4).sin();
            }
        }
        v
    }

    #[test]
    fn a_weak_mains_line_on_irregular_stick_slip_is_found_and_taken_out() {
        let x = irregular_sawtooth(true);
        let line = narrow_line(&x).expect("the mains line");
        assert!((line.period - 12.3).abs() < 0.01, "period {}", line.period);
        assert!((line.share - 0.015).abs() < 0.003, "share {}", line.share);
        let clean = irregular_sawtooth(false);
        let residual = without_line(&x, &line).iter().zip(&clean).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let amplitude = line.cos.hypot(line.sin);
        assert!(residual < 0.05 * amplitude, "residual {residual} of an amplitude {amplitude}");
        assert_eq!(narrow_line(&clean), None);
    }

    #[test]
    fn a_line_in_a_record_longer_than_the_search_is_fitted_on_all_of_it() {
        let x = irregular_sawtooth_of(3 * LINE_SEARCH_SAMPLES, true);
        let line = narrow_line(&x).expect("the mains line");
        let clean = irregular_sawtooth_of(3 * LINE_SEARCH_SAMPLES, false);
        let residual = without_line(&x, &line).iter().zip(&clean).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let amplitude = line.cos.hypot(line.sin);
        assert!(residual < 0.05 * amplitude, "residual {residual} of an amplitude {amplitude}, period {}", line.period);
    }

    #[test]
    fn a_periodic_signals_harmonics_and_a_strong_oscillation_are_not_lines() {
        // A sawtooth of period 50 samples: its harmonics are lines of a stronger fundamental.
        let saw: Vec<f64> = (0..20_000).map(|k| (k % 50) as f64 / 50.0).collect();
        assert_eq!(narrow_line(&saw), None);
        // A sine that is the whole signal holds all of its variance.
        let sine: Vec<f64> = (0..20_000).map(|k| (std::f64::consts::TAU * k as f64 / 37.7).sin()).collect();
        assert_eq!(narrow_line(&sine), None);
    }
}

#[cfg(test)]
mod turn_tests {
    use super::*;
    use std::f64::consts::PI;

    /// Rounding of the middle stage of three equal cycles: `stick` samples of loading, `slip`
    /// of falling, each a raised cosine (`rounded`) or a straight line.
    fn middle_stage_rounding(stick: usize, slip: usize, rounded: bool) -> f64 {
        let shape = |u: f64| if rounded { 0.5 * (1.0 - (PI * u).cos()) } else { u };
        let mut x = Vec::new();
        for _ in 0..3 {
            x.extend((0..stick).map(|k| shape(k as f64 / stick as f64)));
            x.extend((0..slip).map(|k| 1.0 - shape(k as f64 / slip as f64)));
        }
        x.push(0.0);
        let len = stick + slip;
        // Peaks at the end of each stick stage, troughs at the end of each slip.
        let ev = |c: usize| Event::new(c * len + stick, (c + 1) * len);
        let (prev, next) = (ev(0), ev(1));
        let fit = fit_stick(&x, prev.trough, next.peak).expect("a stage");
        rounded_turns(&x, &prev, &next, &fit)
    }

    #[test]
    fn raised_cosine_stages_have_rounded_turns_and_a_sawtooth_has_not() {
        // A straight ramp and a fast slip: about 0.1/0.8 of the 10-90 % time in each band.
        let straight = middle_stage_rounding(160, 8, false);
        assert!(straight < 0.2, "sawtooth {straight}");
        // Raised cosines (slip 40 % of the cycle): ≥ 0.205/0.59 in both turns.
        let rounded = middle_stage_rounding(120, 80, true);
        assert!(rounded > 0.45, "raised cosine {rounded}");
        // A saturating ramp is long at the top only: its bottom turn is short.
        let mut x: Vec<f64> = Vec::new();
        for _ in 0..3 {
            x.extend((0..160).map(|k| 1.0 - (-(k as f64) / 30.0).exp()));
            x.extend((0..8).map(|k| (1.0 - (-160.0f64 / 30.0).exp()) * (1.0 - k as f64 / 8.0)));
        }
        x.push(0.0);
        let (prev, next) = (Event::new(160, 168), Event::new(168 + 160, 336));
        let fit = fit_stick(&x, prev.trough, next.peak).expect("a stage");
        let saturating = rounded_turns(&x, &prev, &next, &fit);
        assert!(saturating < 0.2, "saturating {saturating}");
    }
}

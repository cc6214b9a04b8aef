//! Labelled synthetic signals written from the paper's definitions (not from the classifier), in
//! families like the signals the classifier meets (issue 11, item 7): calibration on one set of
//! seeds, accuracy on another, never mixed.
//!
//! - **V** regular in shape and time: a fixed-period sawtooth; a washboard with a shoulder (a
//!   rebound inside the fall) in every cycle, or a small one in some; a harmonic-rich fixed form;
//!   spring-driven stick-slip with a ringing after every slip at fixed waits; a sine; the
//!   washboard upside down (fast rise with a shoulder, slow fall: the grains' force on a cover).
//! - **IV** regular in shape, irregular in time: the sawtooth with log-normal waits (constant
//!   loading rate, so drops follow the waits), or spring-driven slips with ringing at varying waits.
//! - **I** regular in time, irregular in shape: a fixed period whose every cycle has a different
//!   random form, or pulses at a fixed period whose height and form vary.
//! - **II** irregular in time and shape: random waits *and* random forms, or strong red noise.
//! - **III** curved (saturating) loading and S-shaped slips at irregular times, finely or coarsely
//!   sampled.
//! - **steady**: a flat force with small noise and rare spikes (no stick-slip), or a ringdown (an
//!   oscillation whose envelope decays by 2–4 e-folds).
//! - A quarter of the V signals start with an irregular transient (10–40 % of the record), and are
//!   labelled by the stationary part that follows.
//!
//! Samples per cycle: 10–20 for the coarse periodic families (sine, sawtooth, harmonic form),
//! 25–60 for coarse III, 30–300 otherwise. Half of all signals get recording artefacts (impulsive
//! spikes, ADC quantisation, a linear drift, a weak mains line), each with probability ½.
//! - **one loading stage** (truth `undetermined`, not one of the six outcomes): a ramp with no
//!   slip, shorter than a cycle (its own test, not in the confusion table).
//! - **spike trains** ([`spike_train`], truth II: not smooth, so not region III): a diagnostic
//!   family, printed, not in the confusion table (classifier 2.2 calls most of them III).
//! - **short records** ([`short_record`]): V after an irregular start with 8–14 regular cycles,
//!   V with 8–12 cycles and no start, and III with 8–15 cycles; diagnostic families, printed,
//!   not in the confusion table.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slipmap_classify::{Region, ShearSignal};

use std::f64::consts::{PI, TAU};

/// Every truth the families have (the five regions and steady sliding).
pub const TRUTHS: [Region; 6] = Region::OUTCOMES;

/// A labelled signal and the name of its family.
pub struct Labelled {
    pub signal: ShearSignal,
    pub family: &'static str,
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
}

fn lognormal(rng: &mut ChaCha8Rng, s: f64) -> f64 {
    (s * gauss(rng) - 0.5 * s * s).exp()
}

/// One linear-loading cycle: `stick` samples rising by `rise`, then `slip` samples falling by
/// `fall`, from `start`; optionally a shoulder (the fall stops at `at` of the fall, rebounds by
/// `rebound` of it over `width` samples) and a damped ringing after the slip (`ring`: relative
/// amplitude, period in samples).
struct Cycle {
    stick: usize,
    slip: usize,
    rise: f64,
    fall: f64,
    shoulder: Option<(f64, f64, usize)>,
    ring: Option<(f64, f64)>,
}

fn push_cycle(v: &mut Vec<f64>, start: f64, c: &Cycle) -> f64 {
    let base = v.len();
    for k in 0..c.stick {
        v.push(start + c.rise * k as f64 / c.stick as f64);
    }
    let top = start + c.rise;
    match c.shoulder {
        Some((at, rebound, width)) => {
            let first = (c.slip / 2).max(1);
            for k in 0..first {
                v.push(top - c.fall * at * k as f64 / first as f64);
            }
            let low = top - c.fall * at;
            for k in 0..width {
                v.push(low + c.fall * rebound * k as f64 / width as f64);
            }
            let high = low + c.fall * rebound;
            let rest = (c.slip - first).max(1);
            for k in 0..rest {
                v.push(high - (high - (top - c.fall)) * k as f64 / rest as f64);
            }
        }
        None => {
            for k in 0..c.slip {
                v.push(top - c.fall * k as f64 / c.slip as f64);
            }
        }
    }
    let end = top - c.fall;
    if let Some((amp, period)) = c.ring {
        // The ringing rides on the next loading stage: added to the following samples later by
        // the caller through `ringing`; here it is applied to this cycle's first samples instead
        // (the ringing of the previous slip), so the record starts and ends cleanly.
        let n = (3.0 * period) as usize;
        for k in 0..n.min(c.stick) {
            let t = k as f64 / period;
            v[base + k] -= amp * c.fall * (-t).exp() * (TAU * t).cos() * (1.0 - k as f64 / n as f64);
        }
    }
    end
}

fn cycles_and_spc(rng: &mut ChaCha8Rng, coarse: bool) -> (usize, f64) {
    let cycles = rng.gen_range(20..60);
    let per = if coarse { rng.gen_range(10.0..20.0) } else { rng.gen_range(30.0..300.0) };
    (cycles, per)
}

/// One cycle of random wait and random form (region II's, and the irregular transients'): a
/// loading stage of random length, rise, bend and bumps, then a stair-like slip of random size,
/// from `level`; returns the level it ends at.
fn random_cycle(rng: &mut ChaCha8Rng, v: &mut Vec<f64>, amp: f64, per: f64, level: f64) -> f64 {
    let len = (per * lognormal(rng, 0.7)).max(12.0) as usize;
    let rise = amp * lognormal(rng, 0.6);
    let bend: f64 = rng.gen_range(-3.0..3.0);
    let bumps = rng.gen_range(0.0..0.4);
    let bf = rng.gen_range(2.0..7.0);
    let stick = (len as f64 * rng.gen_range(0.4..0.9)) as usize;
    let start = level;
    for k in 0..stick {
        let u = k as f64 / stick as f64;
        let shaped = if bend.abs() < 0.1 { u } else { ((bend * u).exp() - 1.0) / (bend.exp() - 1.0) };
        v.push(start + rise * (shaped + bumps * (bf * PI * u).sin()));
    }
    let top = start + rise;
    let fall = rise * rng.gen_range(0.5..1.5);
    let steps = rng.gen_range(1..4);
    let slip = len - stick;
    for k in 0..slip {
        let u = k as f64 / slip.max(1) as f64;
        let stair = ((u * steps as f64).floor() + ((u * steps as f64).fract() * 4.0).min(1.0)) / steps as f64;
        v.push(top - fall * stair);
    }
    (top - fall).clamp(-2.0 * amp, 2.0 * amp)
}

/// Generate one labelled signal.
pub fn generate(truth: Region, seed: u64) -> Labelled {
    generate_with(truth, seed, None)
}

/// A short record (diagnostic families, not in the confusion table, so the six outcomes' seeds
/// are unchanged): for V, 8–14 regular cycles after an irregular start of 10–40 % of the record
/// (fewer than 16 cycles in all for most: the start transient of a short simulation) or, with
/// `stationary`, 8–12 regular cycles and no start (a short record must not lose a false
/// transient); for III, 8–15 saturating cycles (an aperiodic short record must stay whole). Every
/// other draw as in [`generate`].
pub fn short_record(truth: Region, seed: u64, stationary: bool) -> Labelled {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5407_7ec0_4d5u64 ^ u64::from(stationary));
    let cycles = match (truth, stationary) {
        (Region::V, false) => rng.gen_range(8..15),
        (Region::V, true) => rng.gen_range(8..13),
        _ => rng.gen_range(8..16),
    };
    let mut l = generate_with(truth, seed.wrapping_add(0x1_0000), Some((cycles, !stationary)));
    l.family = match (truth, stationary) {
        (Region::V, false) => "V short, after an irregular start",
        (Region::V, true) => "V short, stationary",
        _ => "III short",
    };
    l
}

/// A very short record (classifier 2.13's short-record rule; a family of its own, not in the
/// confusion table): six or seven stationary cycles of V, IV or III, drawn as [`generate`] draws
/// them otherwise — five to seven main slips, or five to eight periods, where a judgement is made
/// only if the statistic lies beyond its threshold by its sampling error, undetermined otherwise.
pub fn very_short_record(truth: Region, seed: u64) -> Labelled {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0005_4a27_1e55);
    let cycles = rng.gen_range(6..8);
    let mut l = generate_with(truth, seed.wrapping_add(0x2_0000), Some((cycles, false)));
    l.family = match truth {
        Region::V => "V very short (6-7 cycles)",
        Region::IV => "IV very short (6-7 cycles)",
        _ => "III very short (6-7 cycles)",
    };
    l
}

/// [`generate`], with the number of cycles forced, and for V the irregular start forced on or
/// off, when `short` = (cycles, irregular start) is given.
fn generate_with(truth: Region, seed: u64, short: Option<(usize, bool)>) -> Labelled {
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (truth as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03));
    let amp = 10f64.powf(rng.gen_range(-3.0..3.0));
    let time_unit = 10f64.powf(rng.gen_range(-3.0..2.0));
    let noise = amp * rng.gen_range(0.003..0.02);
    let mut v: Vec<f64> = Vec::new();
    let mut family;
    // The mean force: stick-slip rides on a friction level of one to five amplitudes.
    let mut offset = amp * rng.gen_range(1.0..5.0);
    let per;
    // What a drift artefact is measured against: the stick-slip's amplitude, or for steady
    // sliding its fluctuation (a drift of the mean force itself by tens of per cent is a ramp, one
    // loading stage, not steady sliding: issue 11, defect a).
    let mut drift_scale = amp;
    match truth {
        Region::V => {
            let kind = rng.gen_range(0..6);
            let coarse = matches!(kind, 0 | 2 | 4) && rng.gen_bool(0.3);
            let (cycles, p) = cycles_and_spc(&mut rng, coarse);
            let cycles = short.map_or(cycles, |s| s.0);
            per = p;
            let len = |rng: &mut ChaCha8Rng| (per * (1.0 + 0.005 * gauss(rng))).round().max(10.0) as usize;
            match kind {
                0 | 1 | 3 => {
                    family = ["V sawtooth", "V washboard with shoulders", "", "V spring with ringing"][kind];
                    let stick_frac = rng.gen_range(0.75..0.92);
                    let every = rng.gen_bool(0.5);
                    let (at, rebound) = (rng.gen_range(0.3..0.6), rng.gen_range(0.1..0.25));
                    let ring = (rng.gen_range(0.1..0.3), rng.gen_range(0.03..0.06) * per);
                    for _ in 0..cycles {
                        let l = len(&mut rng);
                        let stick = (l as f64 * stick_frac) as usize;
                        let slip = (l - stick).max(2);
                        let shoulder = (kind == 1 && (every || rng.gen_bool(0.5)))
                            .then(|| if every { (at, rebound, (0.04 * per) as usize + 1) } else { (at, 0.3 * rebound, (0.02 * per) as usize + 1) });
                        let c = Cycle { stick, slip, rise: amp, fall: amp, shoulder, ring: (kind == 3 && ring.1 >= 4.0).then_some(ring) };
                        push_cycle(&mut v, 0.0, &c);
                    }
                }
                2 => {
                    family = "V harmonic-rich form";
                    let h = ((per / 4.0) as usize).clamp(2, 6);
                    let a: Vec<(f64, f64)> = (1..=h).map(|k| (rng.gen_range(0.2..1.0) / k as f64, rng.gen_range(0.0..TAU))).collect();
                    for _ in 0..cycles {
                        let l = len(&mut rng);
                        for k in 0..l {
                            let u = k as f64 / l as f64;
                            v.push(amp * a.iter().enumerate().map(|(j, (c, ph))| c * (TAU * (j + 1) as f64 * u + ph).sin()).sum::<f64>());
                        }
                    }
                }
                5 => {
                    // The grains' force on a cover riding a washboard: the slip is a fast rise, the
                    // loading a slow fall (the spring-force cycle upside down), with a shoulder in
                    // the rise in every cycle or in some, and half of the time a ringing after it.
                    family = "V washboard, fast rise and slow fall";
                    let stick_frac = rng.gen_range(0.75..0.92);
                    let every = rng.gen_bool(0.5);
                    let (at, rebound) = (rng.gen_range(0.3..0.6), rng.gen_range(0.1..0.25));
                    let ring = (rng.gen_range(0.1..0.3), rng.gen_range(0.03..0.06) * per);
                    let ringing = rng.gen_bool(0.5) && ring.1 >= 4.0;
                    let mut cycle = Vec::new();
                    for _ in 0..cycles {
                        let l = len(&mut rng);
                        let stick = (l as f64 * stick_frac) as usize;
                        let slip = (l - stick).max(2);
                        let shoulder = (every || rng.gen_bool(0.5)).then(|| if every { (at, rebound, (0.04 * per) as usize + 1) } else { (at, 0.3 * rebound, (0.02 * per) as usize + 1) });
                        cycle.clear();
                        push_cycle(&mut cycle, 0.0, &Cycle { stick, slip, rise: amp, fall: amp, shoulder, ring: ringing.then_some(ring) });
                        v.extend(cycle.iter().map(|y| -y));
                    }
                }
                _ => {
                    family = "V sine";
                    for _ in 0..cycles {
                        let l = len(&mut rng);
                        for k in 0..l {
                            v.push(amp * 0.5 * (1.0 - (TAU * k as f64 / l as f64).cos()));
                        }
                    }
                }
            }
            if short.map_or(rng.gen_bool(0.25), |s| s.1) {
                // An irregular start of 10–40 % of the record (random waits and forms at 0.4–0.8 of
                // the amplitude, so its envelope is comparable with the regular part's: a start
                // several times larger that dies away is a ringdown), labelled by the stationary
                // part that follows it.
                family = "V after an irregular start";
                let frac = rng.gen_range(0.1..0.4);
                let target = (v.len() as f64 * frac / (1.0 - frac)) as usize;
                let a = amp * rng.gen_range(0.4..0.8);
                let mut level = amp * rng.gen_range(0.0..0.5);
                let mut start = Vec::new();
                while start.len() < target {
                    level = random_cycle(&mut rng, &mut start, a, per, level);
                }
                start.truncate(target);
                start.append(&mut v);
                v = start;
            }
        }
        Region::IV => {
            let spring = rng.gen_bool(0.5);
            family = if spring { "IV spring with ringing, varying waits" } else { "IV sawtooth, log-normal waits" };
            let (cycles, p) = cycles_and_spc(&mut rng, false);
            let cycles = short.map_or(cycles, |s| s.0);
            per = p.max(40.0);
            let stick_frac = rng.gen_range(0.75..0.92);
            let spread = rng.gen_range(0.45..0.8);
            let ring = (rng.gen_range(0.1..0.3), rng.gen_range(0.03..0.06) * per);
            let slip = ((per * (1.0 - stick_frac)) as usize).max(3);
            for _ in 0..cycles {
                let f = lognormal(&mut rng, spread);
                let stick = ((per * stick_frac * f) as usize).max(8);
                let c = Cycle { stick, slip, rise: amp * f, fall: amp * f, shoulder: None, ring: (spring && ring.1 >= 4.0).then_some(ring) };
                push_cycle(&mut v, 0.0, &c);
            }
        }
        Region::I => {
            let pulses = rng.gen_bool(0.5);
            let (cycles, p) = cycles_and_spc(&mut rng, false);
            per = p;
            let len = per as usize;
            if pulses {
                family = "I pulses of varying height and form";
                let hs = rng.gen_range(0.3..0.5);
                for _ in 0..cycles {
                    let a = amp * lognormal(&mut rng, hs);
                    let width = rng.gen_range(0.1..0.3);
                    let skew = rng.gen_range(0.2..0.8);
                    let centre = 0.5 + rng.gen_range(-0.05..0.05);
                    for k in 0..len {
                        let u = k as f64 / len as f64 - centre;
                        let w = if u < 0.0 { width * skew } else { width * (1.0 - skew) };
                        v.push(a * (-(u / w).powi(2)).exp());
                    }
                }
            } else {
                family = "I fixed period, random forms";
                for _ in 0..cycles {
                    let a = amp * (1.0 + 0.35 * gauss(&mut rng)).max(0.3);
                    let h2 = rng.gen_range(-0.6..0.6);
                    let h3 = rng.gen_range(-0.5..0.5);
                    let ph2 = rng.gen_range(0.0..TAU);
                    let ph3 = rng.gen_range(0.0..TAU);
                    let wiggle = rng.gen_range(0.05..0.25);
                    let wf = rng.gen_range(4.0..9.0);
                    for k in 0..len {
                        let w = TAU * k as f64 / len as f64;
                        v.push(a * 0.5 * (-w.cos() + h2 * (2.0 * w + ph2).sin() + h3 * (3.0 * w + ph3).sin() + wiggle * (wf * w).sin()));
                    }
                }
            }
        }
        Region::II => {
            let (cycles, p) = cycles_and_spc(&mut rng, false);
            per = p;
            if rng.gen_bool(0.3) {
                family = "II red noise";
                let rho: f64 = rng.gen_range(0.95..0.995);
                let mut y = 0.0;
                for _ in 0..(cycles as f64 * per) as usize {
                    y = rho * y + amp * 0.2 * gauss(&mut rng);
                    v.push(y);
                }
            } else {
                family = "II random waits and forms";
                let mut level: f64 = 0.0;
                for _ in 0..cycles {
                    level = random_cycle(&mut rng, &mut v, amp, per, level);
                }
            }
        }
        Region::III => {
            let coarse = rng.gen_bool(0.3);
            family = if coarse { "III saturating stages, coarse" } else { "III saturating stages" };
            let cycles = rng.gen_range(20..60);
            let cycles = short.map_or(cycles, |s| s.0);
            per = if coarse { rng.gen_range(25.0..60.0) } else { rng.gen_range(60.0..300.0) };
            let spread = rng.gen_range(0.45..0.8);
            for _ in 0..cycles {
                let f = lognormal(&mut rng, spread);
                let len = (per * f).max(16.0) as usize;
                let tau = rng.gen_range(0.15..0.35);
                let top = amp * (1.0 - (-f / tau).exp()).max(0.2);
                let slip = (len as f64 * rng.gen_range(0.2..0.35)) as usize;
                let stick = len - slip;
                let norm = 1.0 - (-1.0 / tau).exp();
                for k in 0..stick {
                    let u = k as f64 / stick as f64;
                    v.push(top * (1.0 - (-u / tau).exp()) / norm);
                }
                for k in 0..slip {
                    let u = k as f64 / slip as f64;
                    v.push(top * (1.0 - u * u * (3.0 - 2.0 * u)));
                }
            }
        }
        Region::Steady if rng.gen_bool(0.4) => {
            // A ringdown: an oscillation (a sine with a second harmonic) whose envelope decays by
            // 2–4 e-folds over the record towards a small residual (0–5 %), on a mean force of
            // 0.5–3 amplitudes: no stick-slip.
            family = "steady: ringdown";
            per = rng.gen_range(30.0..300.0);
            let n = (rng.gen_range(15.0..40.0) * per) as usize;
            let decay = rng.gen_range(2.0..4.0);
            let residual = rng.gen_range(0.0..0.05);
            let (h2, ph2) = (rng.gen_range(0.0..0.3), rng.gen_range(0.0..TAU));
            offset = amp * rng.gen_range(0.5..3.0);
            for k in 0..n {
                let (t, ph) = (k as f64 / n as f64, TAU * k as f64 / per);
                v.push(amp * ((-decay * t).exp() + residual) * (ph.sin() + h2 * (2.0 * ph + ph2).sin()));
            }
        }
        Region::Steady => {
            family = "steady sliding with rare spikes";
            per = rng.gen_range(30.0..300.0);
            let n = (rng.gen_range(20.0..60.0) * per) as usize;
            // Fluctuations of 0.5–5 % of the mean force, white or slightly correlated.
            offset = amp;
            let sd = amp * rng.gen_range(0.005..0.05);
            drift_scale = 3.3 * sd;
            let rho: f64 = if rng.gen_bool(0.5) { rng.gen_range(0.0..0.8) } else { 0.0 };
            let mut y = 0.0;
            for _ in 0..n {
                y = rho * y + (1.0 - rho * rho).sqrt() * sd * gauss(&mut rng);
                v.push(y);
            }
        }
        Region::Undetermined => {
            // One loading stage, shorter than a cycle (a spring still loading, no slip yet): a
            // rise of one amplitude over the record from a level of 0–1 amplitudes, straight or
            // with a rounded start (the cover starting to move), half of the time with a small
            // decaying wiggle at the start (the spring's own oscillation dying out). Undetermined
            // by the definitions: no cycle to judge, the record must be longer.
            family = "undetermined: one loading stage";
            per = rng.gen_range(30.0..300.0);
            let n = (per * rng.gen_range(5.0..60.0)) as usize;
            offset = amp * rng.gen_range(0.0..1.0);
            // No drift artefact: on a ramp it only changes the slope (or cancels it).
            drift_scale = 0.0;
            let tau: f64 = if rng.gen_bool(0.5) { rng.gen_range(0.02..0.3) } else { 0.0 };
            let rounded = |u: f64| if tau > 0.0 { u - tau * (1.0 - (-u / tau).exp()) } else { u };
            let norm = rounded(1.0);
            let wiggle = if rng.gen_bool(0.5) { rng.gen_range(0.005..0.05) } else { 0.0 };
            let (decay, cycles) = (rng.gen_range(0.03..0.2), rng.gen_range(5.0..40.0));
            for k in 0..n {
                let u = k as f64 / n as f64;
                v.push(amp * (rounded(u) / norm + wiggle * (-u / decay).exp() * (TAU * cycles * u).sin()));
            }
        }
    }
    let n = v.len();
    for y in &mut v {
        *y += offset + noise * gauss(&mut rng);
    }
    // The signal's own spread, before artefacts (a mains line is scaled to it).
    let mean = v.iter().sum::<f64>() / n as f64;
    let sd = (v.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    // Steady sliding always has its rare spikes; the others get artefacts half of the time.
    let artefacts = rng.gen_bool(0.5);
    let spikes = truth == Region::Steady || artefacts && rng.gen_bool(0.5);
    if spikes {
        for y in &mut v {
            if rng.gen_bool(0.002) {
                *y += amp * rng.gen_range(-0.5..0.5);
            }
        }
    }
    if artefacts && rng.gen_bool(0.5) {
        // Linear drift of 0.2–1 amplitude (for steady sliding, of the fluctuation's p5–p95 spread)
        // over the record.
        let d = drift_scale * rng.gen_range(0.2..1.0) * if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
        for (k, y) in v.iter_mut().enumerate() {
            *y += d * k as f64 / n as f64;
        }
    }
    if artefacts && rng.gen_bool(0.5) {
        // A weak mains line (1–2 % of the variance) at a frequency unrelated to the cycle.
        let a = sd * rng.gen_range(0.14..0.2);
        let f = rng.gen_range(2.5..4.5) / per.min(40.0);
        let ph = rng.gen_range(0.0..TAU);
        for (k, y) in v.iter_mut().enumerate() {
            *y += a * (TAU * f * k as f64 + ph).sin();
        }
    }
    if artefacts && rng.gen_bool(0.5) {
        // ADC quantisation: a step of 1/40–1/10 of the amplitude (of the fluctuation, for steady).
        let scale = if truth == Region::Steady { 0.2 * amp * 0.05 } else { amp };
        let q = scale * rng.gen_range(0.025..0.1);
        for y in &mut v {
            *y = (*y / q).round() * q;
        }
    }
    Labelled { signal: ShearSignal { t0: rng.gen_range(-10.0..10.0) * time_unit, dt: time_unit / per, values: v }, family }
}

/// A train of contact spikes (the grains' force on a cover at high rates: K_c = 10, 50 d/s in
/// figure 1): each spike rises in 1–3 samples and decays exponentially over a few samples, at
/// log-normal waits, with log-normal heights, on a noisy floor. Not smooth, so not the paper's
/// region III whatever its decays look like; irregular in time and shape: II by the definitions.
/// Its own family (not in the confusion table, so the six outcomes' seeds are unchanged).
pub fn spike_train(seed: u64) -> Labelled {
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ 0x5b1e_7a11);
    let amp = 10f64.powf(rng.gen_range(-3.0..3.0));
    let time_unit = 10f64.powf(rng.gen_range(-3.0..2.0));
    let spikes = rng.gen_range(100..400);
    let wait = rng.gen_range(8.0..30.0);
    let spread = rng.gen_range(0.3..0.8);
    let tau = rng.gen_range(2.0..8.0);
    let noise = amp * rng.gen_range(0.01..0.03);
    // Spike onsets and heights first, then each sample sums what the spikes before it left.
    let (mut onsets, mut t) = (Vec::new(), 0usize);
    for _ in 0..spikes {
        onsets.push((t, amp * lognormal(&mut rng, 0.5), rng.gen_range(1..=3usize)));
        t += ((wait * lognormal(&mut rng, spread)) as usize).max(4);
    }
    let reach = (12.0 * tau) as usize;
    let mut v = vec![0.0; t];
    for &(start, h, rise) in &onsets {
        for (j, y) in v.iter_mut().skip(start).take(reach).enumerate() {
            *y += if j < rise { h * (j + 1) as f64 / rise as f64 } else { h * (-((j - rise + 1) as f64) / tau).exp() };
        }
    }
    for y in &mut v {
        *y += noise * gauss(&mut rng);
    }
    Labelled { signal: ShearSignal { t0: 0.0, dt: time_unit / wait, values: v }, family: "II spike train" }
}

/// Noise, a mean force and, half of the time, the recording artefacts of [`generate`] (spikes,
/// quantisation, a weak mains line; no drift) on a diagnostic family's clean signal `v` of
/// amplitude `amp`, cycle `per` samples.
fn finish(rng: &mut ChaCha8Rng, mut v: Vec<f64>, amp: f64, per: f64) -> Vec<f64> {
    let noise = amp * rng.gen_range(0.003..0.02);
    let offset = amp * rng.gen_range(1.0..5.0);
    for y in &mut v {
        *y += offset + noise * gauss(rng);
    }
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let sd = (v.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    let artefacts = rng.gen_bool(0.5);
    if artefacts && rng.gen_bool(0.5) {
        for y in &mut v {
            if rng.gen_bool(0.002) {
                *y += amp * rng.gen_range(-0.5..0.5);
            }
        }
    }
    if artefacts && rng.gen_bool(0.5) {
        let (a, f, ph) = (sd * rng.gen_range(0.14..0.2), rng.gen_range(2.5..4.5) / per.min(40.0), rng.gen_range(0.0..TAU));
        for (k, y) in v.iter_mut().enumerate() {
            *y += a * (TAU * f * k as f64 + ph).sin();
        }
    }
    if artefacts && rng.gen_bool(0.5) {
        let q = amp * rng.gen_range(0.025..0.1);
        for y in &mut v {
            *y = (*y / q).round() * q;
        }
    }
    v
}

/// One stick-slip cycle and no more (truth `undetermined`: one cycle, the record must be
/// longer): a spring loading over 40–75 % of the record, one slip, and the ringdown after it (a
/// damped oscillation of 0.2–0.8 of the drop, period 10–60 samples, decaying over 2–8 of its
/// periods) while the spring reloads at the same rate. What a short figure cell at a low rate
/// holds (figure 2, K_c = 1, 1 d/s: IV at 0.85 with classifier 2.3). Diagnostic family.
pub fn one_cycle(seed: u64) -> Labelled {
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x7A3B_5C1D_9E2F_4061) ^ 0x0e_c7c1e);
    let amp = 10f64.powf(rng.gen_range(-3.0..3.0));
    let time_unit = 10f64.powf(rng.gen_range(-3.0..2.0));
    let n = rng.gen_range(800..6000);
    let ramp = (n as f64 * rng.gen_range(0.4..0.75)) as usize;
    let slip = rng.gen_range(2..12usize);
    let (ring, ring_per, decay) = (rng.gen_range(0.2..0.8), rng.gen_range(10.0..60.0), rng.gen_range(2.0..8.0));
    let rate = amp / ramp as f64;
    let mut v = Vec::with_capacity(n);
    for k in 0..ramp {
        v.push(rate * k as f64);
    }
    for k in 0..slip {
        v.push(amp * (1.0 - (k + 1) as f64 / slip as f64));
    }
    for k in 0..n.saturating_sub(ramp + slip) {
        let t = k as f64 / ring_per;
        v.push(rate * k as f64 - ring * amp * (-t / decay).exp() * (TAU * t).cos());
    }
    let v = finish(&mut rng, v, amp, ramp as f64);
    Labelled { signal: ShearSignal { t0: 0.0, dt: time_unit / n as f64, values: v }, family: "undetermined: one cycle and its ringdown" }
}

/// A fast oscillation whose amplitude varies slowly (truth V: a fixed period and a fixed form;
/// the amplitude alone changes): a sine or a form of 2–3 harmonics at 10–40 samples per period,
/// its envelope 1 + m·s(t) with depth m = 0.3–0.8 and s a smooth random wave of 4–12 periods, a
/// phase that wanders by a few per cent of a period over the record. What the grains' force of a
/// cover in inertial oscillation looks like (classifier 2.3 gave such a record IV at 1.00 while
/// its autocorrelation period and its main-slip period disagreed). Diagnostic family.
pub fn modulated_oscillation(seed: u64) -> Labelled {
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x3C6E_F372_FE94_F82B) ^ 0x0a_3d_0a11);
    let amp = 10f64.powf(rng.gen_range(-3.0..3.0));
    let time_unit = 10f64.powf(rng.gen_range(-3.0..2.0));
    let per = rng.gen_range(10.0..40.0);
    let n = (per * rng.gen_range(20.0..80.0)) as usize;
    let h = rng.gen_range(1..=3usize);
    let a: Vec<(f64, f64)> = (1..=h).map(|k| (if k == 1 { 1.0 } else { rng.gen_range(0.1..0.5) / k as f64 }, rng.gen_range(0.0..TAU))).collect();
    let depth = rng.gen_range(0.3..0.8);
    // The envelope: a smooth random wave (three slow components, 4–12 periods long).
    let env: Vec<(f64, f64)> = (0..3).map(|_| (rng.gen_range(4.0..12.0) * per, rng.gen_range(0.0..TAU))).collect();
    let wander = rng.gen_range(0.0..0.05) * TAU / (n as f64).sqrt();
    let (mut phase, mut v) = (0.0, Vec::with_capacity(n));
    for k in 0..n {
        phase += TAU / per + wander * gauss(&mut rng);
        let s = env.iter().map(|(p, ph)| (TAU * k as f64 / p + ph).sin()).sum::<f64>() / 3f64.sqrt();
        let e = (1.0 + depth * s.clamp(-1.0, 1.0)).max(0.05);
        v.push(amp * e * a.iter().enumerate().map(|(j, (c, ph))| c * ((j + 1) as f64 * phase + ph).sin()).sum::<f64>());
    }
    let v = finish(&mut rng, v, amp, per);
    Labelled { signal: ShearSignal { t0: 0.0, dt: time_unit / per, values: v }, family: "V fast oscillation, slowly varying amplitude" }
}

/// Smooth, rounded stick-slip at irregular waits (truth III: "smooth but irregular in time … the
/// stick and the slip stages are curved"): each cycle rises as a raised cosine from its trough to
/// its peak and falls as one (the slip 30–50 % of the cycle), at log-normal waits (spread
/// 0.15–0.5, so some records are nearly periodic), the drop following the wait as a spring's
/// does; 20–60 cycles of 30–300 samples. What the gallery's spring forces at K_c = 1–10,
/// 2–20 d/s look like (g19, g27, g39, g43: III by eye; classifier 2.6 says I, IV or V). A
/// diagnostic family (classifier 2.7): its stick stage between the 10 % and 90 % levels of its
/// rise is nearly a line (a half cosine departs from its line by 2.5 % of the rise there, against
/// the curvature test's 8 %), so the curvature the eye sees is in the rounded turns the fit
/// leaves out.
pub fn rounded_oscillation(seed: u64) -> Labelled {
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x51A7_E3C9_0B1D_2F47) ^ 0x0c_0ffe_e111);
    let amp = 10f64.powf(rng.gen_range(-3.0..3.0));
    let time_unit = 10f64.powf(rng.gen_range(-3.0..2.0));
    let per = rng.gen_range(30.0..300.0);
    let cycles = rng.gen_range(20..60);
    let spread = rng.gen_range(0.15..0.5);
    let slip_frac = rng.gen_range(0.3..0.5);
    let mut v = Vec::new();
    for _ in 0..cycles {
        let f = lognormal(&mut rng, spread);
        let len = ((per * f) as usize).max(12);
        let slip = ((len as f64 * slip_frac) as usize).max(4);
        let stick = len - slip;
        let a = amp * f.sqrt();
        for k in 0..stick {
            v.push(a * 0.5 * (1.0 - (PI * k as f64 / stick as f64).cos()));
        }
        for k in 0..slip {
            v.push(a * 0.5 * (1.0 + (PI * k as f64 / slip as f64).cos()));
        }
    }
    let v = finish(&mut rng, v, amp, per);
    Labelled { signal: ShearSignal { t0: 0.0, dt: time_unit / per, values: v }, family: "III rounded oscillation, irregular waits" }
}

/// Spring-driven stick-slip with a slow **rebound** after every slip (classifier 2.12; issue 11
/// item 2; truth V at fixed waits, IV at log-normal waits): what the spring force of the figures'
/// cells looks like at K_c = 10, 0.5 d/s (figure 1, seed 3: the cover's swing after each slip, V
/// by eye, counted by classifier 2.11 as a main slip — 9 main slips for 5 cycles, III). Each cycle:
/// a straight loading stage, a rounded slip (a half cosine over 8–20 % of the cycle) falling by the
/// force accumulated to a fixed low level, then the rebound — a half cosine rising by 30–50 % of
/// that drop over 7–15 % of the cycle (at least 4 samples) — and its settling, a fall by 25–45 %
/// of the rebound over half that time (so that the settling, 8–22 % of the drop, is mostly above
/// the main-slip size rule; the simulated cell's, read off its plot: rebound about 40 %, settling
/// about 11 % of the drop, over about 11 % of the cycle), from where the next stage loads. The rebound is half a
/// swing of the cover, slow against the slip, and rises by more than half the loading stage's
/// rise: unlike the "spring with ringing" families (a fast, decaying oscillation that falls back
/// below the stage's 10 % level), it stays above where the next loading starts. 20–60 cycles of
/// 60–300 samples; noise and, half of the time, the artefacts of [`finish`]. Its own family:
/// calibration seeds 0–59 set the rebound rule, evaluation seeds 1000–1099 score it; the six
/// outcomes' seeds are unchanged.
pub fn spring_rebound(seed: u64, regular: bool) -> Labelled {
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x6A09_E667_F3BC_C909) ^ 0x0e_b0_a4d ^ u64::from(regular));
    let amp = 10f64.powf(rng.gen_range(-3.0..3.0));
    let time_unit = 10f64.powf(rng.gen_range(-3.0..2.0));
    let per = rng.gen_range(60.0..300.0);
    let cycles = rng.gen_range(20..60);
    let slip_frac = rng.gen_range(0.08..0.2);
    let stick_frac = rng.gen_range(0.65..0.8);
    let (rebound, settle) = (rng.gen_range(0.3..0.5), rng.gen_range(0.25..0.45));
    let width = ((per * rng.gen_range(0.07..0.15)) as usize).max(4);
    // Waits log-normal of spread 0.35–0.6, so that the intervals' CV (≥ 0.36) is well above the
    // time test's 0.2 (the IV family's 0.45–0.8 makes the largest drops so
    // much larger than the typical one that the main-slip size rule alone removes the rebounds).
    let spread = rng.gen_range(0.35..0.6);
    let half_cos = |u: f64| 0.5 * (1.0 - (PI * u).cos());
    let (mut v, mut level) = (Vec::new(), 0.0);
    for _ in 0..cycles {
        // The wait; at a constant loading rate the rise follows it.
        let f = if regular { 1.0 + 0.005 * gauss(&mut rng) } else { lognormal(&mut rng, spread) };
        let stick = ((per * stick_frac * f) as usize).max(8);
        let rise = amp * f;
        for k in 0..stick {
            v.push(level + rise * k as f64 / stick as f64);
        }
        let top = level + rise;
        // The slip to the low level 0, rounded at both ends.
        let slip = ((per * slip_frac) as usize).max(3);
        for k in 0..slip {
            v.push(top * (1.0 - half_cos(k as f64 / slip as f64)));
        }
        // The rebound and its settling.
        let up = rebound * top;
        for k in 0..width {
            v.push(up * half_cos(k as f64 / width as f64));
        }
        let back = settle * up;
        let down = (width / 2).max(2);
        for k in 0..down {
            v.push(up - back * half_cos(k as f64 / down as f64));
        }
        level = up - back;
    }
    let v = finish(&mut rng, v, amp, per);
    let family = if regular { "V spring with a rebound after each slip, fixed waits" } else { "IV spring with a rebound after each slip, varying waits" };
    Labelled { signal: ShearSignal { t0: 0.0, dt: time_unit / per, values: v }, family }
}

//! Labelled synthetic signals, one family per region, written from the paper's definitions (not
//! from the classifier): calibration on one set of seeds, accuracy on another.
//!
//! - V   regular in shape and time: a sawtooth (linear loading, quick slip) or a smooth oscillation
//!   with a fixed period and a fixed form.
//! - IV  regular in shape, irregular in time: the same sawtooth with log-normal waiting times
//!   (constant loading rate, so drop sizes follow the waiting times).
//! - I   regular in time, noisy in shape: a fixed period whose every cycle has a different,
//!   random form (random harmonics, random slip position, amplitude scatter).
//! - II  irregular in time and shape: random waiting times *and* random forms, or red noise.
//! - III curved (saturating) loading and S-shaped slips, irregular in time.
//!
//! Every instance varies the number of cycles, samples per cycle, noise, impulsive spikes, offset,
//! force units and time units.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slipmap_classify::{classify, Region, ShearSignal, Thresholds};

pub fn generate(region: Region, seed: u64) -> ShearSignal {
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ region as u64);
    let cycles = rng.gen_range(20..60);
    let per = rng.gen_range(60.0..300.0); // samples per mean cycle
    let amp = 10f64.powf(rng.gen_range(-3.0..3.0));
    let offset = rng.gen_range(-5.0..5.0) * amp;
    let time_unit = 10f64.powf(rng.gen_range(-3.0..2.0));
    let noise = amp * rng.gen_range(0.003..0.02);
    let spikes = rng.gen_bool(0.3);
    let mut v: Vec<f64> = Vec::new();
    let lognormal = |rng: &mut ChaCha8Rng, s: f64| (s * gauss(rng) - 0.5 * s * s).exp();
    match region {
        Region::V | Region::IV => {
            let smooth = region == Region::V && rng.gen_bool(0.3);
            let stick_frac = rng.gen_range(0.75..0.95);
            for _ in 0..cycles {
                let spread = rng.gen_range(0.45..0.8);
                let f = if region == Region::IV { lognormal(&mut rng, spread) } else { 1.0 + 0.01 * gauss(&mut rng) };
                let len = (per * f).max(12.0) as usize;
                if smooth {
                    // A fixed-form smooth oscillation (an inertial regime): regular in both.
                    for k in 0..len {
                        v.push(amp * 0.5 * (1.0 - (2.0 * std::f64::consts::PI * k as f64 / len as f64).cos()));
                    }
                    continue;
                }
                // Loading at a constant rate: the drop follows the waiting time (IV).
                let top = amp * f;
                let stick = ((len as f64) * stick_frac) as usize;
                let slip = per as usize - ((per * stick_frac) as usize);
                let slip = slip.max(3);
                for k in 0..stick {
                    v.push(top * k as f64 / stick as f64);
                }
                for k in 0..slip {
                    v.push(top * (1.0 - k as f64 / slip as f64));
                }
            }
        }
        Region::I => {
            for _ in 0..cycles {
                let len = per as usize;
                let a = amp * (1.0 + 0.35 * gauss(&mut rng)).max(0.3);
                let h2 = rng.gen_range(-0.6..0.6);
                let h3 = rng.gen_range(-0.5..0.5);
                let ph2 = rng.gen_range(0.0..std::f64::consts::TAU);
                let ph3 = rng.gen_range(0.0..std::f64::consts::TAU);
                let wiggle = rng.gen_range(0.05..0.25);
                let wf = rng.gen_range(4.0..9.0);
                for k in 0..len {
                    let u = k as f64 / len as f64;
                    let w = 2.0 * std::f64::consts::PI * u;
                    let y = -w.cos() + h2 * (2.0 * w + ph2).sin() + h3 * (3.0 * w + ph3).sin() + wiggle * (wf * w).sin();
                    v.push(a * 0.5 * y);
                }
            }
        }
        Region::II => {
            if rng.gen_bool(0.3) {
                // Red noise: steady sliding with fluctuations, no characteristic time.
                let rho: f64 = rng.gen_range(0.95..0.995);
                let mut y = 0.0;
                for _ in 0..(cycles as f64 * per) as usize {
                    y = rho * y + amp * 0.2 * gauss(&mut rng);
                    v.push(y);
                }
            } else {
                let mut level: f64 = 0.0;
                for _ in 0..cycles {
                    let len = (per * lognormal(&mut rng, 0.7)).max(12.0) as usize;
                    // Random form: random curvature, random number of slip steps, random rise.
                    let rise = amp * lognormal(&mut rng, 0.6);
                    let bend: f64 = rng.gen_range(-3.0..3.0);
                    let bumps = rng.gen_range(0.0..0.4);
                    let bf = rng.gen_range(2.0..7.0);
                    let stick = (len as f64 * rng.gen_range(0.4..0.9)) as usize;
                    let start = level;
                    for k in 0..stick {
                        let u = k as f64 / stick as f64;
                        let shaped = if bend.abs() < 0.1 { u } else { ((bend * u).exp() - 1.0) / (bend.exp() - 1.0) };
                        v.push(start + rise * (shaped + bumps * (bf * std::f64::consts::PI * u).sin()));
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
                    level = (top - fall).clamp(-2.0 * amp, 2.0 * amp);
                }
            }
        }
        Region::III => {
            for _ in 0..cycles {
                let spread = rng.gen_range(0.45..0.8);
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
        Region::Undetermined => unreachable!(),
    }
    for y in &mut v {
        *y += offset + noise * gauss(&mut rng);
        if spikes && rng.gen_bool(0.002) {
            *y += amp * rng.gen_range(-0.5..0.5);
        }
    }
    ShearSignal { t0: rng.gen_range(-10.0..10.0) * time_unit, dt: time_unit / per, values: v }
}

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// Confusion matrix rows = truth (I..V), columns = I..V, undetermined.
fn confusion(seeds: std::ops::Range<u64>, th: &Thresholds) -> [[usize; 6]; 5] {
    let mut m = [[0usize; 6]; 5];
    for (r, &region) in Region::ALL.iter().enumerate() {
        for seed in seeds.clone() {
            let got = classify(&generate(region, seed), th).region;
            let c = Region::ALL.iter().position(|&x| x == got).unwrap_or(5);
            m[r][c] += 1;
        }
    }
    m
}

fn accuracy(m: &[[usize; 6]; 5]) -> f64 {
    let right: usize = (0..5).map(|i| m[i][i]).sum();
    let all: usize = m.iter().flatten().sum();
    right as f64 / all as f64
}

fn print(m: &[[usize; 6]; 5], title: &str) {
    println!("{title}: accuracy {:.1} %", 100.0 * accuracy(m));
    println!("| truth \\ label | I | II | III | IV | V | undetermined |");
    println!("|---|---|---|---|---|---|---|");
    for (i, r) in Region::ALL.iter().enumerate() {
        println!("| {r} | {} |", m[i].iter().map(|v| v.to_string()).collect::<Vec<_>>().join(" | "));
    }
}

/// Calibration seeds and evaluation seeds never overlap.
const CALIBRATION: std::ops::Range<u64> = 0..60;
const EVALUATION: std::ops::Range<u64> = 1000..1100;

#[test]
fn evaluation_accuracy_is_at_least_95_percent() {
    let m = confusion(EVALUATION, &Thresholds::default());
    print(&m, "evaluation set (seeds 1000-1099)");
    assert!(accuracy(&m) >= 0.95, "accuracy {:.3}", accuracy(&m));
}

/// Re-runs the calibration: a coordinate search over each threshold on the calibration seeds,
/// printing the accuracy of each candidate. The defaults in `Thresholds::default()` must be
/// within the best-scoring candidates (so they came from this data, not from the evaluation set).
#[test]
#[ignore = "slow (minutes); run with --ignored --nocapture to recalibrate"]
fn calibrate_thresholds() {
    let base = Thresholds::default();
    let score = |th: &Thresholds| accuracy(&confusion(CALIBRATION, th));
    println!("defaults on the calibration set: {:.3}", score(&base));
    let grid: Vec<(&str, Vec<f64>)> = vec![
        ("event_noise_factor", vec![4.0, 6.0, 8.0, 12.0, 16.0]),
        ("interval_cv", vec![0.1, 0.15, 0.2, 0.25, 0.3]),
        ("spectral_prominence", vec![10.0, 14.0, 17.0, 20.0, 24.0, 30.0, 50.0]),
        ("shape_spread", vec![0.05, 0.07, 0.09, 0.11, 0.14]),
        ("curvature_effect", vec![0.04, 0.06, 0.08, 0.1, 0.14]),
    ];
    for (name, values) in grid {
        let row: Vec<String> = values
            .iter()
            .map(|&v| {
                let mut th = base.clone();
                match name {
                    "event_noise_factor" => th.event_noise_factor = v,
                    "interval_cv" => th.interval_cv = v,
                    "spectral_prominence" => th.spectral_prominence = v,
                    "shape_spread" => th.shape_spread = v,
                    _ => th.curvature_effect = v,
                }
                format!("{v}: {:.3}", score(&th))
            })
            .collect();
        println!("{name}: {}", row.join(", "));
    }
}

#[test]
fn features_are_scale_free_in_time_and_force() {
    let th = Thresholds::default();
    for region in Region::ALL {
        let s = generate(region, 7);
        let a = classify(&s, &th);
        let scaled = ShearSignal { t0: s.t0 * 1e3, dt: s.dt * 1e3, values: s.values.iter().map(|v| v * 1e-4 + 3.0e-4).collect() };
        let b = classify(&scaled, &th);
        assert_eq!(a.region, b.region, "{region}");
        assert!((a.shape_spread.value - b.shape_spread.value).abs() < 1e-6);
        assert_eq!(a.events, b.events);
    }
}

#[test]
fn too_short_signals_are_undetermined_with_the_signal_needed() {
    let th = Thresholds::default();
    let s = generate(Region::IV, 3);
    let short = ShearSignal { values: s.values[..s.values.len() / 12].to_vec(), ..s };
    let r = classify(&short, &th);
    assert_eq!(r.region, Region::Undetermined, "{}", r.reason);
    assert!(r.more_signal_needed.unwrap() > 1.0);
}

#[test]
fn streaming_gives_the_batch_answer_and_settles() {
    let th = Thresholds::default();
    for region in [Region::V, Region::IV, Region::II] {
        let s = generate(region, 11);
        let mut st = slipmap_classify::Streaming::new(th.clone());
        let mut evaluations = 0;
        for (k, &v) in s.values.iter().enumerate() {
            evaluations += usize::from(st.push(s.t0 + k as f64 * s.dt, v));
        }
        // `push` says exactly when it evaluated.
        assert_eq!(evaluations, st.history().len());
        let batch = classify(&s, &th);
        let stream = st.report();
        assert_eq!(stream.region, batch.region);
        assert_eq!(stream.confidence, batch.confidence);
        assert!(!st.history().is_empty());
        if batch.region == region && batch.confidence >= 0.9 {
            assert_eq!(st.settled(), Some(region), "{region}: history {:?}", st.history());
        }
        // `held` measures the trailing run of sure, agreeing evaluations.
        let h = st.history();
        let sure = |e: &(usize, Region, f64)| e.1 != Region::Undetermined && e.2 >= 0.8;
        match st.held() {
            Some((r, n, span)) => {
                let tail = &h[h.len() - n..];
                assert!(tail.iter().all(|e| e.1 == r && sure(e)), "{region}: {h:?}");
                assert_eq!(span, tail[n - 1].0 - tail[0].0);
                assert!(n == h.len() || !(sure(&h[h.len() - n - 1]) && h[h.len() - n - 1].1 == r), "{region}: run not maximal");
                if st.settled().is_some() {
                    assert!(n >= 3);
                }
            }
            None => assert!(!sure(h.last().unwrap())),
        }
    }
}

#[test]
fn held_is_none_until_a_sure_label_and_resets_when_it_changes() {
    let th = Thresholds::default();
    let mut st = slipmap_classify::Streaming::new(th.clone());
    assert_eq!(st.held(), None);
    // A regular washboard (V) followed by a long flat stretch: the label must change or lose
    // confidence, and the held run restarts (or ends) with it.
    let s = generate(Region::V, 5);
    for (k, &v) in s.values.iter().enumerate() {
        st.push(s.t0 + k as f64 * s.dt, v);
    }
    let before = st.held();
    let n0 = s.values.len();
    for k in 0..4 * n0 {
        st.push(s.t0 + (n0 + k) as f64 * s.dt, 0.0);
    }
    let after = st.held();
    assert_ne!(before, after, "history {:?}", st.history());
    if let (Some((r0, _, _)), Some((r1, n1, _))) = (before, after) {
        if r0 != r1 {
            let h = st.history();
            assert!(h[h.len() - n1 - 1].1 != r1 || h[h.len() - n1 - 1].2 < 0.8);
        }
    }
}

/// Lists misclassified calibration signals with their features (a diagnostic).
#[test]
#[ignore = "diagnostic: --ignored --nocapture"]
fn list_misclassified_calibration_signals() {
    let th = Thresholds::default();
    for region in Region::ALL {
        let mut shown = 0;
        for seed in CALIBRATION {
            let s = generate(region, seed);
            let r = classify(&s, &th);
            if r.region != region && shown < 4 {
                shown += 1;
                let stick: Vec<String> = r.detail.stages.iter().take(6).map(|f| format!("{:.0}/{:.3}", f.delta_bic, f.effect)).collect();
                println!("{region} seed {seed} -> {} | ev {} cv {:.2} prom {:.1} share {:.3} per {:.1} spread {:.3} curved {:.2} | {}", r.region, r.events, r.interval_cv.value, r.spectral_prominence.value, r.spectral_share.value, r.periods, r.shape_spread.value, r.curved_fraction.value, stick.join(" "));
            }
        }
    }
}


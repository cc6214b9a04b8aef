//! Sampling, steady sliding and periodic forms the signals of simulations show (issue 11, items
//! 1, 4 and 5): each case is built here from its definition, and its expected outcome is the
//! paper's (or, for steady sliding and under-sampling, the classifier's own documented outcome).

use slipmap_classify::{classify, Region, ShearSignal, Thresholds};

/// Deterministic white noise in [-0.5, 0.5).
fn noise(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    move || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

fn signal(values: Vec<f64>) -> ShearSignal {
    ShearSignal { t0: 0.0, dt: 0.01, values }
}

fn sawtooth(samples_per_cycle: f64, cycles: usize, noise_level: f64) -> ShearSignal {
    let mut rnd = noise(3);
    let n = (samples_per_cycle * cycles as f64) as usize;
    signal(
        (0..n)
            .map(|k| {
                let u = (k as f64 / samples_per_cycle).fract();
                let y = if u < 0.85 { u / 0.85 } else { (1.0 - u) / 0.15 };
                10.0 + y + noise_level * rnd()
            })
            .collect(),
    )
}

fn sine(samples_per_period: f64, periods: usize) -> ShearSignal {
    let mut rnd = noise(5);
    let n = (samples_per_period * periods as f64) as usize;
    signal((0..n).map(|k| 5.0 + (std::f64::consts::TAU * k as f64 / samples_per_period).sin() + 0.01 * rnd()).collect())
}

#[test]
fn a_sine_at_10_samples_per_period_is_v() {
    let r = classify(&sine(10.0, 60), &Thresholds::default());
    assert_eq!(r.region, Region::V, "{}", r.reason);
    assert_eq!(r.period_method, Some("autocorrelation"));
    assert!((r.period.unwrap() / 0.01 - 10.0).abs() < 0.1, "period {:?}", r.period);
}

#[test]
fn a_sawtooth_at_12_samples_per_cycle_is_v() {
    for spc in [12.0, 12.7, 16.0] {
        let r = classify(&sawtooth(spc, 50, 0.01), &Thresholds::default());
        assert_eq!(r.region, Region::V, "{spc} samples per cycle: {}", r.reason);
        assert!(r.finer_sampling_needed.is_none());
    }
}

#[test]
fn four_samples_per_period_is_undetermined_and_asks_for_finer_sampling() {
    for s in [sine(4.0, 200), sawtooth(4.0, 200, 0.01)] {
        let r = classify(&s, &Thresholds::default());
        assert_eq!(r.region, Region::Undetermined, "{}", r.reason);
        assert!(r.reason.starts_with("under-sampled: 4.0 samples per cycle, needs ≥ 8"), "{}", r.reason);
        assert!((r.finer_sampling_needed.unwrap() - 2.0).abs() < 0.05);
        assert_eq!(r.more_signal_needed, None);
        assert_eq!(r.confidence, 0.0);
    }
}

#[test]
fn steady_sliding_with_rare_spikes_is_steady() {
    let mut rnd = noise(9);
    let mut spike = noise(10);
    let v: Vec<f64> = (0..20_000)
        .map(|_| {
            let s = if spike() > 0.498 { 3.0 * spike() } else { 0.0 };
            2.0 + 0.01 * rnd() + s
        })
        .collect();
    let r = classify(&signal(v), &Thresholds::default());
    assert_eq!(r.region, Region::Steady, "{}", r.reason);
    assert!(r.reason.starts_with("steady sliding"));
}

#[test]
fn a_washboard_with_a_shoulder_in_every_cycle_is_v_with_one_main_slip_per_cycle() {
    // The engine's K_c = ∞ washboard: loading, a slip that falls by 45 %, rebounds by 10 % and
    // completes. Candidate drops count the shoulder; main slips do not.
    let per = 200.0;
    let mut rnd = noise(4);
    let v: Vec<f64> = (0..(per * 40.0) as usize)
        .map(|k| {
            let u = (k as f64 / per).fract();
            let y = if u < 0.8 {
                u / 0.8
            } else if u < 0.84 {
                1.0 - 0.45 * (u - 0.8) / 0.04
            } else if u < 0.9 {
                0.55 + 0.1 * (u - 0.84) / 0.06
            } else {
                0.65 * (1.0 - (u - 0.9) / 0.1)
            };
            y + 0.005 * rnd()
        })
        .collect();
    let r = classify(&signal(v), &Thresholds::default());
    assert_eq!(r.region, Region::V, "{}", r.reason);
    assert!((38..=41).contains(&r.events), "{} main slips", r.events);
    assert!(r.secondary_events >= 30, "{} secondary", r.secondary_events);
    assert!(r.confidence >= 0.9, "{}", r.confidence);
}

#[test]
fn odd_signals_get_an_answer_without_panicking() {
    let th = Thresholds::default();
    let mut rnd = noise(1);
    let cases: Vec<(&str, Vec<f64>)> = vec![
        ("constant", vec![3.0; 500]),
        ("zero", vec![0.0; 64]),
        ("64 random samples", (0..64).map(|_| rnd()).collect()),
        ("one step", (0..1000).map(|k| if k < 500 { 0.0 } else { 1.0 }).collect()),
        ("huge values", (0..2000).map(|k| 1e300 * ((k % 37) as f64 / 37.0)).collect()),
        ("alternating", (0..1000).map(|k| (k % 2) as f64).collect()),
    ];
    for (name, v) in cases {
        let r = classify(&signal(v), &th);
        assert!(!r.reason.is_empty(), "{name}");
        assert!((0.0..=1.0).contains(&r.confidence), "{name}: {}", r.confidence);
        // A feature that could not be computed is null and never passes.
        for c in [r.autocorrelation, r.interval_cv, r.shape_spread, r.curved_fraction, r.bend_consistency, r.fluctuation, r.slip_to_noise] {
            assert!(c.value.is_some() || !c.passes, "{name}");
        }
        if r.region == Region::Undetermined {
            assert!(r.more_signal_needed.is_some() || r.finer_sampling_needed.is_some(), "{name}: {}", r.reason);
        }
    }
}

/// A spring loading from rest with no slip yet (the engine's K_c = 1 at 0.2 d/s): a rounded
/// start, then a straight rise with a little noise. By the paper's definitions there is no cycle
/// to judge: the record is shorter than one stick-slip cycle, so it is undetermined and asks for
/// a longer record; it is not steady sliding (issue 11, defect a).
#[test]
fn one_loading_stage_is_undetermined_and_asks_for_a_longer_record_not_steady() {
    let mut rnd = noise(12);
    let n = 4000;
    let cases: Vec<(&str, Vec<f64>)> = vec![
        ("straight rise", (0..n).map(|k| 0.02 + 0.065 * k as f64 / n as f64 + 1e-5 * rnd()).collect()),
        (
            "rounded start and a decaying wiggle",
            (0..n)
                .map(|k| {
                    let u = k as f64 / n as f64;
                    let wiggle = 2e-3 * (-u / 0.05).exp() * (std::f64::consts::TAU * 40.0 * u).sin();
                    0.09 * (u - 0.15 * (1.0 - (-u / 0.15).exp())) + wiggle + 1e-5 * rnd()
                })
                .collect(),
        ),
    ];
    for (name, v) in cases {
        let r = classify(&signal(v), &Thresholds::default());
        assert_eq!(r.region, Region::Undetermined, "{name}: {}", r.reason);
        assert!(r.reason.starts_with("one loading stage"), "{name}: {}", r.reason);
        assert!(r.more_signal_needed.is_some_and(|m| m > 1.0), "{name}");
        assert!(r.loading_trend.passes, "{name}");
    }
}

/// The grains' force on a cover riding a washboard (the engine's K_c = ∞ at 1 d/s): a fast rise,
/// a dip and a second smaller bump (a shoulder), then a slow fall. Its slips rise: one main slip
/// per cycle, the shoulder secondary, V (issue 11, defect b).
#[test]
fn a_fast_rise_slow_fall_washboard_with_a_shoulder_is_v_with_one_main_slip_per_cycle() {
    let per = 250.0;
    let mut rnd = noise(6);
    let v: Vec<f64> = (0..(per * 30.0) as usize)
        .map(|k| {
            let u = (k as f64 / per).fract();
            let y = if u < 0.05 {
                -0.3 + 0.67 * u / 0.05
            } else if u < 0.08 {
                0.37 - 0.2 * (u - 0.05) / 0.03
            } else if u < 0.11 {
                0.17 + 0.07 * (u - 0.08) / 0.03
            } else {
                0.24 - 0.54 * (u - 0.11) / 0.89
            };
            y + 0.002 * rnd()
        })
        .collect();
    let r = classify(&signal(v), &Thresholds::default());
    assert_eq!(r.slip_direction, "rising");
    assert_eq!(r.region, Region::V, "{}", r.reason);
    assert!((28..=31).contains(&r.events), "{} main slips", r.events);
    assert!(r.secondary_events >= 20, "{} secondary", r.secondary_events);
    // The main slips are the rises: each marked peak is the low point before a rise.
    for e in &r.detail.events {
        assert!(r.detail.denoised[e.peak] < r.detail.denoised[e.trough], "event {e:?}");
    }
}

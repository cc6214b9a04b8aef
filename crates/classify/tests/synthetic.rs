//! The classifier on labelled synthetic families (tests/families): accuracy on the evaluation
//! seeds, the calibration search on the calibration seeds, the reliability of the confidence,
//! scale invariance, too-short records and the streaming form.

mod common;
mod families;

use families::{generate, TRUTHS};
use slipmap_classify::{classify, Region, ShearSignal, Thresholds};

/// One classified signal of the families.
pub struct Outcome {
    pub truth: Region,
    pub got: Region,
    pub confidence: f64,
    pub family: &'static str,
    pub seed: u64,
}

/// Classify every truth's signals for the given seeds.
fn outcomes(seeds: std::ops::Range<u64>, th: &Thresholds) -> Vec<Outcome> {
    // One thread per truth; the result does not depend on the scheduling.
    std::thread::scope(|s| {
        let jobs: Vec<_> = TRUTHS
            .iter()
            .map(|&truth| {
                let seeds = seeds.clone();
                s.spawn(move || {
                    seeds
                        .map(|seed| {
                            let l = generate(truth, seed);
                            let r = classify(&l.signal, th);
                            Outcome { truth, got: r.region, confidence: r.confidence, family: l.family, seed }
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        jobs.into_iter().flat_map(|j| j.join().unwrap()).collect()
    })
}

/// Columns of the confusion table: the six outcomes, then undetermined.
const COLUMNS: [Region; 7] = [Region::I, Region::II, Region::III, Region::IV, Region::V, Region::Steady, Region::Undetermined];

/// Rows = truth (I..V, steady), columns = [`COLUMNS`].
fn confusion(o: &[Outcome]) -> [[usize; 7]; 6] {
    let mut m = [[0usize; 7]; 6];
    for x in o {
        let r = TRUTHS.iter().position(|&t| t == x.truth).unwrap();
        let c = COLUMNS.iter().position(|&t| t == x.got).unwrap();
        m[r][c] += 1;
    }
    m
}

fn accuracy(o: &[Outcome]) -> f64 {
    o.iter().filter(|x| x.got == x.truth).count() as f64 / o.len().max(1) as f64
}

fn region_accuracy(o: &[Outcome], truth: Region) -> f64 {
    let of: Vec<&Outcome> = o.iter().filter(|x| x.truth == truth).collect();
    of.iter().filter(|x| x.got == truth).count() as f64 / of.len().max(1) as f64
}

fn print(o: &[Outcome], title: &str) {
    let m = confusion(o);
    println!("{title}: accuracy {:.1} %", 100.0 * accuracy(o));
    println!("| truth \\ label | I | II | III | IV | V | steady | undetermined | right |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (i, r) in TRUTHS.iter().enumerate() {
        println!("| {r} | {} | {:.0} % |", m[i].iter().map(|v| v.to_string()).collect::<Vec<_>>().join(" | "), 100.0 * region_accuracy(o, *r));
    }
    let mut fams: Vec<&str> = o.iter().map(|x| x.family).collect();
    fams.sort();
    fams.dedup();
    println!("\n| family | signals | right |\n|---|---|---|");
    for f in fams {
        let of: Vec<&Outcome> = o.iter().filter(|x| x.family == f).collect();
        println!("| {f} | {} | {:.0} % |", of.len(), 100.0 * of.iter().filter(|x| x.got == x.truth).count() as f64 / of.len() as f64);
    }
}

/// Reliability: (confidence bin lower edge, labels, right) for determined labels, bins of 0.1
/// (the last bin holds 0.9–1.0).
fn reliability(o: &[Outcome]) -> Vec<(f64, usize, usize)> {
    (0..10)
        .map(|b| {
            let lo = b as f64 / 10.0;
            let of: Vec<&Outcome> = o
                .iter()
                // Upper edge as (b + 1)/10, not lo + 0.1: 0.2 + 0.1 > 0.3 in floating point, so a
                // confidence of exactly 0.3 (6 of 20, classifier 2.11) would count in two bins.
                .filter(|x| x.got != Region::Undetermined && x.confidence >= lo && (x.confidence < (b + 1) as f64 / 10.0 || b == 9))
                .collect();
            (lo, of.len(), of.iter().filter(|x| x.got == x.truth).count())
        })
        .collect()
}

/// Share of the one-loading-stage family (no slip yet, shorter than a cycle) labelled undetermined
/// with the longer record it needs.
fn loading_stage_accuracy(seeds: std::ops::Range<u64>, th: &Thresholds) -> f64 {
    let n = seeds.end - seeds.start;
    let right = seeds
        .filter(|&seed| {
            let r = classify(&generate(Region::Undetermined, seed).signal, th);
            r.region == Region::Undetermined && r.more_signal_needed.is_some_and(|m| m > 1.0)
        })
        .count();
    right as f64 / n as f64
}

/// Share of the one-cycle family (one slip and its ringdown) labelled undetermined.
fn one_cycle_accuracy(seeds: std::ops::Range<u64>, th: &Thresholds) -> f64 {
    let n = (seeds.end - seeds.start) as f64;
    seeds.filter(|&seed| classify(&families::one_cycle(seed).signal, th).region == Region::Undetermined).count() as f64 / n
}

/// Share of the rounded-oscillation family (truth III) labelled III (classifier 2.11: it counts in
/// the calibration score as a region of its own).
fn rounded_oscillation_accuracy(seeds: std::ops::Range<u64>, th: &Thresholds) -> f64 {
    let n = (seeds.end - seeds.start) as f64;
    seeds.filter(|&seed| classify(&families::rounded_oscillation(seed).signal, th).region == Region::III).count() as f64 / n
}

/// Shares of the spring-with-a-rebound families (classifier 2.12, [`families::spring_rebound`])
/// given their truth: (V at fixed waits, IV at varying waits).
fn spring_rebound_accuracy(seeds: std::ops::Range<u64>, th: &Thresholds) -> (f64, f64) {
    let n = (seeds.end - seeds.start) as f64;
    let share = |regular: bool, truth: Region| seeds.clone().filter(|&seed| classify(&families::spring_rebound(seed, regular).signal, th).region == truth).count() as f64 / n;
    (share(true, Region::V), share(false, Region::IV))
}

/// The labels given to the spring-with-a-rebound families on `seeds`, with the main slips per
/// cycle (a diagnostic).
fn print_spring_rebound(seeds: std::ops::Range<u64>, th: &Thresholds) {
    for (regular, truth) in [(true, Region::V), (false, Region::IV)] {
        let mut counts: std::collections::BTreeMap<Region, usize> = Default::default();
        let mut wrong = Vec::new();
        for seed in seeds.clone() {
            let l = families::spring_rebound(seed, regular);
            let r = classify(&l.signal, th);
            *counts.entry(r.region).or_default() += 1;
            if r.region != truth {
                wrong.push(format!("{seed}: {} ({:.2}) {} main {} secondary: {}", r.region, r.confidence, r.events, r.secondary_events, r.reason));
            }
        }
        println!("{}: {counts:?}", families::spring_rebound(0, regular).family);
        for w in wrong.iter().take(8) {
            println!("   {w}");
        }
    }
}

/// The spring-with-a-rebound families on the calibration seeds (or, with EVALUATION set, the
/// evaluation seeds), with the rebound rule and without it (`rebound_time` 0: classifier 2.11's
/// main slips) — a diagnostic.
#[test]
#[ignore = "diagnostic: --ignored --nocapture"]
fn spring_rebound_families_with_and_without_the_rule() {
    let seeds = if std::env::var("EVALUATION").is_ok() { EVALUATION } else { CALIBRATION };
    let th = Thresholds::default();
    println!("rebound rule (defaults):");
    print_spring_rebound(seeds.clone(), &th);
    println!("without it (rebound_time = 0):");
    print_spring_rebound(seeds.clone(), &Thresholds { rebound_time: 0.0, ..th.clone() });
    for regular in [true, false] {
        let rows: Vec<String> = seeds
            .clone()
            .map(|seed| {
                let l = families::spring_rebound(seed, regular);
                let (a, b) = (classify(&l.signal, &th), classify(&l.signal, &Thresholds { rebound_time: 0.0, ..th.clone() }));
                format!("{seed}:{}/{} {}/{}", a.events, b.events, a.region, b.region)
            })
            .collect();
        println!("main slips with/without, labels with/without (regular {regular}): {}", rows.join(" "));
    }
}

/// The rebound rule's two thresholds on the calibration seeds of the spring-with-a-rebound
/// families (classifier 2.12): the calibration search's score does not see them (its worst region
/// is the rounded-oscillation family's 0.600 under every candidate, and the six outcomes' overall
/// 0.994 does not move), so this prints each pair's (V, IV) shares — a diagnostic, the
/// README's table.
#[test]
#[ignore = "diagnostic: --ignored --nocapture"]
fn rebound_thresholds_on_the_calibration_families() {
    for fallback in [0.3, 0.4, 0.5, 0.6, 0.7] {
        let row: Vec<String> = [0.0, 0.2, 0.3, 0.5, 0.7, 1.0]
            .iter()
            .map(|&time| {
                let (v, iv) = spring_rebound_accuracy(CALIBRATION, &Thresholds { rebound_fallback: fallback, rebound_time: time, ..Thresholds::default() });
                format!("time {time}: V {:.3} IV {:.3}", v, iv)
            })
            .collect();
        println!("fallback {fallback}: {}", row.join(", "));
    }
}

/// Share of the spike-train family (II by the definitions: not smooth) not labelled III, and the
/// share labelled II.
fn spike_train_accuracy(seeds: std::ops::Range<u64>, th: &Thresholds) -> (f64, f64) {
    let n = (seeds.end - seeds.start) as f64;
    let got: Vec<Region> = seeds.map(|seed| classify(&families::spike_train(seed).signal, th).region).collect();
    (got.iter().filter(|&&r| r != Region::III).count() as f64 / n, got.iter().filter(|&&r| r == Region::II).count() as f64 / n)
}

/// Share of the short-record family of `truth` labelled `truth`, and the labels given.
fn short_record_accuracy(truth: Region, stationary: bool, seeds: std::ops::Range<u64>, th: &Thresholds) -> (f64, Vec<(Region, usize)>) {
    let n = (seeds.end - seeds.start) as f64;
    let got: Vec<Region> = seeds.map(|seed| classify(&families::short_record(truth, seed, stationary).signal, th).region).collect();
    let mut counts: Vec<(Region, usize)> = Vec::new();
    for r in Region::OUTCOMES.into_iter().chain([Region::Undetermined]) {
        let c = got.iter().filter(|&&g| g == r).count();
        if c > 0 {
            counts.push((r, c));
        }
    }
    (got.iter().filter(|&&r| r == truth).count() as f64 / n, counts)
}

/// Print the short-record families' accuracy on `seeds`.
fn print_short_records(seeds: std::ops::Range<u64>, th: &Thresholds) {
    for (truth, stationary) in [(Region::V, false), (Region::V, true), (Region::III, false)] {
        let (share, counts) = short_record_accuracy(truth, stationary, seeds.clone(), th);
        let what = families::short_record(truth, 0, stationary).family;
        println!("{what}: {:.1} % right; labels {:?}", 100.0 * share, counts);
    }
}

/// The very-short-record families (6–7 cycles, classifier 2.13): per family, how many seeds get
/// the truth, undetermined, and another label.
fn very_short_counts(seeds: std::ops::Range<u64>, th: &Thresholds) -> Vec<(&'static str, usize, usize, usize)> {
    [Region::V, Region::IV, Region::III]
        .into_iter()
        .map(|truth| {
            let mut c = (families::very_short_record(truth, 0).family, 0, 0, 0);
            for seed in seeds.clone() {
                let r = classify(&families::very_short_record(truth, seed).signal, th).region;
                if r == truth {
                    c.1 += 1;
                } else if r == Region::Undetermined {
                    c.2 += 1;
                } else {
                    c.3 += 1;
                }
            }
            c
        })
        .collect()
}

/// A short record is judged only where its few cycles decide (classifier 2.13): on the very
/// short families' evaluation seeds, of the labels given, at least 90 % are right, and the clean
/// periodic one (V) is judged more often than not.
#[test]
fn very_short_records_are_labelled_right_or_left_undetermined() {
    let counts = very_short_counts(EVALUATION, &Thresholds::default());
    for (family, right, undetermined, wrong) in &counts {
        println!("{family}: {right} right, {undetermined} undetermined, {wrong} other");
    }
    let (right, wrong) = counts.iter().fold((0, 0), |(a, b), c| (a + c.1, b + c.3));
    assert!(right as f64 >= 0.9 * (right + wrong) as f64, "{right} right of {} labels given", right + wrong);
    let v = counts[0];
    assert!(2 * v.1 > v.1 + v.2 + v.3, "{}: {} of {} right", v.0, v.1, v.1 + v.2 + v.3);
}

/// The very short families on the calibration seeds (a diagnostic).
#[test]
#[ignore = "diagnostic: --ignored --nocapture"]
fn very_short_records_on_the_calibration_seeds() {
    for (family, right, undetermined, wrong) in very_short_counts(CALIBRATION, &Thresholds::default()) {
        println!("{family}: {right} right, {undetermined} undetermined, {wrong} other");
    }
}

/// Median samples from a main slip's peak to its trough.
fn median_slip_samples(r: &slipmap_classify::Report) -> f64 {
    let d: Vec<f64> = r.detail.events.iter().map(|e| e.trough.abs_diff(e.peak) as f64).collect();
    slipmap_classify::features::quantile(&d, 0.5)
}

/// Calibration seeds and evaluation seeds never overlap.
const CALIBRATION: std::ops::Range<u64> = 0..60;
const EVALUATION: std::ops::Range<u64> = 1000..1100;

/// The existing contract: at least 95 % on the evaluation set.
#[test]
fn evaluation_accuracy_is_at_least_95_percent() {
    let o = outcomes(EVALUATION, &Thresholds::default());
    print(&o, "evaluation set (seeds 1000-1099, 100 signals per truth)");
    assert!(accuracy(&o) >= 0.95, "accuracy {:.3}", accuracy(&o));
}

/// Issue 11's target: ≥ 97 % overall and ≥ 93 % in every region (met since classifier 2.10: 98.8 %,
/// IV 98 %; README, "Calibration and evaluation").
#[test]
fn evaluation_accuracy_is_at_least_97_percent_and_93_in_every_region() {
    let o = outcomes(EVALUATION, &Thresholds::default());
    for t in TRUTHS {
        assert!(region_accuracy(&o, t) >= 0.93, "{t}: {:.3}", region_accuracy(&o, t));
    }
    assert!(accuracy(&o) >= 0.97, "accuracy {:.3}", accuracy(&o));
}

/// A record that is one loading stage is not steady sliding (issue 11, defect a).
#[test]
fn one_loading_stage_is_undetermined_on_95_percent_of_the_evaluation_family() {
    let share = loading_stage_accuracy(EVALUATION, &Thresholds::default());
    println!("one loading stage: {:.1} % undetermined with more signal needed", 100.0 * share);
    assert!(share >= 0.95, "{share:.3}");
}

/// Spring-driven stick-slip with a slow rebound after every slip (classifier 2.12,
/// [`families::spring_rebound`]; the rebound rule was set on the calibration seeds): at least 93 %
/// (issue 11's floor for every region) of each family given its truth on the evaluation seeds.
#[test]
fn spring_with_a_rebound_after_each_slip_is_v_and_iv_on_93_percent_of_the_evaluation_families() {
    let (v, iv) = spring_rebound_accuracy(EVALUATION, &Thresholds::default());
    println!("spring with a rebound (evaluation seeds): fixed waits {:.1} % V, varying waits {:.1} % IV", 100.0 * v, 100.0 * iv);
    assert!(v >= 0.93, "V {v:.3}");
    assert!(iv >= 0.93, "IV {iv:.3}");
}

/// A spike train is not region III (issue 11, defect e): its slips are jumps, so curvature is not
/// judged on it.
#[test]
fn spike_trains_are_not_iii_on_95_percent_of_the_evaluation_family() {
    let (not_iii, ii) = spike_train_accuracy(EVALUATION, &Thresholds::default());
    println!("spike trains (evaluation seeds): {:.1} % not III, {:.1} % II", 100.0 * not_iii, 100.0 * ii);
    assert!(not_iii >= 0.95, "{not_iii:.3}");
}

/// One slip and its ringdown is one cycle (undetermined), and no label given to it is sure.
#[test]
fn one_cycle_and_its_ringdown_is_undetermined_and_never_labelled_sure() {
    let th = Thresholds::default();
    let got: Vec<(Region, f64)> = EVALUATION.map(|seed| classify(&families::one_cycle(seed).signal, &th)).map(|r| (r.region, r.confidence)).collect();
    let undetermined = got.iter().filter(|g| g.0 == Region::Undetermined).count() as f64 / got.len() as f64;
    let sure = got.iter().filter(|g| g.0 != Region::Undetermined && g.1 >= 0.9).count();
    println!("one cycle (evaluation seeds): {:.1} % undetermined, {sure} labels at >= 0.9", 100.0 * undetermined);
    assert!(undetermined >= 0.8, "{undetermined:.3}");
    assert!(sure as f64 <= 0.05 * got.len() as f64, "{sure} sure labels");
}

#[test]
fn labels_given_with_confidence_at_least_0_9_are_right_95_percent_of_the_time() {
    let o = outcomes(EVALUATION, &Thresholds::default());
    println!("| confidence | labels | right | observed accuracy |\n|---|---|---|---|");
    for (lo, n, right) in reliability(&o) {
        println!("| {lo:.1}–{:.1} | {n} | {right} | {} |", lo + 0.1, if n > 0 { format!("{:.2}", right as f64 / n as f64) } else { "–".into() });
    }
    let sure: Vec<&Outcome> = o.iter().filter(|x| x.got != Region::Undetermined && x.confidence >= 0.9).collect();
    let right = sure.iter().filter(|x| x.got == x.truth).count();
    println!("confidence ≥ 0.9: {right} of {} right", sure.len());
    assert!(sure.len() >= o.len() / 2, "only {} of {} labels are sure", sure.len(), o.len());
    assert!(right as f64 >= 0.95 * sure.len() as f64, "{right} of {} right", sure.len());
}

/// Re-runs the calibration: coordinate descent over the thresholds on the calibration seeds (one
/// round; each threshold in turn takes the candidate with the best score, ties keep the current
/// value), printing every candidate's score. The score is the worst region's calibration accuracy,
/// then the overall accuracy (the issue asks for both: ≥ 93 % in every region, ≥ 97 % overall). `Thresholds::default()` holds the
/// result (so it came from this data, not from the evaluation set): the test asserts it, i.e. that
/// no candidate scores better than the default value of its threshold.
#[test]
#[ignore = "slow (minutes); run with --ignored --nocapture to recalibrate"]
fn calibrate_thresholds() {
    let mut th = Thresholds::default();
    let score = |th: &Thresholds| {
        let o = outcomes(CALIBRATION, th);
        // The one-loading-stage, spike-train and (classifier 2.11) rounded-oscillation families count
        // as regions of their own.
        let worst = TRUTHS.iter().map(|&t| region_accuracy(&o, t)).fold(
            loading_stage_accuracy(CALIBRATION, th)
                .min(spike_train_accuracy(CALIBRATION, th).1)
                .min(one_cycle_accuracy(CALIBRATION, th))
                .min(rounded_oscillation_accuracy(CALIBRATION, th))
                // Classifier 2.12: the spring-with-a-rebound families, each a region of its own.
                .min({
                    let (v, iv) = spring_rebound_accuracy(CALIBRATION, th);
                    v.min(iv)
                }),
            f64::min,
        );
        // Lexicographic: the worst region first, the overall accuracy breaks ties.
        worst + 1e-3 * accuracy(&o)
    };
    print(&outcomes(CALIBRATION, &th), "calibration set, defaults");
    type Set = fn(&mut Thresholds, f64);
    let grid: Vec<(&str, Set, Vec<f64>)> = vec![
        ("fold_spread", |t, v| t.fold_spread = v, vec![0.04, 0.05, 0.06, 0.07, 0.08]),
        ("shape_spread", |t, v| t.shape_spread = v, vec![0.07, 0.08, 0.085, 0.09, 0.095, 0.1, 0.11]),
        ("ringdown_ratio", |t, v| t.ringdown_ratio = v, vec![0.2, 0.25, 1.0 / 3.0, 0.4, 0.5]),
        ("stationary_envelope", |t, v| t.stationary_envelope = v, vec![1.3, 1.5, 2.0]),
        ("stationary_correlation", |t, v| t.stationary_correlation = v, vec![0.3, 0.5, 0.7]),
        ("autocorrelation", |t, v| t.autocorrelation = v, vec![0.3, 0.4, 0.5, 0.6, 0.7]),
        ("main_size_fraction", |t, v| t.main_size_fraction = v, vec![0.05, 0.1, 0.15, 0.2, 0.3]),
        ("main_spread_fraction", |t, v| t.main_spread_fraction = v, vec![0.0, 0.03, 0.05, 0.08, 0.12]),
        ("bend_consistency", |t, v| t.bend_consistency = v, vec![0.4, 0.6, 0.8]),
        ("rebound_fallback", |t, v| t.rebound_fallback = v, vec![0.3, 0.4, 0.5, 0.6, 0.7]),
        ("rebound_time", |t, v| t.rebound_time = v, vec![0.0, 0.2, 0.3, 0.5, 0.7, 1.0]),
        ("rounded_turns", |t, v| t.rounded_turns = v, vec![0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.7, 1e9]),
        ("min_slip_samples", |t, v| t.min_slip_samples = v, vec![0.0, 1.5, 2.0, 2.5, 3.0, 4.0]),
        ("lone_stage", |t, v| t.lone_stage = v, vec![1.0, 1.5, 2.0, 3.0, 5.0, 1e9]),
        ("steady_slip_to_noise", |t, v| t.steady_slip_to_noise = v, vec![3.0, 4.5, 6.0, 9.0]),
        ("loading_trend", |t, v| t.loading_trend = v, vec![2.0, 3.0, 5.0, 10.0, 20.0]),
    ];
    // CALIBRATE_ONLY=a,b restricts the search to those thresholds (in the grid's order).
    let only: Option<Vec<String>> = std::env::var("CALIBRATE_ONLY").ok().map(|v| v.split(',').map(str::to_string).collect());
    let mut beaten = Vec::new();
    for round in 1..=1 {
        for (name, set, values) in grid.iter().filter(|g| only.as_ref().is_none_or(|o| o.iter().any(|n| n == g.0))) {
            let scores: Vec<(f64, f64)> = values
                .iter()
                .map(|&v| {
                    let mut t = th.clone();
                    set(&mut t, v);
                    (v, score(&t))
                })
                .collect();
            let current = score(&th);
            let best = scores.iter().copied().fold((f64::NAN, current), |b, c| if c.1 > b.1 + 1e-12 { c } else { b });
            if best.0.is_finite() {
                set(&mut th, best.0);
                beaten.push(format!("{name} = {} (score {:.6} > default's {current:.6})", best.0, best.1));
            }
            println!(
                "round {round} {name}: {} -> {}",
                scores.iter().map(|(v, a)| format!("{v}: worst {:.3} overall {:.3}", a.floor_to(), (a - a.floor_to()) * 1e3)).collect::<Vec<_>>().join(", "),
                if best.0.is_finite() { format!("{}", best.0) } else { "unchanged".into() }
            );
        }
    }
    println!("chosen: {th:?}");
    print(&outcomes(CALIBRATION, &th), "calibration set, chosen");
    // The claim: the defaults are this calibration's result, each among the best of its candidates.
    assert!(beaten.is_empty(), "candidates beat the defaults on the calibration set: {}", beaten.join("; "));
    assert_eq!(th, Thresholds::default());
}

#[test]
fn features_are_scale_free_in_time_and_force() {
    let th = Thresholds::default();
    for region in TRUTHS {
        let s = generate(region, 7).signal;
        let a = classify(&s, &th);
        let scaled = ShearSignal { t0: s.t0 * 1e3, dt: s.dt * 1e3, values: s.values.iter().map(|v| v * 1e-4).collect() };
        let b = classify(&scaled, &th);
        assert_eq!(a.region, b.region, "{region}");
        assert_eq!(a.shape_spread.value.is_some(), b.shape_spread.value.is_some());
        assert!((a.shape_spread.value.unwrap_or(0.0) - b.shape_spread.value.unwrap_or(0.0)).abs() < 1e-6);
        assert_eq!(a.events, b.events);
    }
}

#[test]
fn too_short_signals_are_undetermined_with_the_signal_needed() {
    let th = Thresholds::default();
    // Four loading ramps and slips at unequal waits: too few slips for a time judgement, and no
    // period that fits 8 times.
    let mut values = Vec::new();
    for len in [300, 520, 410, 650] {
        values.extend((0..len).map(|k| 2.0 + k as f64 / 300.0));
        values.extend((0..20).map(|k| 2.0 + len as f64 / 300.0 * (1.0 - k as f64 / 20.0)));
    }
    let short = ShearSignal { t0: 0.0, dt: 0.01, values };
    let r = classify(&short, &th);
    assert_eq!(r.region, Region::Undetermined, "{}", r.reason);
    assert!(r.more_signal_needed.unwrap() > 1.0);
}

#[test]
fn streaming_gives_the_batch_answer_and_settles() {
    let th = Thresholds::default();
    for region in [Region::V, Region::IV, Region::II] {
        let l = generate(region, 11);
        let s = l.signal;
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
        // A record that starts with a transient shows its stationary label only in the last
        // evaluations (its earlier prefixes are mostly transient), so it need not have settled.
        // Since classifier 2.9 a prefix whose label one to four perturbed analyses dissent from is
        // not sure (confidence 0.56, calibrated on simulated signals), so a sure batch label has
        // settled when the two evaluations before the last were sure of it too (V seed 11's
        // prefixes of 500-781 samples are not: it settles later than it did with 2.8).
        if batch.region == region && batch.confidence >= 0.9 && batch.stationarity.dropped_samples == 0 {
            let h = st.history();
            let before_sure = h.len() >= 3 && h[h.len() - 3..h.len() - 1].iter().all(|e| e.1 == region && e.2 >= slipmap_classify::SURE_CONFIDENCE);
            assert_eq!(h.last().map(|e| (e.1, e.2)), Some((batch.region, batch.confidence)), "{region}: the last evaluation is the batch's");
            assert_eq!(st.settled(), before_sure.then_some(region), "{region} [{}]: history {:?}", l.family, h);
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
    let s = generate(Region::V, 5).signal;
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
    for truth in TRUTHS.into_iter().chain([Region::Undetermined]) {
        let mut shown = 0;
        for seed in CALIBRATION {
            let l = generate(truth, seed);
            let r = classify(&l.signal, &th);
            if r.region != truth && shown < 6 {
                shown += 1;
                println!(
                    "{truth} seed {seed} [{}] n {} slips {} trend {:?} -> {} ({:.2}): {} | stationarity {:?} | acf {:?} cv {:?} spread {:?} curved {:?} bend {:?} fluct {:?} s/n {:?} main {} sec {} half {}",
                    l.family, r.samples, r.slip_direction, r.loading_trend.value, r.region, r.confidence, r.reason, r.stationarity, r.autocorrelation.value, r.interval_cv.value, r.shape_spread.value,
                    r.curved_fraction.value, r.bend_consistency.value, r.fluctuation.value, r.slip_to_noise.value, r.events, r.secondary_events, r.filter_half_width
                );
            }
        }
    }
}

/// The two simulated calibration galleries (tests/gallery, tests/simcal) as outcomes, the label by
/// eye as the truth (the set the confidence is calibrated on, classifier 2.9).
fn simulated_outcomes(th: &Thresholds) -> Vec<Outcome> {
    let mut o = Vec::new();
    for set in ["gallery", "simcal"] {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join(set);
        for (id, eye, _) in common::labels(&dir) {
            let r = classify(&common::read(&dir, &id), th);
            o.push(Outcome { truth: eye, got: r.region, confidence: r.confidence, family: set, seed: 0 });
        }
    }
    o
}

/// The held-out cell gallery (tests/cells), scored where its two labellers agree (labels.csv and
/// labels-second.csv, tests/eyes.rs): never fitted on, and free of the eye's own borderline calls.
fn held_out_outcomes(th: &Thresholds) -> Vec<Outcome> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("cells");
    common::both_labels(&dir)
        .into_iter()
        .filter(|(_, first, second)| first == second)
        .map(|(id, eye, _)| {
            let r = classify(&common::read(&dir, &id), th);
            Outcome { truth: eye, got: r.region, confidence: r.confidence, family: "cells", seed: 0 }
        })
        .collect()
}

/// Draws the reliability plot of the README (docs/reliability.png): stated confidence (bins of
/// 0.1) against the observed accuracy on the evaluation set, on the simulated calibration
/// galleries (agreement with the eye) and on the held-out cells where both eyes agree, with the
/// number of labels per bin.
#[test]
#[ignore = "writes crates/classify/docs/reliability.png; run with --ignored"]
fn draw_reliability_plot() {
    use plotters::prelude::*;
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, include_bytes!("../../plot/assets/DejaVuSans.ttf"));
    let o = outcomes(EVALUATION, &Thresholds::default());
    let sim = simulated_outcomes(&Thresholds::default());
    let held = held_out_outcomes(&Thresholds::default());
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("reliability.png");
    let root = BitMapBackend::new(&path, (700, 600)).into_drawing_area();
    root.fill(&WHITE).unwrap();
    let mut c = ChartBuilder::on(&root)
        .caption(format!("Confidence against accuracy (classifier {})", slipmap_classify::CLASSIFIER_VERSION.trim_start_matches("slipmap-classify/")), ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..1.0f64, 0.0..1.05f64)
        .unwrap();
    c.configure_mesh().x_desc("stated confidence (bin of 0.1)").y_desc("observed accuracy").label_style(("sans-serif", 14)).draw().unwrap();
    c.draw_series(LineSeries::new(vec![(0.0, 0.0), (1.0, 1.0)], BLACK.mix(0.5)))
        .unwrap()
        .label("perfect calibration")
        .legend(|(a, b)| PathElement::new(vec![(a, b), (a + 20, b)], BLACK.mix(0.5)));
    let green = RGBColor(0, 140, 60);
    let held_name = format!("figures' cells held out, where two eyes agree ({}; never fitted on)", held.len());
    // Each series' counts below and right of its points, the held-out cells' above and left
    // (their points sit close to the calibration galleries'; a text hangs from its anchor).
    for (outcomes, colour, name, (dx, dy)) in [
        (&o, BLUE, "synthetic families, evaluation set (600 signals)", (0.015, -0.05)),
        (&sim, RED, "simulated galleries by eye (gallery + simcal, 140; fitted on)", (0.015, -0.05)),
        (&held, green, held_name.as_str(), (-0.045, 0.065)),
    ] {
        let pts: Vec<(f64, f64, usize)> = reliability(outcomes).iter().filter(|b| b.1 > 0).map(|&(lo, n, right)| (lo + 0.05, right as f64 / n as f64, n)).collect();
        c.draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), colour.stroke_width(2))).unwrap();
        c.draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 5, colour.filled())))
            .unwrap()
            .label(format!("{name}: labels in the bin beside"))
            .legend(move |(a, b)| Circle::new((a + 10, b), 5, colour.filled()));
        c.draw_series(pts.iter().map(|p| Text::new(format!("{}", p.2), (p.0 + dx, (p.1 + dy).max(0.02)), ("sans-serif", 14).into_font().color(&colour)))).unwrap();
    }
    // Lower right: the points sit on or above the diagonal, so that corner holds none (classifier 2.10: the
    // upper left hid the families' 0.56 point at 0.96).
    c.configure_series_labels().position(SeriesLabelPosition::LowerRight).background_style(WHITE.mix(0.9)).border_style(BLACK).label_font(("sans-serif", 14)).draw().unwrap();
    root.present().unwrap();
    println!("wrote {}", path.display());
}

/// Splits a calibration score into (worst region, overall).
trait Split {
    fn floor_to(self) -> f64;
}
impl Split for f64 {
    /// The worst-region part of a score (accuracies are multiples of 1/60).
    fn floor_to(self) -> f64 {
        (self * 60.0 - 0.03).round() / 60.0
    }
}

/// The calibration set under the defaults (a diagnostic: the README's calibration accuracy).
#[test]
#[ignore = "diagnostic: --ignored --nocapture"]
fn calibration_set_under_the_defaults() {
    print(&outcomes(CALIBRATION, &Thresholds::default()), "calibration set (seeds 0-59), defaults");
    println!("one loading stage: {:.1} %", 100.0 * loading_stage_accuracy(CALIBRATION, &Thresholds::default()));
    let (not_iii, ii) = spike_train_accuracy(CALIBRATION, &Thresholds::default());
    println!("spike trains: {:.1} % not III, {:.1} % II", 100.0 * not_iii, 100.0 * ii);
    let mut spike_slips: Vec<f64> = CALIBRATION.map(|seed| median_slip_samples(&classify(&families::spike_train(seed).signal, &Thresholds::default()))).collect();
    spike_slips.sort_by(f64::total_cmp);
    println!("spike trains: median slip samples {:?}", spike_slips);
    print_short_records(CALIBRATION, &Thresholds::default());
    println!("one cycle: {:.1} % undetermined", 100.0 * one_cycle_accuracy(CALIBRATION, &Thresholds::default()));
    let (v, iv) = spring_rebound_accuracy(CALIBRATION, &Thresholds::default());
    println!("spring with a rebound: fixed waits {:.1} % V, varying waits {:.1} % IV", 100.0 * v, 100.0 * iv);
    print_confidence_families(CALIBRATION, &Thresholds::default());
    // How far the six outcomes' trends stay below the loading-stage threshold.
    for truth in TRUTHS {
        let most = CALIBRATION.map(|seed| classify(&generate(truth, seed).signal, &Thresholds::default()).loading_trend.value.unwrap_or(0.0)).fold(0.0, f64::max);
        println!("{truth}: largest loading trend {most:.2}");
    }
    let mut slips: Vec<(f64, &str)> = CALIBRATION
        .map(|seed| {
            let l = generate(Region::III, seed);
            (median_slip_samples(&classify(&l.signal, &Thresholds::default())), l.family)
        })
        .collect();
    slips.sort_by(|a, b| a.0.total_cmp(&b.0));
    println!("III: median slip samples, smallest ten: {:?}", &slips[..10]);
}

/// Per-cycle shape distances of one family signal (a diagnostic): DIAG=IV:11.
#[test]
#[ignore = "diagnostic: DIAG=IV:11 --ignored --nocapture"]
fn cycle_distances_of_one_signal() {
    let Ok(d) = std::env::var("DIAG") else { return };
    let (t, seed) = d.split_once(':').unwrap();
    let truth = TRUTHS.into_iter().find(|r| r.name() == t).unwrap();
    let l = generate(truth, seed.parse().unwrap());
    let r = classify(&l.signal, &Thresholds::default());
    let x = &r.detail.denoised;
    let ev = &r.detail.events;
    let shapes = slipmap_classify::features::cycle_shapes(x, ev);
    let dist = slipmap_classify::features::shape_distances(&shapes);
    println!("{} {} spread {:?} noise {:.3e} raw {:.3e} half {}", l.family, r.region, r.shape_spread.value, r.noise_floor, r.raw_noise_floor, r.filter_half_width);
    let m = shapes[0].len();
    let mean: Vec<f64> = (0..m).map(|k| shapes.iter().map(|s| s[k]).sum::<f64>() / shapes.len() as f64).collect();
    let worst = dist.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap().0;
    println!("mean  {:?}", mean.iter().map(|v| (v * 100.0).round() as i64).collect::<Vec<_>>());
    println!("worst {:?}", shapes[worst].iter().map(|v| (v * 100.0).round() as i64).collect::<Vec<_>>());
    for (w, d) in ev.windows(2).zip(&dist) {
        println!("stick {:5} slip {:4} rise {:.4} dist {:.3} rel-noise {:.3}", w[1].peak - w[0].trough, w[1].trough - w[1].peak, x[w[1].peak] - x[w[0].trough], d, r.noise_floor / (x[w[1].peak] - x[w[0].trough]));
    }
}

/// The short-record families (V after an irregular start, III) on the evaluation seeds (a
/// diagnostic: the README's numbers).
#[test]
#[ignore = "diagnostic: --ignored --nocapture"]
fn short_records_on_the_evaluation_seeds() {
    print_short_records(EVALUATION, &Thresholds::default());
}

/// Slip sharpness of the III, III short, IV and spike-train families on the calibration seeds (a
/// diagnostic for defect e).
#[test]
#[ignore = "diagnostic: --ignored --nocapture"]
fn slip_durations_by_family() {
    let th = Thresholds::default();
    let stats = |l: families::Labelled| -> (f64, f64, &'static str, Region) {
        let r = classify(&l.signal, &th);
        let sign = if r.slip_direction == "rising" { -1.0 } else { 1.0 };
        let x: Vec<f64> = r.detail.denoised.iter().map(|v| sign * v).collect();
        let mut d: Vec<f64> = r.detail.events.iter().filter_map(|e| {
            let drop = x[e.peak] - x[e.trough];
            if drop <= 0.0 { return None; }
            let cross = |level: f64| -> Option<f64> {
                (e.peak..e.trough).find(|&k| x[k] >= level && x[k + 1] < level).map(|k| k as f64 + (x[k] - level) / (x[k] - x[k + 1]))
            };
            Some(cross(x[e.trough] + 0.1 * drop)? - cross(x[e.peak] - 0.1 * drop)?)
        }).collect();
        d.sort_by(f64::total_cmp);
        let st: Vec<f64> = r.detail.stages.iter().map(|s| (s.end - s.start) as f64).collect();
        let med = slipmap_classify::features::quantile(&d, 0.5);
        (med, med / slipmap_classify::features::quantile(&st, 0.5), l.family, r.region)
    };
    let mut rows: Vec<(f64, f64, &str, Region)> = Vec::new();
    for seed in CALIBRATION {
        rows.push(stats(generate(Region::III, seed)));
        rows.push(stats(families::short_record(Region::III, seed, false)));
        rows.push(stats(families::spike_train(seed)));
        rows.push(stats(generate(Region::IV, seed)));
    }
    let mut fams: Vec<&str> = rows.iter().map(|r| r.2).collect();
    fams.sort();
    fams.dedup();
    for f in fams {
        let mut a: Vec<(f64, f64, Region)> = rows.iter().filter(|r| r.2 == f).map(|r| (r.0, r.1, r.3)).collect();
        a.sort_by(|p, q| p.0.total_cmp(&q.0));
        println!("{f}: slip 10-90 % {:?}", a.iter().map(|v| format!("{:.1}/{:.2}/{}", v.0, v.1, v.2)).collect::<Vec<_>>());
    }
}

/// The one-cycle and modulated-oscillation families on `seeds`: labels, with how many at
/// confidence ≥ 0.9, and for each label given the period estimates.
fn print_confidence_families(seeds: std::ops::Range<u64>, th: &Thresholds) {
    for (name, make) in [("one cycle", families::one_cycle as fn(u64) -> families::Labelled), ("modulated oscillation", families::modulated_oscillation)] {
        let mut rows: Vec<(Region, f64, Option<f64>, Option<f64>, f64)> = Vec::new();
        for seed in seeds.clone() {
            let r = classify(&make(seed).signal, th);
            let iv: Vec<f64> = r.detail.events.windows(2).map(|w| (w[1].peak - w[0].peak) as f64).collect();
            rows.push((r.region, r.confidence, r.detail.periodicity.as_ref().map(|p| p.period), r.detail.periodicity.as_ref().map(|p| p.at_period), slipmap_classify::features::quantile(&iv, 0.5)));
        }
        let mut counts: Vec<(Region, usize, usize)> = Vec::new();
        for reg in Region::OUTCOMES.into_iter().chain([Region::Undetermined]) {
            let of: Vec<_> = rows.iter().filter(|r| r.0 == reg).collect();
            if !of.is_empty() {
                counts.push((reg, of.len(), of.iter().filter(|r| r.1 >= 0.9).count()));
            }
        }
        println!("{name}: (label, count, at >= 0.9) {counts:?}");
        for r in rows.iter().filter(|r| r.0 != Region::Undetermined).take(12) {
            println!("   {} {:.2} acf period {:?} at {:?} median interval {:.1}", r.0, r.1, r.2.map(|p| (p * 10.0).round() / 10.0), r.3.map(|a| (a * 100.0).round() / 100.0), r.4);
        }
    }
}

/// The confidence families (one cycle; a fast oscillation of slowly varying amplitude) on the
/// calibration seeds (a diagnostic).
#[test]
#[ignore = "diagnostic: --ignored --nocapture"]
fn confidence_families_on_the_calibration_seeds() {
    print_confidence_families(CALIBRATION, &Thresholds::default());
}

/// The diagnostic families with their truths (short records, one cycle, spike trains, the
/// modulated oscillation), for the reliability of the confidence beyond the six outcomes' families.
fn diagnostic_outcomes(seeds: std::ops::Range<u64>, th: &Thresholds) -> Vec<Outcome> {
    type Make = Box<dyn Fn(u64) -> families::Labelled + Send + Sync>;
    let makers: Vec<(Region, Make)> = vec![
        (Region::V, Box::new(|s| families::short_record(Region::V, s, false))),
        (Region::V, Box::new(|s| families::short_record(Region::V, s, true))),
        (Region::III, Box::new(|s| families::short_record(Region::III, s, false))),
        (Region::Undetermined, Box::new(families::one_cycle)),
        (Region::II, Box::new(families::spike_train)),
        (Region::V, Box::new(families::modulated_oscillation)),
    ];
    std::thread::scope(|sc| {
        let jobs: Vec<_> = makers
            .iter()
            .map(|(truth, make)| {
                let seeds = seeds.clone();
                sc.spawn(move || {
                    seeds
                        .map(|seed| {
                            let l = make(seed);
                            let r = classify(&l.signal, th);
                            Outcome { truth: *truth, got: r.region, confidence: r.confidence, family: l.family, seed }
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        jobs.into_iter().flat_map(|j| j.join().unwrap()).collect()
    })
}

/// Prints the reliability table of `o` and, per family, the labels at ≥ 0.9 and how many are right.
fn print_reliability(o: &[Outcome], title: &str) {
    println!("{title}\n| confidence | labels | right | observed accuracy |\n|---|---|---|---|");
    for (lo, n, right) in reliability(o) {
        if n > 0 {
            println!("| {lo:.1}–{:.1} | {n} | {right} | {:.2} |", lo + 0.1, right as f64 / n as f64);
        }
    }
    let mut fams: Vec<&str> = o.iter().map(|x| x.family).collect();
    fams.sort();
    fams.dedup();
    for f in fams {
        let sure: Vec<&Outcome> = o.iter().filter(|x| x.family == f && x.got != Region::Undetermined && x.confidence >= 0.9).collect();
        let right = sure.iter().filter(|x| x.got == x.truth).count();
        let of = o.iter().filter(|x| x.family == f).count();
        println!("{f}: {of} signals, {} right, {} at >= 0.9 of which {right} right", o.iter().filter(|x| x.family == f && x.got == x.truth).count(), sure.len());
    }
}

/// Reliability of the confidence on the diagnostic families, calibration seeds (a diagnostic).
#[test]
#[ignore = "diagnostic: --ignored --nocapture"]
fn reliability_of_the_diagnostic_families() {
    let seeds = if std::env::var("EVALUATION").is_ok() { EVALUATION } else { CALIBRATION };
    print_reliability(&diagnostic_outcomes(seeds, &Thresholds::default()), "diagnostic families");
}

/// The rounded-oscillation family (truth III, `families::rounded_oscillation`) on the calibration
/// and the evaluation seeds: the labels given (a diagnostic of the gallery's III disagreements).
#[test]
#[ignore = "diagnostic: --ignored --nocapture"]
fn rounded_oscillations_by_label() {
    let th = Thresholds::default();
    for (name, seeds) in [("calibration", CALIBRATION), ("evaluation", EVALUATION)] {
        let got: Vec<(Region, f64, f64)> = seeds
            .map(|s| classify(&families::rounded_oscillation(s).signal, &th))
            .map(|r| (r.region, r.confidence, r.curved_fraction.value.unwrap_or(f64::NAN)))
            .collect();
        let mut counts = Vec::new();
        for reg in Region::OUTCOMES.into_iter().chain([Region::Undetermined]) {
            let of: Vec<_> = got.iter().filter(|g| g.0 == reg).collect();
            if !of.is_empty() {
                counts.push(format!("{reg} {} ({} at >= 0.9)", of.len(), of.iter().filter(|g| g.1 >= 0.9).count()));
            }
        }
        let mut frac: Vec<f64> = got.iter().map(|g| g.2).filter(|f| f.is_finite()).collect();
        frac.sort_by(f64::total_cmp);
        println!("rounded oscillation, {name} seeds: {}; curved stick stages, median share {:.2}", counts.join(", "), slipmap_classify::features::quantile(&frac, 0.5));
    }
}

/// Evaluation-seed signals of one truth not given it, with the reason (a diagnostic): DIAG_TRUTH=II.
#[test]
#[ignore = "diagnostic: DIAG_TRUTH=II --ignored --nocapture"]
fn list_misclassified_evaluation_signals_of_one_truth() {
    let Ok(t) = std::env::var("DIAG_TRUTH") else { return };
    let truth = TRUTHS.into_iter().find(|r| r.name() == t).unwrap();
    for seed in EVALUATION {
        let l = generate(truth, seed);
        let r = classify(&l.signal, &Thresholds::default());
        if r.region != truth {
            println!("{truth} seed {seed} [{}] -> {} ({:.2}): {}", l.family, r.region, r.confidence, r.reason);
        }
    }
}

/// Seeds for diagnosing a failure mode (classifier 2.10): disjoint from the calibration and the
/// evaluation seeds, so a mechanism can be looked for on many instances without reading the
/// evaluation set's misses.
const DIAGNOSTIC: std::ops::Range<u64> = 2000..2300;

/// Signals of one truth not given it on the diagnostic seeds, with their cut-at-slips numbers (a
/// diagnostic): DIAG_TRUTH=IV.
#[test]
#[ignore = "diagnostic: DIAG_TRUTH=IV --ignored --nocapture"]
fn list_misclassified_diagnostic_signals_of_one_truth() {
    let Ok(t) = std::env::var("DIAG_TRUTH") else { return };
    let truth = TRUTHS.into_iter().find(|r| r.name() == t).unwrap();
    let th = Thresholds::default();
    let mut wrong = 0;
    for seed in DIAGNOSTIC {
        let l = generate(truth, seed);
        let r = classify(&l.signal, &th);
        if r.region != truth {
            wrong += 1;
            println!(
                "{truth} seed {seed} [{}] -> {} ({:.2}): main {} sec {} half {} spread {:?}: {}",
                l.family, r.region, r.confidence, r.events, r.secondary_events, r.filter_half_width, r.shape_spread.value, r.reason
            );
        }
    }
    println!("{truth}: {} of {} right on the diagnostic seeds", DIAGNOSTIC.end - DIAGNOSTIC.start - wrong, DIAGNOSTIC.end - DIAGNOSTIC.start);
}

/// Write one family signal, its denoised form and its main slips to DIAG_OUT (a diagnostic, for
/// plotting): DIAG=IV:2268 DIAG_OUT=/tmp/x.
#[test]
#[ignore = "diagnostic: DIAG=IV:2268 DIAG_OUT=/tmp/x --ignored --nocapture"]
fn dump_one_signal() {
    let (Ok(d), Ok(out)) = (std::env::var("DIAG"), std::env::var("DIAG_OUT")) else { return };
    let (t, seed) = d.split_once(':').unwrap();
    let truth = TRUTHS.into_iter().find(|r| r.name() == t).unwrap();
    let l = generate(truth, seed.parse().unwrap());
    let r = classify(&l.signal, &Thresholds::default());
    let mut s = String::from("k,raw,denoised\n");
    for (k, (a, b)) in l.signal.values.iter().zip(&r.detail.denoised).enumerate() {
        s += &format!("{k},{a},{b}\n");
    }
    std::fs::write(format!("{out}.csv"), s).unwrap();
    let ev: String = r.detail.events.iter().map(|e| format!("{},{}\n", e.peak, e.trough)).collect();
    std::fs::write(format!("{out}.events"), ev).unwrap();
    println!("line {:?}", r.narrow_line);
    println!("{} -> {} ({:.2}) noise {:.3e} raw {:.3e} half {} slip_dir {} dropped {}: {}", l.family, r.region, r.confidence, r.noise_floor, r.raw_noise_floor, r.filter_half_width, r.slip_direction, r.stationarity.dropped_samples, r.reason);
}

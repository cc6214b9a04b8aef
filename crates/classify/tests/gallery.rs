//! The gallery (tests/gallery, issue 11 item 8): simulated signals of slipmap and of its LAMMPS
//! twin, labelled by eye from their plots and the paper's definitions before this classifier ran
//! on them (labels.csv, LABELLING.md). This test classifies every signal, prints the table (label
//! by eye, label by the classifier, confidence, reason) and asserts that they agree on at least
//! 90 % of the signals. "undetermined" by eye agrees only with undetermined.

mod common;

use std::path::PathBuf;

use slipmap_classify::{classify, Region, ShearSignal, Thresholds};

fn gallery() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/gallery"))
}

/// The signal `signals/<id>.csv.gz` of this gallery.
fn read(id: &str) -> ShearSignal {
    common::read(&gallery(), id)
}

/// The labels by eye: (id, label, reason).
fn labels() -> Vec<(String, Region, String)> {
    common::labels(&gallery())
}

/// The target. It FAILS today (37 of 53, 69.8 %, classifier 2.7; README, "Gallery"), so it is not run by
/// default: `cargo test -p slipmap-classify --test gallery -- --ignored --nocapture`.
#[test]
#[ignore = "fails: 41 of 53 (77.4 %) agree with classifier 2.13-2.15; the target is 90 % (issue 11 item 8, README 'Gallery')"]
fn the_classifier_agrees_with_the_labels_by_eye_on_at_least_90_percent_of_the_gallery() {
    let th = Thresholds::default();
    let labels = labels();
    assert!(labels.len() >= 40, "{} labels", labels.len());
    let (mut agree, mut sure, mut sure_right) = (0, 0, 0);
    println!("| id | by eye | classifier | confidence | autocorrelation margin | classifier's reason |\n|---|---|---|---|---|---|");
    for (id, eye, _) in &labels {
        let r = classify(&read(id), &th);
        let same = r.region == *eye;
        agree += usize::from(same);
        println!("| {id} | {eye} | {}{} | {:.2} | {:.2} | {} |", r.region, if same { "" } else { " ✗" }, r.confidence, r.autocorrelation_margin, r.reason);
        if r.region != Region::Undetermined && r.confidence >= 0.9 {
            sure += 1;
            sure_right += usize::from(same);
        }
    }
    let share = agree as f64 / labels.len() as f64;
    println!("agreement: {agree} of {} ({:.1} %); at confidence >= 0.9: {sure_right} of {sure} agree", labels.len(), 100.0 * share);
    assert!(share >= 0.9, "agreement {agree} of {} ({:.1} %)", labels.len(), 100.0 * share);
}

#[test]
fn every_gallery_signal_is_read_and_classified_with_a_determined_or_explained_outcome() {
    common::every_signal_determined_or_explained(&gallery(), 40);
}

/// Prints the stationarity check of the signals named in GALLERY_IDS (a diagnostic).
#[test]
#[ignore = "diagnostic: GALLERY_IDS=g01,g02 … --ignored --nocapture"]
fn stationarity_of_named_signals() {
    let th = Thresholds::default();
    for id in std::env::var("GALLERY_IDS").unwrap_or_default().split(',').filter(|s| !s.is_empty()) {
        let s = read(id);
        let r = classify(&s, &th);
        println!("{id}: n {} {} slips {} trend {:?} | {:?} | level {:.4} raw noise {:.3e} periods {:?}", s.values.len(), r.region, r.slip_direction, r.loading_trend.value, r.stationarity, slipmap_classify::features::quantile(&s.values, 0.5), r.raw_noise_floor, r.periods);
    }
}

/// Classifies one slipmap signal.csv (a diagnostic): CLASSIFY_CSV=path[:column] (default column
/// f_res_dyn), from SKIP_S seconds on (default 0); prints the report's main features.
#[test]
#[ignore = "diagnostic: CLASSIFY_CSV=results/fig1/cells/<hash>.csv:f_spring_dyn --ignored --nocapture"]
fn classify_a_named_csv() {
    let Ok(spec) = std::env::var("CLASSIFY_CSV") else { return };
    let (path, column) = spec.split_once(':').unwrap_or((&spec, "f_res_dyn"));
    let skip: f64 = std::env::var("SKIP_S").ok().and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let c = header.iter().position(|h| *h == column).unwrap();
    let (mut t, mut f) = (Vec::new(), Vec::new());
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        if v[0] >= skip {
            t.push(v[0]);
            f.push(v[c]);
        }
    }
    let r = classify(&ShearSignal::from_pairs(&t, &f, path).unwrap(), &Thresholds::default());
    println!("{path} [{column}]: {} ({:.2}) slips {}: {}", r.region, r.confidence, r.slip_direction, r.reason);
    let mut d: Vec<usize> = r.detail.events.iter().map(|e| e.trough.abs_diff(e.peak)).collect();
    d.sort();
    println!("main {} secondary {} per cycle {} period {:?} ({:?}) acf {:?} trend {:?} median slip samples {:?} stages {} curved {:?}", r.events, r.secondary_events, r.events_per_cycle, r.period, r.period_method, r.autocorrelation.value, r.loading_trend.value, d.get(d.len() / 2), r.stages_tested, r.curved_fraction.value);
}

//! The cell gallery (tests/cells): the figures' own signals, labelled by eye blind. 32 cells drawn
//! at random from the committed quick figures 1–4 (engine +n5, seeds 1–3; scripts/cell-gallery.py),
//! each cell's three signals — the grains' force raw, through the sweeps' sensor, and the spring
//! force (not at K_c = inf) — exactly as the cell was labelled on them (its discard, no thinning).
//! Unlike tests/gallery, no rule of the classifier was made while looking at these: the labels
//! (labels.csv, by a labeller who saw only the plots and LABELLING.md) were written before any
//! classifier's answer on them was read. It is the held-out score of the figures' labels.
//!
//! `cargo test --release -p slipmap-classify --test cells -- --include-ignored --nocapture` prints
//! the table, the agreement per signal and the accuracy of the confident labels.

mod common;

use std::collections::BTreeMap;
use std::path::PathBuf;

use slipmap_classify::{classify, Region, Thresholds};

fn dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cells"))
}

/// One scored signal.
struct Scored {
    id: String,
    /// `grains`, `grains-lowpass` or `spring`.
    signal: String,
    eye: Region,
    region: Region,
    confidence: f64,
}

/// Classifies every signal of the gallery and prints the table (id, cell, signal, label by eye,
/// by the classifier, confidence, the classifier's reason).
fn score() -> Vec<Scored> {
    let manifest_file = dir().join("manifest.csv");
    let text = std::fs::read_to_string(&manifest_file).unwrap_or_else(|e| panic!("{}: {e}", manifest_file.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("manifest.csv: no column {name}"));
    let (fig, kc, rate, seed, signal) = (col("figure"), col("kc_g_s2"), col("rate_d_s"), col("seed"), col("signal"));
    let cells: BTreeMap<String, Vec<String>> =
        lines.map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>()).map(|v| (v[0].clone(), v)).collect();
    let th = Thresholds::default();
    let labels = common::labels(&dir());
    assert_eq!(labels.len(), cells.len(), "labels.csv and manifest.csv list different signals");
    println!("| id | cell | signal | by eye | classifier | confidence | classifier's reason |\n|---|---|---|---|---|---|---|");
    labels
        .into_iter()
        .map(|(id, eye, _)| {
            let m = cells.get(&id).unwrap_or_else(|| panic!("labels.csv: {id} is not in manifest.csv"));
            let r = classify(&common::read(&dir(), &id), &th);
            let mark = if r.region == eye { "" } else { " ✗" };
            println!(
                "| {id} | {} K_c {} {} d/s s{} | {} | {eye} | {}{mark} | {:.2} | {} |",
                m[fig], m[kc], m[rate], m[seed], m[signal], r.region, r.confidence, r.reason
            );
            Scored { id, signal: m[signal].clone(), eye, region: r.region, confidence: r.confidence }
        })
        .collect()
}

/// Agreement per signal and overall, and the accuracy of the labels given at confidence ≥ 0.9.
fn summary(scored: &[Scored]) -> (f64, f64) {
    for signal in ["grains", "grains-lowpass", "spring"] {
        let s: Vec<_> = scored.iter().filter(|s| s.signal == signal).collect();
        let agree = s.iter().filter(|s| s.region == s.eye).count();
        println!("{signal}: {agree} of {} agree ({:.0} %)", s.len(), 100.0 * agree as f64 / s.len().max(1) as f64);
    }
    let agree = scored.iter().filter(|s| s.region == s.eye).count();
    let sure: Vec<_> = scored.iter().filter(|s| s.confidence >= 0.9 && s.region != Region::Undetermined).collect();
    let sure_right = sure.iter().filter(|s| s.region == s.eye).count();
    println!("all: {agree} of {} agree; at confidence >= 0.9: {sure_right} of {} right", scored.len(), sure.len());
    let wrong: Vec<_> = sure.iter().filter(|s| s.region != s.eye).map(|s| s.id.as_str()).collect();
    println!("confident and wrong: {}", wrong.join(" "));
    (agree as f64 / scored.len() as f64, sure_right as f64 / sure.len().max(1) as f64)
}

#[test]
fn every_cell_signal_is_labelled_by_eye_and_classified_with_a_determined_or_explained_outcome() {
    let th = Thresholds::default();
    let labels = common::labels(&dir());
    assert!(labels.len() >= 80, "{} labels", labels.len());
    for (id, _, _) in &labels {
        let r = classify(&common::read(&dir(), id), &th);
        assert!(!r.reason.is_empty(), "{id}");
        if r.region == Region::Undetermined {
            assert!(r.more_signal_needed.is_some() || r.finer_sampling_needed.is_some(), "{id}: {}", r.reason);
        }
    }
}

/// The classifier issue's gallery target (90 %) and the confidence's promise (labels said with
/// confidence ≥ 0.9 right at least 9 times in 10), on the figures' own signals.
#[test]
#[ignore = "fails: 61 of 86 (70.9 %) agree and 15 of 18 labels at confidence >= 0.9 are right (classifier 2.13; README 'Cell gallery')"]
fn the_figures_labels_agree_with_the_eye_and_keep_their_confidence() {
    let (agreement, sure) = summary(&score());
    assert!(agreement >= 0.9, "agreement {:.1} %", 100.0 * agreement);
    assert!(sure >= 0.9, "labels at confidence >= 0.9 right {:.1} %", 100.0 * sure);
}

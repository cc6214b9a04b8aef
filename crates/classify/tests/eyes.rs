//! Two pairs of eyes (issue 11 items 6 and 8): every by-eye gallery (tests/gallery, tests/cells,
//! tests/simcal, and since session 17 tests/fullcells, tests/fullcal) was labelled a second time,
//! from the same plots and the same LABELLING.md, by a second labeller who saw neither the first labeller's labels nor any classifier's answer
//! (`labels-second.csv`; README, "Two labellers"). Both are helper agents of one kind with one
//! brief, so their agreement says how firmly the definitions and the plots fix a label. The first
//! labels stay the galleries' labels; the second say how far the eye agrees with itself, which
//! bounds what agreement with one labeller can mean, and pick out the signals both eyes read alike.
//!
//! `cargo test --release -p slipmap-classify --test eyes -- --include-ignored --nocapture` prints,
//! per gallery, the labellers' agreement and Cohen's κ, their confusion, and the classifier's
//! agreement with each labeller and with the signals on which both agree.

mod common;

use std::collections::BTreeMap;
use std::path::PathBuf;

use slipmap_classify::{classify, Region, Thresholds};

/// The galleries and how many signals each holds.
const GALLERIES: [(&str, usize); 5] = [("gallery", 53), ("cells", 86), ("simcal", 87), ("fullcells", 86), ("fullcal", 87)];

/// The outcomes in the order the confusion tables use.
const OUTCOMES: [Region; 7] = [Region::I, Region::II, Region::III, Region::IV, Region::V, Region::Steady, Region::Undetermined];

fn dir(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests")).join(name)
}

/// (id, first label, second label), in id order (`common::both_labels`).
fn both(name: &str) -> Vec<(String, Region, Region)> {
    common::both_labels(&dir(name))
}

fn index(r: Region) -> usize {
    OUTCOMES.iter().position(|o| *o == r).expect("every outcome is in OUTCOMES")
}

/// Cohen's κ of two labellings: (p_o − p_e) / (1 − p_e), p_e from the two labellers' own shares.
fn kappa(pairs: &[(Region, Region)]) -> f64 {
    let n = pairs.len() as f64;
    let (mut a, mut b) = ([0.0; 7], [0.0; 7]);
    for &(x, y) in pairs {
        a[index(x)] += 1.0;
        b[index(y)] += 1.0;
    }
    let po = pairs.iter().filter(|(x, y)| x == y).count() as f64 / n;
    let pe: f64 = a.iter().zip(&b).map(|(x, y)| x / n * y / n).sum();
    (po - pe) / (1.0 - pe)
}

#[test]
fn both_labellers_labelled_every_signal_of_every_gallery_once() {
    for (name, n) in GALLERIES {
        assert_eq!(both(name).len(), n, "{name}");
    }
}

#[test]
fn kappa_is_one_for_identical_labels_and_zero_for_independent_ones() {
    let same = [(Region::I, Region::I), (Region::II, Region::II), (Region::V, Region::V)];
    assert!((kappa(&same) - 1.0).abs() < 1e-12);
    // Each labeller half I, half II, crossed evenly: agreement 1/2 is what chance gives.
    let chance = [(Region::I, Region::I), (Region::I, Region::II), (Region::II, Region::I), (Region::II, Region::II)];
    assert!(kappa(&chance).abs() < 1e-12);
}

/// Each signal's kind from the gallery's manifest: the `signal` column (grains, grains-lowpass,
/// spring) of the cell galleries, `force_column` of the simulated gallery.
fn kinds(name: &str) -> BTreeMap<String, String> {
    let file = dir(name).join("manifest.csv");
    let text = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |c: &str| header.iter().position(|h| *h == c);
    let kind = col("signal").or(col("force_column")).unwrap_or_else(|| panic!("{}: no column signal or force_column", file.display()));
    lines.filter(|l| !l.trim().is_empty()).map(|l| l.split(',').collect::<Vec<_>>()).map(|v| (v[0].to_string(), v[kind].to_string())).collect()
}

/// One signal: its kind, the two labels by eye, the classifier's label and confidence.
struct Row {
    kind: String,
    first: Region,
    second: Region,
    region: Region,
    confidence: f64,
}

/// One line of the report's table, over `rows`.
fn line(what: &str, rows: &[&Row]) -> String {
    let n = rows.len();
    let eyes: Vec<(Region, Region)> = rows.iter().map(|r| (r.first, r.second)).collect();
    let agree = eyes.iter().filter(|(a, b)| a == b).count();
    let decided: Vec<_> = eyes.iter().filter(|(a, b)| *a != Region::Undetermined && *b != Region::Undetermined).collect();
    let decided_agree = decided.iter().filter(|(a, b)| a == b).count();
    let consensus: Vec<_> = rows.iter().filter(|r| r.first == r.second).collect();
    let sure: Vec<_> = consensus.iter().filter(|r| r.region != Region::Undetermined && r.confidence >= 0.9).collect();
    let pct = |k: usize, of: usize| format!("{k} of {of} ({:.0} %)", 100.0 * k as f64 / of.max(1) as f64);
    format!(
        "| {what} | {n} | {} | {:.2} | {} | {} | {} | {} | {} |",
        pct(agree, n),
        kappa(&eyes),
        pct(decided_agree, decided.len()),
        pct(rows.iter().filter(|r| r.region == r.first).count(), n),
        pct(rows.iter().filter(|r| r.region == r.second).count(), n),
        pct(consensus.iter().filter(|r| r.region == r.first).count(), consensus.len()),
        pct(sure.iter().filter(|r| r.region == r.first).count(), sure.len())
    )
}

/// The report (a diagnostic: it classifies every signal, so it is meant for a release build).
#[test]
#[ignore = "report: cargo test --release -p slipmap-classify --test eyes -- --include-ignored --nocapture"]
fn two_labellers_and_the_classifier() {
    let th = Thresholds::default();
    println!("| gallery | signals | eyes agree | κ | both decided, agree | classifier = first | classifier = second | classifier on the signals both eyes agree on | at confidence ≥ 0.9 right there |");
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut details = Vec::new();
    for (name, _) in GALLERIES {
        let kinds = kinds(name);
        let mut confusion = [[0usize; 7]; 7];
        let (mut split, mut missed) = (Vec::new(), Vec::new());
        let rows: Vec<Row> = both(name)
            .into_iter()
            .map(|(id, first, second)| {
                confusion[index(first)][index(second)] += 1;
                let r = classify(&common::read(&dir(name), &id), &th);
                if first != second {
                    split.push(format!("{id} {first}/{second} (classifier {} {:.2})", r.region, r.confidence));
                } else if r.region != first {
                    missed.push(format!("{id} {first} (classifier {} {:.2})", r.region, r.confidence));
                }
                let kind = kinds.get(&id).unwrap_or_else(|| panic!("{name}/manifest.csv: no {id}")).clone();
                Row { kind, first, second, region: r.region, confidence: r.confidence }
            })
            .collect();
        println!("{}", line(name, &rows.iter().collect::<Vec<_>>()));
        let mut kinds: Vec<&String> = rows.iter().map(|r| &r.kind).collect();
        kinds.sort();
        kinds.dedup();
        for k in kinds {
            println!("{}", line(&format!("{name}: {k}"), &rows.iter().filter(|r| &r.kind == k).collect::<Vec<_>>()));
        }
        details.push((name, confusion, split, missed));
    }
    for (name, confusion, split, missed) in details {
        println!("\n{name}: rows the first labeller, columns the second ({})", OUTCOMES.map(|o| o.to_string()).join(", "));
        for (o, row) in OUTCOMES.iter().zip(confusion) {
            println!("  {o:>12}: {}", row.map(|k| format!("{k:>3}")).join(""));
        }
        println!("  the eyes differ on: {}", split.join("; "));
        println!("  both eyes agree and the classifier does not: {}", missed.join("; "));
    }
}

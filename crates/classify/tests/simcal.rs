//! The simulated-signal calibration gallery (tests/simcal, issue 11: a confidence that is a
//! promise on simulated signals): 87 signals of the figures' own quick cells — the grains' force
//! raw, the same through the sweeps' sensor low-pass, the spring force — of a regeneration with
//! seeds 11–13 disjoint from the figures' (`scripts/cell-gallery.py pack /work/r-b10 OUT --seeds
//! 11-13 --sample-seed 20261216`), labelled by eye from their plots blind (labels.csv,
//! LABELLING.md) and committed before any classifier ran on them. It is a CALIBRATION set for the
//! confidence (what a stated confidence means on simulated signals), not a held-out score: the
//! held-out cell gallery is tests/cells.
//!
//! The test prints every signal (label by eye, the classifier's, its confidence and the
//! autocorrelation margin in it, the reason), the agreement per signal kind, the reliability table
//! (stated confidence against observed accuracy) and asserts the calibrated promise (README,
//! "Simulated calibration gallery"). "undetermined" by eye agrees only with undetermined.

mod common;

use std::collections::HashMap;
use std::path::PathBuf;

use slipmap_classify::{classify, Region, Report, Thresholds, CONFIDENCE_CALIBRATION};

fn simcal() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/simcal"))
}

fn gallery() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/gallery"))
}

/// The manifest's `signal` column per id (grains, grains-lowpass, spring).
fn kinds() -> HashMap<String, String> {
    let file = simcal().join("manifest.csv");
    let text = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (id, kind) = (header.iter().position(|h| *h == "id").unwrap(), header.iter().position(|h| *h == "signal").unwrap());
    lines.filter(|l| !l.trim().is_empty()).map(|l| l.split(',').collect::<Vec<_>>()).map(|v| (v[id].to_string(), v[kind].to_string())).collect()
}

/// One signal: id, its kind, the label by eye and the classifier's report.
struct Row {
    id: String,
    kind: String,
    eye: Region,
    report: Report,
}

fn rows() -> Vec<Row> {
    let kinds = kinds();
    let labels = common::labels(&simcal());
    assert_eq!(labels.len(), 87, "labels");
    classified(&simcal(), labels, &kinds)
}

/// The gallery's signals (tests/gallery), kind "gallery".
fn gallery_rows() -> Vec<Row> {
    let labels = common::labels(&gallery());
    let kinds = labels.iter().map(|l| (l.0.clone(), "gallery".to_string())).collect();
    classified(&gallery(), labels, &kinds)
}

/// Classify the labelled signals of `dir`.
fn classified(dir: &std::path::Path, labels: Vec<(String, Region, String)>, kinds: &HashMap<String, String>) -> Vec<Row> {
    let th = Thresholds::default();
    // Four threads; the result does not depend on the scheduling.
    let chunks: Vec<Vec<(String, Region, String)>> = labels.chunks(labels.len().div_ceil(4)).map(|c| c.to_vec()).collect();
    std::thread::scope(|s| {
        let jobs: Vec<_> = chunks
            .iter()
            .map(|chunk| {
                let th = &th;
                s.spawn(move || {
                    chunk
                        .iter()
                        .map(|(id, eye, _)| Row { id: id.clone(), kind: kinds[id].clone(), eye: *eye, report: classify(&common::read(dir, id), th) })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        jobs.into_iter().flat_map(|j| j.join().unwrap()).collect()
    })
}

/// (labels, right) among determined labels at confidence ≥ `sure`.
fn sure_right(rows: &[Row], sure: f64, confidence: impl Fn(&Report) -> f64) -> (usize, usize) {
    let of: Vec<&Row> = rows.iter().filter(|r| r.report.region != Region::Undetermined && confidence(&r.report) >= sure).collect();
    (of.len(), of.iter().filter(|r| r.report.region == r.eye).count())
}

/// Prints the table and the summaries; asserts what the confidence promises on these simulated
/// signals (README, "Simulated calibration gallery"): of the labels given at confidence ≥ 0.9, at
/// least 92 % agree with the eye (classifier 2.9, the calibrated confidence: 12 of 13; 2.8: 15 of
/// 18; 2.7: 14 of 17; 2.6, the cells' stored labels: 15 of 28). Since 2.9 the confidence is fitted
/// on this gallery and tests/gallery together (see the test below), so this is a calibration
/// score, not a held-out one.
#[test]
fn simulated_calibration_gallery_agreement_and_the_reliability_of_sure_labels() {
    let rows = rows();
    println!("| id | signal | by eye | classifier | confidence | stability | autocorrelation margin | autocorrelation at the period (periods) | classifier's reason |\n|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let same = r.report.region == r.eye;
        println!(
            "| {} | {} | {} | {}{} | {:.2} | {:.4} | {:.2} | {} | {} |",
            r.id,
            r.kind,
            r.eye,
            r.report.region,
            if same { "" } else { " ✗" },
            r.report.confidence,
            r.report.stability,
            r.report.autocorrelation_margin,
            match (r.report.detail.periodicity.as_ref(), r.report.detail.periodicity.as_ref().map(|p| r.report.samples as f64 / p.period)) {
                (Some(p), Some(k)) => format!("{:.2} ({k:.1})", p.at_period),
                _ => "none".into(),
            },
            r.report.reason
        );
    }
    let agree = |of: &[&Row]| of.iter().filter(|r| r.report.region == r.eye).count();
    let all: Vec<&Row> = rows.iter().collect();
    println!("\nagreement: {} of {} ({:.1} %)", agree(&all), all.len(), 100.0 * agree(&all) as f64 / all.len() as f64);
    for kind in ["grains", "grains-lowpass", "spring"] {
        let of: Vec<&Row> = rows.iter().filter(|r| r.kind == kind).collect();
        println!("  {kind}: {} of {}", agree(&of), of.len());
    }
    let decided: Vec<&Row> = rows.iter().filter(|r| r.eye != Region::Undetermined).collect();
    println!("  where the eye decided: {} of {}", agree(&decided), decided.len());
    // Confusion: rows by eye, columns the classifier.
    let cols = [Region::I, Region::II, Region::III, Region::IV, Region::V, Region::Steady, Region::Undetermined];
    println!("\nconfusion (rows by eye; columns I II III IV V steady undetermined):");
    for e in cols {
        let line: Vec<String> = cols.iter().map(|c| rows.iter().filter(|r| r.eye == e && r.report.region == *c).count().to_string()).collect();
        println!("  {e}: {}", line.join(" "));
    }
    print_reliability(&rows);
    // Classifier 2.8's confidence (the stability) and 2.6's (without the autocorrelation margin), for comparison.
    let (n1, r1) = sure_right(&rows, 0.9, |r| r.stability);
    let (n0, r0) = sure_right(&rows, 0.9, |r| if r.autocorrelation_margin > 0.0 { r.stability / r.autocorrelation_margin } else { r.stability });
    let (n, right) = sure_right(&rows, 0.9, |r| r.confidence);
    println!("\nat confidence >= 0.9: {right} of {n} agree with the eye (2.8's confidence, the stability: {r1} of {n1}; without the autocorrelation margin: {r0} of {n0})");
    assert!(n > 0, "no label at confidence >= 0.9");
    assert!(right as f64 >= 0.92 * n as f64, "at confidence >= 0.9: {right} of {n} agree with the eye");
}

/// The reliability table of `rows`: stated confidence (bins) against agreement with the eye.
fn print_reliability(rows: &[Row]) {
    let agree = |of: &[&Row]| of.iter().filter(|r| r.report.region == r.eye).count();
    println!("\n| stated confidence | labels | mean stated | agree with the eye | observed |\n|---|---|---|---|---|");
    for (lo, hi) in [(0.0, 0.5), (0.5, 0.7), (0.7, 0.8), (0.8, 0.9), (0.9, 1.01)] {
        let of: Vec<&Row> = rows.iter().filter(|r| r.report.region != Region::Undetermined && r.report.confidence >= lo && r.report.confidence < hi).collect();
        if !of.is_empty() {
            let stated = of.iter().map(|r| r.report.confidence).sum::<f64>() / of.len() as f64;
            println!("| {lo:.1}–{:.1} | {} | {stated:.2} | {} | {:.2} |", hi.min(1.0), of.len(), agree(&of), agree(&of) as f64 / of.len() as f64);
        }
    }
}

/// (labels, agreeing with the eye) per evidence kind of [`CONFIDENCE_CALIBRATION`] (by the
/// stability's dissent), among determined labels.
fn kind_counts(rows: &[&Row]) -> [(usize, usize); 3] {
    let mut c = [(0, 0); 3];
    for r in rows.iter().filter(|r| r.report.region != Region::Undetermined) {
        let dissent = 1.0 - r.report.stability.min(1.0);
        let k = CONFIDENCE_CALIBRATION.iter().position(|(most, _)| dissent <= *most).unwrap_or(2);
        c[k].0 += 1;
        c[k].1 += usize::from(r.report.region == r.eye);
    }
    c
}

/// Labels at ≥ 0.9 and how many agree with the eye, when each evidence kind states the share
/// right in `fit` (a kind `fit` has no label of states 0).
fn scored(fit: &[(usize, usize); 3], on: &[(usize, usize); 3]) -> (usize, usize) {
    (0..3).filter(|&k| fit[k].0 > 0 && fit[k].1 as f64 / fit[k].0 as f64 >= 0.9).fold((0, 0), |(n, r), k| (n + on[k].0, r + on[k].1))
}

/// The confidence's calibration (classifier 2.9) is the two simulated galleries' own: each evidence
/// kind's confidence in `CONFIDENCE_CALIBRATION` is the share of its labels agreeing with the eye on
/// tests/gallery and tests/simcal together (so the constants came from this data); and across them
/// (fitted on one, scored on the other, both ways) the labels at ≥ 0.9 still agree with the eye at
/// least 9 times in 10 (measured: fit on the gallery, simcal 12 of 13; fit on simcal, the gallery
/// 16 of 16). Prints the per-kind counts and the union's reliability table.
#[test]
fn the_confidence_calibration_is_the_simulated_galleries_and_holds_across_them() {
    let (cal, gal) = (rows(), gallery_rows());
    let of = |v: &[Row]| kind_counts(&v.iter().collect::<Vec<_>>());
    let (s, g) = (of(&cal), of(&gal));
    let union: Vec<(usize, usize)> = (0..3).map(|k| (s[k].0 + g[k].0, s[k].1 + g[k].1)).collect();
    println!("evidence kinds (labels, agreeing): simcal {s:?}, gallery {g:?}, both {union:?}");
    for (k, (n, right)) in union.iter().enumerate() {
        assert_eq!(CONFIDENCE_CALIBRATION[k].1, *right as f64 / *n as f64, "kind {k}: {right} of {n}");
    }
    let ((n1, r1), (n2, r2)) = (scored(&g, &s), scored(&s, &g));
    println!("fit on the gallery, scored on simcal: {r1} of {n1} at >= 0.9; fit on simcal, scored on the gallery: {r2} of {n2}");
    assert!(n1 > 0 && r1 as f64 >= 0.9 * n1 as f64, "{r1} of {n1}");
    assert!(n2 > 0 && r2 as f64 >= 0.9 * n2 as f64, "{r2} of {n2}");
    let both: Vec<Row> = cal.into_iter().chain(gal).collect();
    print_reliability(&both);
    let (n, right) = sure_right(&both, 0.9, |r| r.confidence);
    println!("both galleries, at confidence >= 0.9: {right} of {n} agree with the eye");
    assert!(right as f64 >= 0.96 * n as f64, "{right} of {n}");
}

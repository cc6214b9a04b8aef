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

use slipmap_classify::{classify, Region, Report, Thresholds};

fn simcal() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/simcal"))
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
    let th = Thresholds::default();
    let kinds = kinds();
    let labels = common::labels(&simcal());
    assert_eq!(labels.len(), 87, "labels");
    // Four threads; the result does not depend on the scheduling.
    let chunks: Vec<Vec<(String, Region, String)>> = labels.chunks(labels.len().div_ceil(4)).map(|c| c.to_vec()).collect();
    std::thread::scope(|s| {
        let jobs: Vec<_> = chunks
            .iter()
            .map(|chunk| {
                let (th, kinds) = (&th, &kinds);
                s.spawn(move || {
                    chunk
                        .iter()
                        .map(|(id, eye, _)| Row { id: id.clone(), kind: kinds[id].clone(), eye: *eye, report: classify(&common::read(&simcal(), id), th) })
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
/// least 4 in 5 agree with the eye (classifier 2.8: 15 of 18; 2.7: 14 of 17; 2.6, the cells'
/// stored labels: 15 of 28). It is less than the synthetic families' 19 in 20: on the figures' signals a sure label
/// is right four times in five, not nineteen in twenty.
#[test]
fn simulated_calibration_gallery_agreement_and_the_reliability_of_sure_labels() {
    let rows = rows();
    println!("| id | signal | by eye | classifier | confidence | autocorrelation margin | autocorrelation at the period (periods) | classifier's reason |\n|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let same = r.report.region == r.eye;
        println!(
            "| {} | {} | {} | {}{} | {:.2} | {:.2} | {} | {} |",
            r.id,
            r.kind,
            r.eye,
            r.report.region,
            if same { "" } else { " ✗" },
            r.report.confidence,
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
    println!("\n| stated confidence | labels | agree with the eye | observed |\n|---|---|---|---|");
    for b in 0..10 {
        let lo = b as f64 / 10.0;
        let of: Vec<&Row> = rows.iter().filter(|r| r.report.region != Region::Undetermined && r.report.confidence >= lo && (r.report.confidence < lo + 0.1 || b == 9)).collect();
        if !of.is_empty() {
            println!("| {lo:.1}–{:.1} | {} | {} | {:.2} |", lo + 0.1, of.len(), agree(&of), agree(&of) as f64 / of.len() as f64);
        }
    }
    // The confidence without the autocorrelation margin (classifier 2.6's definition), for comparison.
    let (n0, r0) = sure_right(&rows, 0.9, |r| if r.autocorrelation_margin > 0.0 { r.confidence / r.autocorrelation_margin } else { r.confidence });
    let (n, right) = sure_right(&rows, 0.9, |r| r.confidence);
    println!("\nat confidence >= 0.9: {right} of {n} agree with the eye (without the autocorrelation margin: {r0} of {n0})");
    assert!(n > 0, "no label at confidence >= 0.9");
    assert!(right as f64 >= 0.8 * n as f64, "at confidence >= 0.9: {right} of {n} agree with the eye");
}

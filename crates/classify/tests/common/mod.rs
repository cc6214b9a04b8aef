//! What the by-eye galleries (tests/gallery, simcal, cells, fullcells, fullcal) share: reading a
//! stored signal and the labels written by eye, and the cell galleries' scoring.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

use slipmap_classify::{classify, Region, ShearSignal, Thresholds};

/// The signal `dir/signals/<id>.csv.gz` (header `t_s,force_dyn`).
pub fn read(dir: &Path, id: &str) -> ShearSignal {
    let path = dir.join("signals").join(format!("{id}.csv.gz"));
    let mut text = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
        .read_to_string(&mut text)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (mut t, mut f) = (Vec::new(), Vec::new());
    for line in text.lines().skip(1) {
        let mut it = line.split(',').map(|v| v.trim().parse::<f64>().unwrap_or_else(|e| panic!("{}: {line}: {e}", path.display())));
        t.push(it.next().unwrap());
        f.push(it.next().unwrap());
    }
    ShearSignal::from_pairs(&t, &f, &path.display().to_string()).unwrap()
}

/// A label by eye, as labels.csv writes it.
pub fn region(label: &str, file: &Path, id: &str) -> Region {
    match label {
        "I" => Region::I,
        "II" => Region::II,
        "III" => Region::III,
        "IV" => Region::IV,
        "V" => Region::V,
        "steady" => Region::Steady,
        "undetermined" => Region::Undetermined,
        other => panic!("{}: {id}: unknown label {other}", file.display()),
    }
}

/// The labels by eye in `dir/labels.csv`: (id, label, reason).
#[allow(dead_code)] // tests/eyes.rs reads both files through `labels_in`
pub fn labels(dir: &Path) -> Vec<(String, Region, String)> {
    labels_in(dir, "labels.csv")
}

/// The labels by eye in `dir/name` (`labels.csv`, or `labels-second.csv` of the second labeller):
/// (id, label, reason).
#[allow(dead_code)] // not every test file reads the second labeller's file
pub fn labels_in(dir: &Path, name: &str) -> Vec<(String, Region, String)> {
    let file = dir.join(name);
    let text = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (id, rest) = l.split_once(',').unwrap();
            let (label, reason) = rest.split_once(',').unwrap();
            (id.to_string(), region(label, &file, id), reason.trim_matches('"').to_string())
        })
        .collect()
}

/// Both labellers' labels of `dir` (labels.csv, labels-second.csv): (id, first, second), in id
/// order; panics naming the file when a label has no reason, a signal is labelled twice, or the
/// two files do not list the same signals.
#[allow(dead_code)] // read by tests/eyes.rs and the reliability plot of tests/synthetic.rs
pub fn both_labels(dir: &Path) -> Vec<(String, Region, Region)> {
    let once = |file: &str| {
        let mut m = std::collections::BTreeMap::new();
        for (id, label, reason) in labels_in(dir, file) {
            assert!(!reason.trim().is_empty(), "{}/{file}: {id} has no reason", dir.display());
            assert!(m.insert(id.clone(), label).is_none(), "{}/{file}: {id} is labelled twice", dir.display());
        }
        m
    };
    let (first, second) = (once("labels.csv"), once("labels-second.csv"));
    assert_eq!(
        first.keys().collect::<Vec<_>>(),
        second.keys().collect::<Vec<_>>(),
        "{}: labels.csv and labels-second.csv list different signals",
        dir.display()
    );
    first.into_iter().map(|(id, a)| (id.clone(), a, second[&id])).collect()
}

/// One scored signal of a cell gallery (tests/cells, tests/fullcells, tests/fullcal).
#[allow(dead_code)] // only the cell galleries score through it
pub struct Scored {
    pub id: String,
    /// `grains`, `grains-lowpass` or `spring`.
    pub signal: String,
    pub eye: Region,
    pub region: Region,
    pub confidence: f64,
}

/// Classifies every signal of the gallery and prints the table (id, cell, signal, label by eye,
/// by the classifier, confidence, the classifier's reason).
#[allow(dead_code)]
pub fn score(dir: &Path) -> Vec<Scored> {
    let manifest_file = dir.join("manifest.csv");
    let text = std::fs::read_to_string(&manifest_file).unwrap_or_else(|e| panic!("{}: {e}", manifest_file.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("manifest.csv: no column {name}"));
    let (fig, kc, rate, seed, signal) = (col("figure"), col("kc_g_s2"), col("rate_d_s"), col("seed"), col("signal"));
    let cells: BTreeMap<String, Vec<String>> =
        lines.map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>()).map(|v| (v[0].clone(), v)).collect();
    let th = Thresholds::default();
    let labels = labels(dir);
    assert_eq!(labels.len(), cells.len(), "labels.csv and manifest.csv list different signals");
    println!("| id | cell | signal | by eye | classifier | confidence | classifier's reason |\n|---|---|---|---|---|---|---|");
    labels
        .into_iter()
        .map(|(id, eye, _)| {
            let m = cells.get(&id).unwrap_or_else(|| panic!("labels.csv: {id} is not in manifest.csv"));
            let r = classify(&read(dir, &id), &th);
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
#[allow(dead_code)]
pub fn summary(scored: &[Scored]) -> (f64, f64) {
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

/// The classifier issue's gallery target (90 %) and the confidence's promise (labels said with
/// confidence ≥ 0.9 right at least 9 times in 10) on the cell gallery in `dir`.
#[allow(dead_code)] // the cell galleries' target tests
pub fn assert_the_target(dir: &Path) {
    let (agreement, sure) = summary(&score(dir));
    assert!(agreement >= 0.9, "agreement {:.1} %", 100.0 * agreement);
    assert!(sure >= 0.9, "labels at confidence >= 0.9 right {:.1} %", 100.0 * sure);
}

/// Every labelled signal of the gallery in `dir` (at least `at_least` of them) is read and gets a
/// determined outcome, or an undetermined one that says what signal it needs (more of it, or finer).
#[allow(dead_code)] // the galleries' default tests
pub fn every_signal_determined_or_explained(dir: &Path, at_least: usize) {
    let th = Thresholds::default();
    let labels = labels(dir);
    assert!(labels.len() >= at_least, "{}: {} labels", dir.display(), labels.len());
    for (id, _, _) in &labels {
        let r = classify(&read(dir, id), &th);
        assert!(!r.reason.is_empty(), "{id}");
        if r.region == Region::Undetermined {
            assert!(r.more_signal_needed.is_some() || r.finer_sampling_needed.is_some(), "{id}: {}", r.reason);
        }
    }
}

//! What the two by-eye galleries (tests/gallery, tests/cells) share: reading a stored signal and
//! the labels written by eye.

use std::io::Read;
use std::path::Path;

use slipmap_classify::{Region, ShearSignal};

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

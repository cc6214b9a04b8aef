//! The full-fidelity calibration gallery (tests/fullcal, session 17): like tests/fullcells, the full
//! figures' own signals labelled by eye blind, but of other seeds (4–5) and another sample
//! (`scripts/cell-gallery.py pack RESULTS OUT --seeds 4-5 --sample-seed 20261226`): 32 cells, each
//! cell's three signals — the grains' force raw, through the sweeps' sensor, and the spring force
//! (not at K_c = inf) — exactly as the cell was labelled on them (its discard, no thinning). The
//! labels (labels.csv, by a labeller who saw only the plots and LABELLING.md) were written before any
//! classifier's answer on them was read. It is a CALIBRATION set for records of the full figures'
//! length, as tests/simcal is for the quick ones (a fold against local templates was measured on it
//! in session 17, and not kept); tests/fullcells is the held-out score.
//!
//! `cargo test --release -p slipmap-classify --test fullcal -- --include-ignored --nocapture`
//! prints the table, the agreement per signal and the accuracy of the confident labels.

mod common;

use std::path::PathBuf;

fn dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fullcal"))
}

#[test]
fn every_full_calibration_signal_is_labelled_by_eye_and_classified_with_a_determined_or_explained_outcome() {
    common::every_signal_determined_or_explained(&dir(), 80);
}

/// The classifier issue's gallery target (90 %) and the confidence's promise (labels said with
/// confidence ≥ 0.9 right at least 9 times in 10), on the full figures' calibration signals.
#[test]
#[ignore = "fails: 54 of 87 (62.1 %) agree and 30 of 40 labels at confidence >= 0.9 are right (classifier 2.15; README 'Cell gallery at full fidelity')"]
fn the_full_calibration_gallery_agrees_with_the_eye() {
    common::assert_the_target(&dir());
}

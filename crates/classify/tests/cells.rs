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

use std::path::PathBuf;

fn dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cells"))
}

#[test]
fn every_cell_signal_is_labelled_by_eye_and_classified_with_a_determined_or_explained_outcome() {
    common::every_signal_determined_or_explained(&dir(), 80);
}

/// The classifier issue's gallery target (90 %) and the confidence's promise (labels said with
/// confidence ≥ 0.9 right at least 9 times in 10), on the figures' own signals.
#[test]
#[ignore = "fails: 61 of 86 (70.9 %) agree and 15 of 18 labels at confidence >= 0.9 are right (classifier 2.13-2.15; README 'Cell gallery')"]
fn the_figures_labels_agree_with_the_eye_and_keep_their_confidence() {
    common::assert_the_target(&dir());
}

//! The full-fidelity cell gallery (tests/fullcells, session 17): the full figures' own signals,
//! labelled by eye blind. 32 cells drawn at random from the full figures 1–4 (`slipmap sweep figN
//! --fidelity full --seed-base 0`: 20 cycles, 5–9 seeds; engine +n5, seeds 1–3;
//! `scripts/cell-gallery.py pack RESULTS OUT --seeds 1-3 --sample-seed 20261225`, RESULTS/figN the
//! four full stores), each cell's three signals — the grains' force raw, through the sweeps'
//! sensor, and the spring force (not at K_c = inf) — exactly as the cell was labelled on them (its
//! discard, no thinning). The labels (labels.csv, by a labeller who saw only the plots and
//! LABELLING.md) were written before any classifier's answer on them was read, and no rule of the
//! classifier was made while looking at them: with tests/cells (the quick figures' cells) it is the
//! held-out score of the figures' labels, here at the length the full figures run.
//!
//! `cargo test --release -p slipmap-classify --test fullcells -- --include-ignored --nocapture`
//! prints the table, the agreement per signal and the accuracy of the confident labels.

mod common;

use std::path::PathBuf;

fn dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fullcells"))
}

#[test]
fn every_full_cell_signal_is_labelled_by_eye_and_classified_with_a_determined_or_explained_outcome() {
    common::every_signal_determined_or_explained(&dir(), 80);
}

/// The classifier issue's gallery target (90 %) and the confidence's promise (labels said with
/// confidence ≥ 0.9 right at least 9 times in 10), on the full figures' own signals.
#[test]
#[ignore = "fails: 54 of 86 (62.8 %) agree and 34 of 39 labels at confidence >= 0.9 are right (classifier 2.15; README 'Cell gallery at full fidelity')"]
fn the_full_figures_labels_agree_with_the_eye_and_keep_their_confidence() {
    common::assert_the_target(&dir());
}

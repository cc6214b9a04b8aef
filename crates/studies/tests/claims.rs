//! The claims read an ensemble diagram's majorities; a mixed cell shows no region (it fails C7).

use slipmap_sweep::Diagram;

/// A figure-1 diagram of three cells at K_c = 1: II at 0.5 d/s, III at 5, and at 100 d/s `region`.
fn fig1(at_100: &str) -> Diagram {
    let cell = |rate: f64, region: &str| {
        format!(
            r#"{{"kc": 1.0, "rate": {rate}, "region": "{region}", "agreement": 0.6, "decided": false, "seeds_run": 5,
            "region_grains": "{region}", "agreement_grains": 0.6, "region_spring": "undetermined", "agreement_spring": 1.0,
            "region_lowpass": "{region}", "agreement_lowpass": 0.6, "seeds": []}}"#
        )
    };
    let json = format!(
        r#"{{"sweep": "fig1", "title": "t", "fidelity": "quick", "signal": "grains", "engine_version": "e", "cell_rules": "c",
        "classifier": {{"version": "v", "thresholds_digest": "d"}}, "sensor_bandwidth": {{"per_cycle": 10.0}},
        "ensemble": {{"first": 3, "cap": 5, "seed_base": 0, "wilson_z": 1.645, "majority_above": 0.5}},
        "cells": [{}, {}, {}]}}"#,
        cell(0.5, "II"),
        cell(5.0, "III"),
        cell(100.0, at_100)
    );
    serde_json::from_str(&json).unwrap()
}

fn row<'a>(table: &'a str, claim: &str) -> &'a str {
    table.lines().find(|l| l.starts_with(&format!("| {claim} |"))).unwrap_or_else(|| panic!("{claim} in {table}"))
}

#[test]
fn claims_read_the_majority_and_a_mixed_cell_shows_no_region() {
    let v = slipmap_studies::claims::table(&[fig1("V")]);
    assert!(row(&v, "C7").contains("**held**"), "{v}");
    assert!(row(&v, "C2").contains("**held**") && row(&v, "C3").contains("**not held**"), "{v}");
    let m = slipmap_studies::claims::table(&[fig1("mixed")]);
    assert!(row(&m, "C7").contains("**not held**"), "{m}");
    assert!(m.contains("1×mixed"), "{m}");
}

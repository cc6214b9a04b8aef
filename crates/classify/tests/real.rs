//! The real recordings of ../shared/signals/data (PROVENANCE.md): every one classifies without
//! error, and where the source states a regime the label agrees with it. Skips, saying
//! so, when the folder is absent (a fresh clone outside the workplace); under `CI=true` (.ci/run
//! sets SLIPMAP_SIGNALS) an absent folder fails the test instead.

use std::path::PathBuf;

use slipmap_classify::{classify, read_signal, Judgement, ReadOptions, Region, Thresholds};

fn data_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("SLIPMAP_SIGNALS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/signals/data")));
    dir.is_dir().then_some(dir)
}

#[test]
fn real_recordings_classify_without_error() {
    let Some(dir) = data_dir() else {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true: the real recordings are required (../shared/signals/data absent; set SLIPMAP_SIGNALS)"
        );
        eprintln!("SKIPPED real_recordings_classify_without_error: ../shared/signals/data is absent (set SLIPMAP_SIGNALS)");
        return;
    };
    let opts = ReadOptions { interpolate_nan: true, ..Default::default() };
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if !(name.ends_with(".tsv") || name.ends_with("_mu.dat")) {
            continue;
        }
        let l = read_signal(&p, &opts).unwrap_or_else(|e| panic!("{name}: {e}"));
        let r = classify(&l.signal, &Thresholds::default());
        println!(
            "{name}: {} ({:?} time, {:?} shape, {:?}), confidence {:.2}; {}; {} main slips, {} secondary",
            r.region, r.time, r.shape, r.curvature, r.confidence, r.reason, r.events, r.secondary_events
        );
        // What the source itself states (PROVENANCE.md).
        if name.contains("k168_v4300") {
            assert_eq!(r.time, Judgement::Regular, "{name}: an inertial oscillation is regular in time");
        }
        if name.contains("k2254_v42") {
            assert_eq!(r.region, Region::Steady, "{name}: the source calls it continuous sliding");
        }
        seen += 1;
    }
    assert_eq!(seen, 11);
}

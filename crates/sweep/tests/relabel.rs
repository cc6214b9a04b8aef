//! Signals are cached apart from labels (issue 13 item 2): after a threshold change a rerun
//! simulates nothing and relabels every cell from its stored signal; relabelling back gives the
//! first diagram byte for byte.

use std::path::PathBuf;

use slipmap_classify::{classify, ShearSignal, Thresholds};
use slipmap_sweep::cell::parse_cell_rows;
mod common;
use common::TINY;

use slipmap_sweep::{diagram, relabel, runner, CellRecord, GridOverride, Labeller, PlanFile, RunStatus, Store, SweepFile, SweepPlan};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slipmap-relabel-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The label a cell's stored signal gets from `th`, computed here from the CSV, not by the store.
fn expected_report(store: &Store, r: &CellRecord, th: &Thresholds) -> serde_json::Value {
    let rows = parse_cell_rows(&std::fs::read_to_string(store.cell_csv(&r.hash)).unwrap());
    let kept: Vec<&[f64; 7]> = rows.iter().filter(|v| v[0] > r.discarded_s).collect();
    if r.status != RunStatus::Ok || kept.len() < slipmap_classify::MIN_SAMPLES {
        return serde_json::Value::Null;
    }
    let t0 = kept[0][0];
    let dt = (kept[kept.len() - 1][0] - t0) / (kept.len() - 1) as f64;
    let sig = ShearSignal { t0, dt, values: kept.iter().map(|v| v[1]).collect() };
    serde_json::to_value(classify(&sig, th)).unwrap()
}

#[test]
fn a_threshold_change_relabels_every_cell_and_simulates_none() {
    let store = Store::new(tmp("thresholds"));
    let plan = SweepPlan::new(SweepFile::from_str(TINY, "tiny").unwrap(), "tiny", "quick", &GridOverride::default()).unwrap();
    let cells: Vec<_> = plan.cells.iter().collect();
    let default = Labeller::default();
    let first = runner::run_cells(&plan, &cells, &store, 2, &default, &()).unwrap();
    assert_eq!((first.simulated, first.relabelled), (4, 0));
    // The diagram of those cells: one seed per point, so the ensembles run nothing more.
    let ens = runner::run_ensembles(&plan, &plan.points, &store, 2, &default, &()).unwrap();
    assert_eq!((ens.simulated, ens.relabelled, ens.rounds), (0, 0, 1));
    let d1 = diagram::diagram(&plan, &ens.ensembles, &default);
    diagram::write_diagram(&store.dir, &d1).unwrap();
    PlanFile::of(&plan, None).unwrap().write(&store).unwrap();
    let d1_bytes = std::fs::read(store.dir.join("diagram.json")).unwrap();
    assert_eq!(d1.classifier, default.id());

    // Other thresholds, passed in (no global): a stricter periodicity test, fewer events needed.
    let other = Labeller { thresholds: Thresholds { autocorrelation: 0.9, min_events: 4, min_cycles: 3, ..Thresholds::default() }, ..Labeller::default() };
    assert_ne!(other.id(), default.id());
    let second = runner::run_cells(&plan, &cells, &store, 2, &other, &()).unwrap();
    assert_eq!(second.simulated, 0, "a classifier change must not simulate");
    assert_eq!(second.relabelled, 4, "every cell is relabelled");
    for (a, b) in first.records.iter().zip(&second.records) {
        // Same simulation: same key, same signal bytes, same wall time (the run was not redone).
        assert_eq!(a.key.simulation, b.key.simulation);
        assert_eq!(a.key.label.signal_sha256, b.key.label.signal_sha256);
        assert_eq!(a.wall_s, b.wall_s);
        // New labels: the other classifier's, as it labels the stored signal.
        assert_eq!(b.key.label.classifier, other.id());
        assert_eq!(b.label_hash, b.key.label.hash());
        assert_ne!(a.label_hash, b.label_hash);
        assert_eq!(b.report_grains, expected_report(&store, b, &other.thresholds));
        assert_eq!(a.report_grains, expected_report(&store, a, &default.thresholds));
    }
    // Up to date now: a third run does nothing at all.
    let third = runner::run_cells(&plan, &cells, &store, 1, &other, &()).unwrap();
    assert_eq!((third.simulated, third.relabelled), (0, 0));

    // `slipmap relabel` with the default classifier: the first diagram again, byte for byte.
    let back = relabel(&store, &default).unwrap();
    assert_eq!(back.cells, 4);
    assert_eq!(std::fs::read(store.dir.join("diagram.json")).unwrap(), d1_bytes);
    let _ = std::fs::remove_dir_all(&store.dir);
}

#[test]
fn the_simulation_key_holds_the_stop_rule_and_the_label_key_the_classifier() {
    let plan = SweepPlan::new(SweepFile::from_str(TINY, "tiny").unwrap(), "tiny", "quick", &GridOverride::default()).unwrap();
    let c = &plan.cells[0];
    assert_eq!(c.hash, c.key.hash());
    let stop = c.key.stop.as_ref().expect("early stop on: the stop rule is in the key");
    assert_eq!(stop.hold, slipmap_sweep::SWEEP_HOLD);
    assert_eq!(stop.streaming, slipmap_sweep::ClassifierId::of(&Thresholds::default()));
    // Without early stopping the cell is another simulation (it runs its planned length).
    let off = TINY.replace("early_stop = true", "early_stop = false");
    let plan_off = SweepPlan::new(SweepFile::from_str(&off, "tiny").unwrap(), "tiny", "quick", &GridOverride::default()).unwrap();
    assert!(plan_off.cells[0].key.stop.is_none());
    assert_ne!(plan_off.cells[0].hash, c.hash);
}

#[test]
fn a_cell_labelled_before_the_sensor_signal_is_relabelled_with_all_three_labels() {
    let store = Store::new(tmp("lowpass"));
    let plan = SweepPlan::new(SweepFile::from_str(TINY, "tiny").unwrap(), "tiny", "quick", &GridOverride::default()).unwrap();
    let cells: Vec<_> = plan.cells.iter().take(1).collect();
    let labeller = Labeller::default();
    let first = runner::run_cells(&plan, &cells, &store, 1, &labeller, &()).unwrap();
    let rec = &first.records[0];
    assert_eq!(rec.key.label.bandwidth, Some(slipmap_sweep::SENSOR_BANDWIDTH));
    // The low-passed label is the classifier's answer on the stored signal through the sensor,
    // filtered here from the CSV (10 harmonics of the cell's expected cycle).
    let rows = parse_cell_rows(&std::fs::read_to_string(store.cell_csv(&rec.hash)).unwrap());
    let dt = (rows[rows.len() - 1][0] - rows[0][0]) / (rows.len() - 1) as f64;
    let cutoff = 10.0 / rec.key.simulation.run_length.cycle_s;
    let seen = slipmap_sweep::cell::sensor_lowpass(&rows.iter().map(|v| v[1]).collect::<Vec<_>>(), dt, cutoff);
    let kept: Vec<usize> = (0..rows.len()).filter(|&i| rows[i][0] > rec.discarded_s).collect();
    let t0 = rows[kept[0]][0];
    let sig = ShearSignal { t0, dt: (rows[*kept.last().unwrap()][0] - t0) / (kept.len() - 1) as f64, values: kept.iter().map(|&i| seen[i]).collect() };
    assert_eq!(rec.report_lowpass, serde_json::to_value(classify(&sig, &Thresholds::default())).unwrap());
    assert_eq!(rec.region(slipmap_sweep::SignalChoice::GrainsLowpass).0, rec.region_lowpass);
    // A record as labelled before the sensor signal existed: no bandwidth, no low-passed label.
    let path = store.cell_json(&rec.hash);
    let mut old: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    for k in ["region_lowpass", "confidence_lowpass", "report_lowpass"] {
        old.as_object_mut().unwrap().remove(k);
    }
    old["key"]["label"].as_object_mut().unwrap().remove("bandwidth");
    std::fs::write(&path, serde_json::to_vec(&old).unwrap()).unwrap();
    let again = runner::run_cells(&plan, &cells, &store, 1, &labeller, &()).unwrap();
    assert_eq!((again.simulated, again.relabelled), (0, 1), "relabelled, not simulated");
    assert_eq!(again.records[0].report_lowpass, rec.report_lowpass);
    assert_eq!(again.records[0].key.label, rec.key.label);
    let _ = std::fs::remove_dir_all(&store.dir);
}

//! A cell is an ensemble of seeds (issue 14 items 1–2): the seed cells keep the simulation keys
//! single-seed sweeps gave them, so stored cells are reused; seeds are B+1 … B+N; an ensemble is
//! grown from stored cells exactly as the runner grows it.

mod common;
use common::TINY;

use slipmap_classify::Region;
use slipmap_engine::{Scene, Stiffness, ENGINE_VERSION};
use slipmap_sweep::diagram::ensemble_from_store;
use slipmap_sweep::key::RunLengthKey;
use slipmap_sweep::sweep_plan::{run_length, CELL_RULES};
use slipmap_sweep::{runner, CellRecord, EnsembleRule, GridOverride, Labeller, Point, SignalChoice, SimulationKey, Store, SweepFile, SweepPlan, BUILTIN};

/// The simulation key of one cell as the single-seed planner built it (before ensembles, commit
/// 1e904a4: `SweepPlan::new`'s loop body), written out again here so that any change of what a
/// seed's cell simulates shows.
fn pre_ensemble_hash(base: &Scene, kc: Stiffness, rate: f64, seed: u64, fid: &slipmap_sweep::Fidelity) -> String {
    let (duration, ramp, discard, cycle) = run_length(base, kc, rate, fid);
    let mut scene = base.clone();
    scene.drive.kc_g_s2 = kc;
    scene.drive.rate_d_s = rate;
    scene.drive.ramp_s = ramp;
    scene.run.duration_s = duration;
    scene.packing.seed = seed;
    scene.numerics.dt_fraction = fid.dt_fraction;
    let key = SimulationKey {
        scene: scene.to_toml(),
        engine_version: ENGINE_VERSION.into(),
        run_length: RunLengthKey { rule: CELL_RULES.into(), discard_s: discard, cycle_s: cycle },
        stop: fid.early_stop.then(slipmap_sweep::stopping::stop_key),
    };
    key.hash()
}

#[test]
fn seed_cells_keep_the_hashes_single_seed_sweeps_gave_them() {
    for (name, text) in BUILTIN {
        let file = SweepFile::from_str(text, name).unwrap();
        for fidelity in file.fidelity.keys() {
            // Seeds 1…3, and (base 5) seeds 6…7: a seed's cell is the same whatever its place.
            for (seeds, base) in [(3, 0), (2, 5)] {
                let ov = GridOverride { seeds: Some(seeds), seed_base: Some(base), ..Default::default() };
                let plan = SweepPlan::new(file.clone(), name, fidelity, &ov).unwrap();
                assert_eq!(plan.cells.len(), plan.points.len() * seeds as usize);
                for c in &plan.cells {
                    assert!(c.seed > base && c.seed <= base + seeds, "{name}: seed {} outside {}…{}", c.seed, base + 1, base + seeds);
                    assert_eq!(c.hash, pre_ensemble_hash(&plan.base, c.kc, c.rate, c.seed, &plan.fidelity), "{name} {fidelity}: K_c {} rate {} seed {}", c.kc, c.rate, c.seed);
                    assert_eq!(c.hash, c.key.hash());
                }
            }
        }
    }
}

#[test]
fn the_default_plan_starts_at_seed_one_and_lists_the_cap_for_merge() {
    let text = BUILTIN.iter().find(|(n, _)| *n == "fig1").unwrap().1;
    let file = SweepFile::from_str(text, "fig1").unwrap();
    let plan = SweepPlan::new(file.clone(), "fig1", "quick", &GridOverride::default()).unwrap();
    let first = plan.ensemble.first;
    assert_eq!(plan.cells.iter().map(|c| c.seed).min(), Some(1));
    assert_eq!(plan.points.len(), 33);
    assert_eq!(plan.cells.len(), 33 * first as usize);
    let p = plan.points[0];
    let hashes = plan.seed_hashes(&p).unwrap();
    assert_eq!(hashes.len() as u64, plan.ensemble.cap);
    assert_eq!(hashes[0], plan.cells[0].hash);
    // `--seeds` above the fidelity's cap is a fixed ensemble of that many seeds.
    let big = SweepPlan::new(file, "fig1", "quick", &GridOverride { seeds: Some(plan.ensemble.cap + 2), ..Default::default() }).unwrap();
    assert_eq!((big.ensemble.first, big.ensemble.cap), (plan.ensemble.cap + 2, plan.ensemble.cap + 2));
}

#[test]
fn a_cap_below_the_first_seeds_is_refused_naming_the_field() {
    let text = BUILTIN.iter().find(|(n, _)| *n == "fig1").unwrap().1.replace("max_seeds = 9", "max_seeds = 1");
    let file = SweepFile::from_str(&text, "fig1.toml").unwrap();
    let e = SweepPlan::new(file, "fig1.toml", "quick", &GridOverride::default()).unwrap_err().to_string();
    assert!(e.contains("fig1.toml") && e.contains("[fidelity.full]") && e.contains("max_seeds >= seeds"), "{e}");
}

/// One real record: the tiny sweep's cell at K_c = ∞, 50 d/s, seed 1, run into a folder that is
/// removed again.
fn template_record(name: &str) -> CellRecord {
    let dir = std::env::temp_dir().join(format!("slipmap-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let ov = GridOverride { kc: Some(vec![Stiffness::Infinite]), rates: Some(vec![50.0]), ..Default::default() };
    let plan = SweepPlan::new(SweepFile::from_str(TINY, "tiny").unwrap(), "tiny", "quick", &ov).unwrap();
    let run = runner::run_ensembles(&plan, &plan.points, &Store::new(&dir), 1, &Labeller::default(), &()).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    run.ensembles[0].records[0].clone()
}

/// One real record, cloned into an ensemble whose seeds show `labels`.
fn records(template: &CellRecord, labels: &[Region]) -> Vec<CellRecord> {
    labels
        .iter()
        .enumerate()
        .map(|(i, r)| CellRecord { seed: i as u64 + 1, hash: format!("h{i}"), region_grains: *r, ..template.clone() })
        .collect()
}

#[test]
fn ensembles_grow_from_stored_cells_as_the_rule_says_and_name_a_missing_seed() {
    let template = template_record("ensemble");
    let rule = EnsembleRule::new(3, 5, 0);
    let p = Point { kc: Stiffness::Infinite, rate: 50.0, refined: false };
    let hashes: Vec<String> = (0..5).map(|i| format!("h{i}")).collect();
    use Region::*;
    for (labels, used) in [
        (vec![II, II, II, V, V], 3),  // 3 of 3 decides
        (vec![II, V, II, II, II], 5), // 2 of 3, 3 of 4: undecided up to the cap
        (vec![II, V, V, V, V], 5),
    ] {
        let recs = records(&template, &labels);
        let e = ensemble_from_store(&p, &hashes, &rule, SignalChoice::Grains, |h| recs.iter().find(|r| r.hash == h).cloned()).unwrap();
        assert_eq!(e.records.len(), used, "{labels:?}");
        let cell = slipmap_sweep::DiagramCell::of(&p, &e.records, SignalChoice::Grains, &rule);
        assert_eq!(cell.seeds_run, used);
        assert_eq!(cell.seeds.iter().map(|s| s.seed).collect::<Vec<_>>(), (1..=used as u64).collect::<Vec<_>>());
    }
    // The majority and agreement of a 3-of-5 split: II at 60 %, undecided.
    let recs = records(&template, &[II, V, II, V, II]);
    let cell = slipmap_sweep::DiagramCell::of(&p, &recs, SignalChoice::Grains, &rule);
    assert_eq!(cell.region, slipmap_sweep::CellRegion::Region(II));
    assert!((cell.agreement - 0.6).abs() < 1e-12 && !cell.decided);
    // Spring labels are tallied apart: the template's, on every seed.
    assert_eq!(cell.region_spring, slipmap_sweep::CellRegion::Region(template.region_spring));
    // A 2-of-4 split is mixed.
    let cell = slipmap_sweep::DiagramCell::of(&p, &records(&template, &[II, V, II, V]), SignalChoice::Grains, &rule);
    assert_eq!(cell.region, slipmap_sweep::CellRegion::Mixed);
    // An undecided ensemble whose next seed was never run names that seed's cell.
    let recs = records(&template, &[II, V, II]);
    let e = ensemble_from_store(&p, &hashes, &rule, SignalChoice::Grains, |h| recs.iter().find(|r| r.hash == h).cloned());
    assert_eq!(e.unwrap_err(), "h3");
}

#[test]
fn refinement_adds_the_log_midpoint_where_neighbouring_majorities_differ() {
    let template = template_record("refine");
    let plan = SweepPlan::new(SweepFile::from_str(TINY, "tiny").unwrap(), "tiny", "quick", &GridOverride::default()).unwrap();
    use Region::*;
    let k10 = Stiffness::Finite(10.0);
    let ens = |kc: Stiffness, rate: f64, labels: &[Region]| runner::Ensemble { point: Point { kc, rate, refined: false }, records: records(&template, labels) };
    let ensembles = vec![
        ens(k10, 1.0, &[II, II, II]),
        ens(k10, 10.0, &[II, II, V]),
        ens(k10, 100.0, &[V, V, V]),
        ens(k10, 1000.0, &[V, II, III]), // mixed: differs from V
        ens(Stiffness::Infinite, 1.0, &[I, I, I]),
        ens(Stiffness::Infinite, 10.0, &[I, I, I]),
    ];
    // The tiny sweep's points are K_c 10 and ∞ at 5 and 50 d/s: none of the midpoints.
    let new = runner::boundary_points(&ensembles, &plan);
    let rates: Vec<(Stiffness, f64)> = new.iter().map(|p| (p.kc, p.rate)).collect();
    assert_eq!(rates, vec![(k10, 31.6), (k10, 316.0)]);
    assert!(new.iter().all(|p| p.refined));
    // The same answer whatever order the ensembles come in.
    let mut shuffled = ensembles.clone();
    shuffled.reverse();
    assert_eq!(runner::boundary_points(&shuffled, &plan), new);
}

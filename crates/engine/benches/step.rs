//! Cost of one step of the 800-disk cell for each effect combination: all on, each effect off
//! in turn, and all off. An effect that is off must cost nothing: its time should drop out.
//!
//! cargo bench -p slipmap-engine --bench step

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use slipmap_engine::{engine_from_packing, prepare, Engine, NullSink, Plan, Run, Scene};

/// `n` steps with a row every 50 (to a sink that drops it), timed. One run per criterion sample
/// (`iters` × 100 steps): the run's start — a list rebuild and a force evaluation — is spread
/// over all of them.
fn steps(engine: &mut Engine, spec: &slipmap_engine::law::ModelSpec, n: u64) -> std::time::Duration {
    let t = std::time::Instant::now();
    engine.run_scene(spec, Run { sample_every: 50, ..Run::steps(n) }, &mut NullSink).expect("bench run");
    t.elapsed()
}

fn scene(sets: &[&str]) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scene::preset("anchor").unwrap().with_overrides(&sets).unwrap()
}

fn bench_effects(c: &mut Criterion) {
    let mut g = c.benchmark_group("step_800_disks");
    g.sample_size(10).measurement_time(std::time::Duration::from_secs(3));
    let base = ["drive.kc_g_s2=10.0", "cohesion.enabled=true"];
    let cases: Vec<(&str, Vec<&str>)> = vec![
        ("all_on", vec![]),
        ("no_cohesion", vec!["cohesion.enabled=false"]),
        ("no_friction", vec!["contact.friction=0.0"]),
        ("no_rotation", vec!["contact.rotation=false"]),
        ("no_gravity", vec!["cell.gravity_cm_s2=0.0"]),
        ("no_spring", vec!["drive.kc_g_s2=\"inf\""]),
        ("with_blades", vec!["cover.blades=true"]),
        ("all_off", vec!["cohesion.enabled=false", "contact.friction=0.0", "contact.rotation=false", "cell.gravity_cm_s2=0.0", "drive.kc_g_s2=\"inf\""]),
    ];
    // One packing per geometry; the effect set is switched on the same packed state.
    let plain = Plan::new(&scene(&base), None).unwrap();
    let packing = prepare(&plain).unwrap();
    let bladed = Plan::new(&scene(&[base[0], base[1], "cover.blades=true"]), None).unwrap();
    let packing_bladed = prepare(&bladed).unwrap();
    for (name, extra) in cases {
        let mut sets = base.to_vec();
        sets.extend(extra.iter());
        let s = scene(&sets);
        let plan = Plan::new(&s, None).unwrap();
        let spec = plan.shear_model();
        let mut p = if s.cover.blades { packing_bladed.clone() } else { packing.clone() };
        p.key = slipmap_engine::packing_key(&s);
        let mut engine = engine_from_packing(&plan, &p).unwrap();
        steps(&mut engine, &spec, 500); // warm start
        g.bench_function(BenchmarkId::new("100_steps", name), |b| b.iter_custom(|iters| steps(&mut engine, &spec, 100 * iters)));
    }
    g.finish();
}

criterion_group!(benches, bench_effects);
criterion_main!(benches);

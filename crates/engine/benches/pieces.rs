//! The pieces of a step on the 800-disk `anchor` cell at K_c = 10: the contact kernel (all forces
//! at fixed positions), a neighbour-list rebuild, and one full step.
//!
//! cargo bench -p slipmap-engine --bench pieces

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use slipmap_engine::{engine_from_packing, prepare, NullSink, Plan, Run, Scene};

fn pieces(c: &mut Criterion) {
    let scene = Scene::preset("anchor").unwrap();
    let plan = Plan::new(&scene, None).unwrap();
    let packing = prepare(&plan).unwrap();
    let spec = plan.shear_model();
    let mut engine = engine_from_packing(&plan, &packing).unwrap();
    engine.run_scene(&spec, Run::steps(0), &mut NullSink).unwrap();
    // Each iteration on a fresh copy of the same state (the copy is not timed): repeated
    // calls on one state would keep stretching the tangential springs until all slide.
    c.bench_function("contact_kernel_800_disks", |b| {
        b.iter_batched_ref(|| engine.clone(), |e| e.evaluate_forces_of(&spec).unwrap(), BatchSize::SmallInput)
    });
    // One run per sample of `iters` steps: its start (a rebuild and a force evaluation) is
    // spread over all of them.
    c.bench_function("full_step_800_disks", |b| {
        b.iter_custom(|iters| {
            let t = std::time::Instant::now();
            engine.run_scene(&spec, Run::steps(iters), &mut NullSink).unwrap();
            t.elapsed()
        })
    });
    let world = engine.world().clone();
    let mut nl = engine.neighbors().clone();
    c.bench_function("neighbor_rebuild_800_disks", |b| b.iter(|| nl.rebuild(&world).unwrap()));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = pieces
}
criterion_main!(benches);

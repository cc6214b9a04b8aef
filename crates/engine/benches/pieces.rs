//! The pieces of a step on the 800-disk `anchor` cell at K_c = 10: the contact kernel (all forces
//! at fixed positions), a neighbour-list rebuild, and one full step.
//!
//! cargo bench -p slipmap-engine --bench pieces

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use slipmap_engine::law::{dispatch, Cohesion, ContactLaw, Drive, Friction, Gravity, Model, ModelVisitor, Rotation};
use slipmap_engine::{engine_from_packing, prepare, Engine, Plan, Scene};

enum Piece {
    Kernel,
    Step,
}

struct Bench<'a, 'c> {
    engine: &'a mut Engine,
    piece: Piece,
    c: &'c mut Criterion,
}

impl ModelVisitor for Bench<'_, '_> {
    type Out = ();
    fn visit<L: ContactLaw, F: Friction, C: Cohesion, R: Rotation, G: Gravity, D: Drive>(self, m: Model<L, F, C, R, G, D>) {
        let e = self.engine;
        e.evaluate_forces(&m).unwrap();
        match self.piece {
            // Each iteration on a fresh copy of the same state (the copy is not timed): repeated
            // calls on one state would keep stretching the tangential springs until all slide.
            Piece::Kernel => {
                self.c.bench_function("contact_kernel_800_disks", |b| {
                    b.iter_batched_ref(|| e.clone(), |e| e.evaluate_forces(&m).unwrap(), BatchSize::SmallInput)
                });
            }
            Piece::Step => {
                self.c.bench_function("full_step_800_disks", |b| b.iter(|| e.step_once(&m).unwrap()));
            }
        }
    }
}

fn pieces(c: &mut Criterion) {
    let scene = Scene::preset("anchor").unwrap();
    let plan = Plan::new(&scene, None).unwrap();
    let packing = prepare(&plan).unwrap();
    let spec = plan.shear_model();
    let mut engine = engine_from_packing(&plan, &packing).unwrap();
    dispatch(&spec, Bench { engine: &mut engine, piece: Piece::Kernel, c });
    dispatch(&spec, Bench { engine: &mut engine, piece: Piece::Step, c });
    let world = engine.world.clone();
    let mut nl = engine.neighbors.clone();
    c.bench_function("neighbor_rebuild_800_disks", |b| b.iter(|| nl.rebuild(&world).unwrap()));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = pieces
}
criterion_main!(benches);

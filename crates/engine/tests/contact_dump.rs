//! The contact dump's per-pair forces (`Engine::contact_forces`, `contact::pair_forces`) are the
//! forces the step applies: summed per disk with Newton's third law they give every disk's
//! contact force and torque, for every effect (friction, cohesion, rotation).

mod common;

use common::*;
use slipmap_engine::contact::{pair_forces, PairForce};
use slipmap_engine::law::{Cohesion, ContactLaw, Coulomb, Friction, Model, PaperCohesion, Rotation, Spin, Weight};
use slipmap_engine::{Engine, NullSink, World};

const MU: f64 = 0.5;
/// Reduced gravity (cm/s²): the soft test springs carry six layers well inside d/4.
const G: f64 = 20.0;

/// Per disk: Σ over its pairs of the force (+f on i, −f on j) and the torques −r f_t.
fn per_disk(w: &World, pairs: &[PairForce]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (mut fx, mut fy, mut tq) = (vec![0.0; w.len()], vec![0.0; w.len()], vec![0.0; w.len()]);
    for p in pairs {
        fx[p.i] += p.fx;
        fy[p.i] += p.fy;
        fx[p.j] -= p.fx;
        fy[p.j] -= p.fy;
        tq[p.i] -= w.radius()[p.i] * p.f_tangential;
        tq[p.j] -= w.radius()[p.j] * p.f_tangential;
    }
    (fx, fy, tq)
}

/// The reported pairs, summed per disk, equal the contact forces and torques the engine applied
/// (its force arrays minus gravity on mobile disks), to rounding of the summation order.
fn assert_sums_match(applied: &Engine, pairs: &[PairForce], what: &str) {
    let w = &applied.world();
    let (fx, fy, tq) = per_disk(w, pairs);
    let scale = pairs.iter().map(|p| p.fx.abs() + p.fy.abs()).fold(0.0, f64::max);
    assert!(scale > 0.0, "{what}: no force to compare");
    for k in 0..w.len() {
        let weight = if k < w.n_mobile() { w.mass()[k] * G } else { 0.0 };
        let (ax, ay) = (w.fx()[k], w.fy()[k] + weight);
        assert!((fx[k] - ax).abs() <= 1e-12 * scale, "{what}: disk {k} fx {} vs applied {ax}", fx[k]);
        assert!((fy[k] - ay).abs() <= 1e-12 * scale, "{what}: disk {k} fy {} vs applied {ay}", fy[k]);
        let t_scale = scale * w.radius()[k];
        assert!((tq[k] - w.torque()[k]).abs() <= 1e-12 * t_scale, "{what}: disk {k} torque {} vs {}", tq[k], w.torque()[k]);
    }
    // Newton's third law on what the engine applied: the contact forces cancel over all disks.
    let total: (f64, f64) = (0..w.len()).fold((0.0, 0.0), |(a, b), k| {
        let weight = if k < w.n_mobile() { w.mass()[k] * G } else { 0.0 };
        (a + w.fx()[k], b + w.fy()[k] + weight)
    });
    assert!(total.0.abs() + total.1.abs() <= 1e-10 * scale, "{what}: applied contact forces sum to {total:?}");
}

/// A settling, colliding heap between frozen rows: friction, cohesion, rotation and gravity all
/// on, run until springs are loaded and some contacts slide at the Coulomb cap.
fn loaded_heap<L: ContactLaw, F: Friction, C: Cohesion, R: Rotation>(m: &Model<L, F, C, R, Weight, slipmap_engine::law::ConstantVelocity>) -> Engine {
    let (disks, len) = gas(120, 5, 0.5);
    let mut e = Engine::new(World::new(len, &disks, 1.0), 2e-5, 0.2 * D, 0.1 * D);
    e.run(m, 4000, u64::MAX, &mut NullSink).unwrap();
    e
}

#[test]
fn reported_pair_forces_sum_per_disk_to_the_applied_contact_forces() {
    let coh = PaperCohesion { k: 300.0, range_fraction: 0.1 };
    let m = model(anchor_hooke(), Coulomb { mu: MU }, coh, Spin, Weight { g: G }, still());
    let e = loaded_heap(&m);
    let before = e.neighbors().clone();

    // As the step does it (spring advanced by dt): the same forces as a real force evaluation.
    let stepped = pair_forces(&e.world(), &e.neighbors(), &m, e.dt());
    assert_eq!(e.neighbors(), &before, "reporting must not change the history");
    let mut applied = e.clone();
    applied.evaluate_forces(&m).unwrap();
    assert_sums_match(&applied, &stepped, "spring advanced by dt");

    // The dump's instant (no spring increment): what an evaluation with dt = 0 applies.
    let now = e.contact_forces(&m).unwrap();
    assert_eq!(e.neighbors(), &before, "reporting must not change the history");
    let mut applied0 = e.clone();
    applied0.set_time_step(0.0);
    applied0.evaluate_forces(&m).unwrap();
    assert_sums_match(&applied0, &now, "springs as stored");

    // Each pair: f = f_n n + f_t t, |f_t| ≤ μ|f_n| (Coulomb, bond pull included), and the test
    // sees the cases it means to: sliding contacts, stretched bonds, plain contacts.
    let (mut sliding, mut stretched) = (0, 0);
    for p in &now {
        let r = (p.dx * p.dx + p.dy * p.dy).sqrt();
        let (nx, ny) = (p.dx / r, p.dy / r);
        let (fx, fy) = (p.f_normal * nx - p.f_tangential * ny, p.f_normal * ny + p.f_tangential * nx);
        let size = p.fx.abs() + p.fy.abs();
        assert!((fx - p.fx).abs() + (fy - p.fy).abs() <= 1e-12 * size.max(1e-300), "{p:?}: components do not rebuild f");
        if p.touching {
            // The cap is μ|contact force + bond pull| (PHYSICS.md §2.5, LAMMPS DMT), and
            // f_normal = contact force − bond pull.
            let pressing = (p.f_normal + 2.0 * p.f_cohesion).abs();
            assert!(p.f_tangential.abs() <= MU * pressing * (1.0 + 1e-12), "{p:?}: above the Coulomb cap");
            sliding += (p.f_tangential.abs() > MU * pressing * (1.0 - 1e-9)) as usize;
        } else {
            assert!(p.f_normal < 0.0 && p.f_tangential == 0.0 && (p.f_cohesion + p.f_normal).abs() <= 1e-12 * p.f_cohesion, "{p:?}: a stretched bond only pulls");
            stretched += 1;
        }
    }
    assert!(now.len() > 100, "only {} interacting pairs", now.len());
    assert!(sliding > 0 && stretched > 0, "sliding {sliding}, stretched bonds {stretched} of {}", now.len());
}

#[test]
fn a_stale_neighbour_list_is_rebuilt_on_a_copy_and_pairs_out_of_reach_are_not_reported() {
    let m = model(anchor_hooke(), Coulomb { mu: MU }, slipmap_engine::law::NoCohesion, Spin, Weight { g: G }, still());
    let (disks, len) = gas(120, 5, 0.5);
    // Never stepped: the list was never built.
    let e = Engine::new(World::new(len, &disks, 1.0), 2e-5, 0.2 * D, 0.0);
    assert!(e.neighbors().is_empty());
    let pairs = e.contact_forces(&m).unwrap();
    assert!(e.neighbors().is_empty(), "the engine's own list is left alone");
    let touching = e.world().touching_pairs();
    assert_eq!(pairs.len(), touching.len());
    assert!(pairs.iter().zip(&touching).all(|(p, t)| (p.i, p.j) == (t.0, t.1) && p.touching));
}

//! Physics checked against physics: analytic collisions, static loads, conservation laws, the
//! cover's spring period, and the contracts of the neighbour list and of determinism.

mod common;

use common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slipmap_engine::law::{
    Cohesion, ConstantVelocity, ContactLaw, Coulomb, Friction, Frictionless, Hooke, NoCohesion,
    NoGravity, NoSpin, PaperCohesion, PaperLaw, Profile, Rotation, Spin, SpringDrive, Weight,
};
use slipmap_engine::neighbor::NeighborList;
use slipmap_engine::{Disk, DiskKind, Engine, NullSink, World};

/// Analytic linear spring-dashpot impact: (restitution, contact time).
fn analytic(kn: f64, gamma_n: f64, meff: f64) -> (f64, f64) {
    let w0 = (kn / meff).sqrt();
    let zeta = gamma_n / (2.0 * w0); // damping force m_eff γ_n v
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    ((-zeta * w0 * std::f64::consts::PI / wd).exp(), std::f64::consts::PI / wd)
}

/// Run an impact between disk 0 and `other`, measuring the contact time by interpolating the
/// gap's zero crossings between steps, and the restitution from the normal velocities.
fn impact<L: ContactLaw>(law: L, disks: &[Disk], normal: (f64, f64), steps: u64, dt: f64) -> (f64, f64, f64) {
    let mut e = Engine::new(World::new(1.0, disks, 1.0), dt, 0.2 * D, 0.0);
    let m = model(law, Coulomb { mu: 0.5 }, NoCohesion, Spin, NoGravity, still());
    let gap = |e: &Engine| {
        let w = &e.world();
        let dx = w.x()[0] - w.x()[1];
        let dy = w.y()[0] - w.y()[1];
        (dx * dx + dy * dy).sqrt() - 2.0 * R
    };
    let vrel = |e: &Engine| {
        let w = &e.world();
        let vb = if w.n_mobile() > 1 { (w.vx()[1], w.vy()[1]) } else { (0.0, 0.0) };
        (w.vx()[0] - vb.0) * normal.0 + (w.vy()[0] - vb.1) * normal.1
    };
    let v_in = vrel(&e);
    let (mut t_in, mut t_out) = (None, None);
    let mut prev = gap(&e);
    for k in 1..=steps {
        e.run(&m, 1, u64::MAX, &mut NullSink).unwrap();
        let g = gap(&e);
        let t = k as f64 * dt;
        if prev >= 0.0 && g < 0.0 && t_in.is_none() {
            t_in = Some(t - dt * g / (g - prev));
        }
        if prev < 0.0 && g >= 0.0 && t_in.is_some() && t_out.is_none() {
            t_out = Some(t - dt * g / (g - prev));
        }
        prev = g;
    }
    let v_out = vrel(&e);
    let duration = match (t_in, t_out) {
        (Some(a), Some(b)) => b - a,
        _ => f64::INFINITY,
    };
    (-v_out / v_in, duration, v_out)
}

#[test]
fn hooke_head_on_collisions_match_analytic_restitution_and_duration() {
    let law = anchor_hooke();
    let (e_gg, t_gg) = analytic(law.kn, law.gamma_n, M / 2.0);
    let (e_gw, t_gw) = analytic(law.kn, law.gamma_n, M);
    assert!((e_gg - 0.7).abs() < 1e-9, "the anchor damping is built for e = 0.7");
    let dt = t_gg / 50.0;
    let v0 = 0.1;
    // Two grains, head on (LAMMPS measured e = 0.697, 50 steps).
    let pair = [
        disk(DiskKind::Mobile, 0.5 - 0.0105, 0.5, v0, 0.0),
        disk(DiskKind::Mobile, 0.5 + 0.0105, 0.5, -v0, 0.0),
    ];
    let (e, t, _) = impact(law, &pair, (-1.0, 0.0), 400, dt);
    assert!((e / e_gg - 1.0).abs() < 0.01, "grain-grain restitution {e} vs {e_gg}");
    assert!((t / t_gg - 1.0).abs() < 0.01, "grain-grain contact {t} s vs {t_gg} s");
    // A grain on a frozen bottom disk (LAMMPS measured e = 0.600, 71 steps).
    let wall = [disk(DiskKind::Mobile, 0.5, 0.5 + 0.0205, 0.0, -v0), disk(DiskKind::Bottom, 0.5, 0.5, 0.0, 0.0)];
    let (e, t, _) = impact(law, &wall, (0.0, 1.0), 400, dt);
    assert!((e / e_gw - 1.0).abs() < 0.01, "grain-wall restitution {e} vs {e_gw}");
    assert!((t / t_gw - 1.0).abs() < 0.01, "grain-wall contact {t} s vs {t_gw} s");
}

#[test]
fn paper_law_is_overdamped_with_no_rebound() {
    let law = PaperLaw { young: 14640.0, gamma: 70.0, kt_over_kn: 2.0 / 7.0, gamma_t_over_gamma_n: 0.5 };
    let dt = 9.6e-5;
    let v0 = 0.1;
    let pair = [
        disk(DiskKind::Mobile, 0.5 - 0.0105, 0.5, v0, 0.0),
        disk(DiskKind::Mobile, 0.5 + 0.0105, 0.5, -v0, 0.0),
    ];
    let (e, _t, v_out) = impact(law, &pair, (-1.0, 0.0), 2000, dt);
    // Overdamped (ζ ≈ 1.34): the disks creep apart at most, never bounce.
    assert!(e.abs() < 0.02, "restitution {e} (v_out {v_out}) should be ~0");
}

#[test]
fn resting_column_overlaps_carry_the_load_above() {
    // Five grains stacked on a frozen disk under g: at rest, k_n δ_k = (weight above contact k).
    let law = anchor_hooke();
    let g = 1.0;
    let n = 5;
    let mut disks = vec![disk(DiskKind::Bottom, 0.5, 0.0, 0.0, 0.0)];
    for k in 1..=n {
        disks.push(disk(DiskKind::Mobile, 0.5, k as f64 * D, 0.0, 0.0));
    }
    let mut e = Engine::new(World::new(1.0, &disks, 1.0), 9.7e-5, 0.2 * D, 0.0);
    let m = model(law, Frictionless, NoCohesion, NoSpin, Weight { g }, still());
    e.run(&m, 100_000, u64::MAX, &mut NullSink).unwrap();
    let w = &e.world();
    // Mobile disks are indices 0..n bottom-up; the bottom disk is index n.
    let mut below = w.y()[n];
    for k in 0..n {
        let overlap = D - (w.y()[k] - below);
        let load = (n - k) as f64 * M * g;
        assert!((law.kn * overlap / load - 1.0).abs() < 1e-6, "contact {k}: k_n δ = {} vs load {load}", law.kn * overlap);
        below = w.y()[k];
    }
}

/// A box of grains between two frozen rows, periodic in x, fast random velocities.
#[test]
fn undamped_frictionless_energy_does_not_drift() {
    let law = Hooke { gamma_n: 0.0, gamma_t: 0.0, ..anchor_hooke() };
    let (disks, len) = vibrating_crystal(7, 0.01);
    let dt = 4.8537e-3 / 50.0;
    let mut e = Engine::new(World::new(len, &disks, 1.0), dt, 0.2 * D, 0.0);
    let m = model(law, Frictionless, NoCohesion, Spin, NoGravity, still());
    let mut energies = Vec::new();
    for _ in 0..1000 {
        e.run(&m, 100, u64::MAX, &mut NullSink).unwrap();
        energies.push(e.energy(&m));
    }
    assert_eq!(e.step_number(), 100_000);
    let w = energies.len() / 10;
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    let e0 = mean(&energies[..w]);
    let e1 = mean(&energies[energies.len() - w..]);
    let drift = (e1 - e0).abs() / e0;
    assert!(drift < 1e-6, "relative energy drift {drift:e} over 1e5 steps");
}

#[test]
fn energy_error_of_a_colliding_gas_is_second_order_in_dt() {
    // Contacts that open and close put a kink in the force, so each impact leaves an O(dt²)
    // energy error of random sign: bounded and shrinking as dt², not a drift of the scheme.
    let law = Hooke { gamma_n: 0.0, gamma_t: 0.0, ..anchor_hooke() };
    let worst = |frac: f64| {
        let (disks, len) = gas(100, 7, 0.5);
        let dt = 4.8537e-3 / frac;
        let mut e = Engine::new(World::new(len, &disks, 1.0), dt, 0.2 * D, 0.0);
        let m = model(law, Frictionless, NoCohesion, Spin, NoGravity, still());
        let e0 = e.energy(&m);
        let mut worst = 0.0f64;
        for _ in 0..100 {
            e.run(&m, (1000.0 * frac / 50.0) as u64, u64::MAX, &mut NullSink).unwrap();
            worst = worst.max((e.energy(&m) / e0 - 1.0).abs());
        }
        worst
    };
    let (coarse, fine) = (worst(50.0), worst(200.0));
    assert!(coarse < 2e-3, "energy error {coarse:e} at t_c/50");
    assert!(fine < coarse / 8.0, "error {fine:e} at t_c/200 vs {coarse:e} at t_c/50: not second order");
}

#[test]
fn cover_alone_on_its_spring_oscillates_at_its_period() {
    let mc = 0.552;
    let kc = 10.0;
    let cover: Vec<Disk> = (0..40)
        .map(|i| Disk { mass: mc / 40.0, ..disk(DiskKind::Cover, (i as f64 + 0.5) * D, 1.0, 0.0, 0.0) })
        .collect();
    let period = 2.0 * std::f64::consts::PI * (mc / kc).sqrt();
    let dt = period / 200.0;
    let mut e = Engine::new(World::new(40.0 * D, &cover, mc), dt, 0.2 * D, 0.0);
    e.move_tether(0.01); // the tether 0.01 cm ahead: released from rest
    let m = model(anchor_hooke(), Frictionless, NoCohesion, NoSpin, NoGravity, SpringDrive { kc, profile: Profile { v: 0.0, ramp: 0.0 } });
    let x0 = e.world().cover().unwrap().x0;
    let mut crossings = Vec::new();
    let mut prev = e.world().cover().unwrap().x - x0;
    for k in 1..=(20.0 * period / dt) as u64 {
        e.run(&m, 1, u64::MAX, &mut NullSink).unwrap();
        let u = e.world().cover().unwrap().x - x0;
        if prev < 0.0 && u >= 0.0 {
            crossings.push(k as f64 * dt - dt * u / (u - prev));
        }
        prev = u;
    }
    let measured = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    assert!(crossings.len() >= 15);
    assert!((measured / period - 1.0).abs() < 0.005, "period {measured} s vs 2π√(M/K) = {period} s");
}

fn momentum_is_conserved<L: ContactLaw, F: Friction, C: Cohesion, Ro: Rotation>(law: L, f: F, c: C, r: Ro) {
    // No walls, no gravity: a dense cluster of grains, periodic in x.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let len = 30.0 * D;
    let disks: Vec<Disk> = (0..300)
        .map(|k| {
            let (cx, cy) = ((k % 30) as f64, (k / 30) as f64);
            disk(
                DiskKind::Mobile,
                (cx + 0.5) * D * 0.999,
                cy * D * 0.95,
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            )
        })
        .collect();
    let mut e = Engine::new(World::new(len, &disks, 1.0), 9.7e-5, 0.2 * D, 0.1 * D);
    let m = model(law, f, c, r, NoGravity, still());
    let p0 = e.world().momentum();
    let scale: f64 = (0..e.world().n_mobile()).map(|i| M * (e.world().vx()[i].abs() + e.world().vy()[i].abs())).sum();
    e.run(&m, 20_000, u64::MAX, &mut NullSink).unwrap();
    let p1 = e.world().momentum();
    assert!(((p1.0 - p0.0).abs() + (p1.1 - p0.1).abs()) < 1e-12 * scale, "momentum {p0:?} -> {p1:?}");
}

#[test]
fn newtons_third_law_conserves_momentum_for_every_effect() {
    let paper = PaperLaw { young: 14640.0, gamma: 70.0, kt_over_kn: 2.0 / 7.0, gamma_t_over_gamma_n: 0.5 };
    let coh = PaperCohesion { k: 300.0, range_fraction: 0.1 };
    momentum_is_conserved(anchor_hooke(), Coulomb { mu: 0.5 }, NoCohesion, Spin);
    momentum_is_conserved(paper, Coulomb { mu: 0.5 }, coh, Spin);
    momentum_is_conserved(paper, Frictionless, coh, NoSpin);
}

/// Two grains pressed together and sliding past each other along y; returns the history of the
/// tangential spring (s_y) at each step and the y force on the first grain.
fn sliding_pair(x_centre: f64, len: f64, skin: f64) -> Vec<(f64, f64)> {
    let pair = [
        disk(DiskKind::Mobile, x_centre - 0.0099, 0.5, 0.001, 0.05),
        disk(DiskKind::Mobile, x_centre + 0.0099, 0.5, -0.001, -0.05),
    ];
    let mut e = Engine::new(World::new(len, &pair, 1.0), 9.7e-5, skin, 0.0);
    let m = model(anchor_hooke(), Coulomb { mu: 0.5 }, NoCohesion, Spin, NoGravity, still());
    let mut out = Vec::new();
    for _ in 0..60 {
        e.run(&m, 1, u64::MAX, &mut NullSink).unwrap();
        let nl = &e.neighbors();
        let sy = if nl.is_empty() { 0.0 } else { nl.spring(0).1 };
        out.push((sy, e.world().fy()[0]));
    }
    out
}

#[test]
fn tangential_history_survives_the_periodic_wrap_and_rebuilds() {
    let len = 0.4;
    // The same contact in the middle of the cell and straddling x = 0 = L, with a skin so thin
    // that the list is rebuilt every few steps.
    let middle = sliding_pair(0.2, len, 1e-5);
    let wrapped = sliding_pair(0.0, len, 1e-5);
    assert!(middle.iter().any(|&(s, _)| s.abs() > 1e-5), "the test must build up a tangential spring");
    for (k, (a, b)) in middle.iter().zip(&wrapped).enumerate() {
        assert!((a.0 - b.0).abs() <= 1e-9 * a.0.abs().max(1e-9), "step {k}: shear {} vs {}", a.0, b.0);
        assert!((a.1 - b.1).abs() <= 1e-9 * a.1.abs().max(1e-6), "step {k}: force {} vs {}", a.1, b.1);
    }
}

#[test]
fn cell_list_equals_brute_force_on_random_packings() {
    for seed in 0..20u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let len = rng.gen_range(8.0..60.0) * D;
        let height = rng.gen_range(3.0..40.0) * D;
        let n = rng.gen_range(64..900);
        let disks: Vec<Disk> = (0..n)
            .map(|k| {
                let kind = match k % 7 {
                    0 => DiskKind::Bottom,
                    1 => DiskKind::Cover,
                    _ => DiskKind::Mobile,
                };
                Disk {
                    radius: R * rng.gen_range(0.5..1.5),
                    ..disk(kind, rng.gen_range(0.0..len), rng.gen_range(0.0..height), 0.0, 0.0)
                }
            })
            .collect();
        let w = World::new(len, &disks, 1.0);
        let mut nl = NeighborList::new(rng.gen_range(0.01..0.5) * D, if seed % 2 == 0 { 0.1 * D } else { 0.0 });
        nl.rebuild(&w).unwrap();
        assert_eq!(nl.pairs(), nl.brute_force_pairs(&w), "seed {seed}");
    }
}

#[test]
fn cohesive_bonds_forming_and_breaking_never_raise_the_energy() {
    // Undamped, frictionless, cohesive gas: bonds form at touch and break at s_c. The force is
    // continuous in r, so energy can only be lost (at bond formation), never gained.
    let law = Hooke { gamma_n: 0.0, gamma_t: 0.0, ..anchor_hooke() };
    let coh = PaperCohesion { k: 300.0, range_fraction: 0.1 };
    let (disks, len) = gas(100, 11, 0.5);
    let mut e = Engine::new(World::new(len, &disks, 1.0), 4.8537e-3 / 50.0, 0.2 * D, 0.1 * D);
    let m = model(law, Frictionless, coh, Spin, NoGravity, still());
    e.run(&m, 1, u64::MAX, &mut NullSink).unwrap();
    let mut last = e.energy(&m);
    let start = last;
    let mut breaks = 0;
    let mut bonded_before = e.neighbors().bonds();
    for _ in 0..3000 {
        e.run(&m, 10, u64::MAX, &mut NullSink).unwrap();
        let en = e.energy(&m);
        // Verlet's bounded energy error is ~1e-4 of the contact energy; allow that, no more.
        assert!(en <= last + 2e-4 * start.abs(), "energy rose from {last} to {en}");
        last = last.min(en);
        let bonded = e.neighbors().bonds();
        breaks += bonded_before.saturating_sub(bonded);
        bonded_before = bonded;
    }
    assert!(breaks > 0, "the test must see bonds break");
}

#[test]
fn constant_velocity_cover_has_no_clock_drift() {
    let mc = 0.552;
    let cover: Vec<Disk> = (0..40)
        .map(|i| Disk { mass: mc / 40.0, ..disk(DiskKind::Cover, (i as f64 + 0.5) * D, 1.0, 0.0, 0.0) })
        .collect();
    let dt = 9.7073339814023e-05;
    let v = 2.0 * D;
    let mut e = Engine::new(World::new(40.0 * D, &cover, mc), dt, 0.2 * D, 0.0);
    let x0 = e.world().cover().unwrap().x;
    let m = model(anchor_hooke(), Frictionless, NoCohesion, NoSpin, NoGravity, ConstantVelocity { profile: Profile { v, ramp: 0.0 } });
    let steps = 1_000_000;
    e.run(&m, steps, u64::MAX, &mut NullSink).unwrap();
    assert_eq!(e.step_number(), steps);
    assert_eq!(e.time(), steps as f64 * dt);
    let x = e.world().cover().unwrap().x;
    assert!((x - (x0 + v * steps as f64 * dt)).abs() < 1e-12, "x = {x}");
}


#[test]
fn the_guard_stops_an_impact_that_overlaps_beyond_d_over_4() {
    // Head-on at 6 cm/s: δ_max ≈ v/ω₀ ≈ 0.46 d for the anchor stiffness. The run must stop with
    // the step, the time and both disks named, not continue into garbage.
    let pair = [disk(DiskKind::Mobile, 0.5 - 0.0105, 0.5, 3.0, 0.0), disk(DiskKind::Mobile, 0.5 + 0.0105, 0.5, -3.0, 0.0)];
    let mut e = Engine::new(World::new(1.0, &pair, 1.0), 9.7e-5, 0.2 * D, 0.0);
    let m = model(anchor_hooke(), Coulomb { mu: 0.5 }, NoCohesion, Spin, NoGravity, still());
    let err = e.run(&m, 1000, u64::MAX, &mut NullSink).unwrap_err();
    match &err {
        slipmap_engine::RunError::Overlap { i, j, overlap_d, step, time_s, overloads } => {
            assert_eq!((*i, *j), (0, 1));
            // Still closing at ~0.84 of 6 cm/s: an impact between two grains.
            assert_eq!(overloads.len(), 1);
            assert_eq!(overloads[0].kind, slipmap_engine::PairKind::GrainGrain);
            assert!(overloads[0].impact && overloads[0].approach_cm_s > 3.0, "{overloads:?}");
            assert!(*overlap_d > 0.25 && *overlap_d < 0.3, "stopped at the first step past the bound: {overlap_d}");
            assert!(*step > 0 && (*time_s - *step as f64 * 9.7e-5).abs() < 1e-12);
        }
        other => panic!("expected an overlap error, got {other:?}"),
    }
    assert!(err.to_string().contains("disks 0 and 1 (grain-grain, an impact)"), "{err}");
}

#[test]
fn a_non_finite_state_is_reported_not_propagated() {
    let pair = [disk(DiskKind::Mobile, 0.5, 0.5, f64::NAN, 0.0), disk(DiskKind::Mobile, 0.7, 0.5, 0.0, 0.0)];
    let mut e = Engine::new(World::new(1.0, &pair, 1.0), 9.7e-5, 0.2 * D, 0.0);
    let m = model(anchor_hooke(), Coulomb { mu: 0.5 }, NoCohesion, Spin, NoGravity, still());
    match e.run(&m, 10, u64::MAX, &mut NullSink) {
        Err(slipmap_engine::RunError::NonFinite { disk, .. }) => assert_eq!(disk, 0),
        other => panic!("expected a non-finite error, got {other:?}"),
    }
}

#[test]
fn collisions_agree_with_the_lammps_twin() {
    // Runs ../../scripts/lammps/collision.in (the anchors' twin) when LAMMPS is installed.
    let Ok(lmp) = which_lmp() else {
        // Under CI (.ci/run installs lammps) a missing `lmp` is a broken set-up, not a skip.
        assert!(std::env::var("CI").as_deref() != Ok("true"), "CI=true: this test needs `lmp` (apt-get install lammps) and must not skip");
        eprintln!("SKIPPED collisions_agree_with_the_lammps_twin: no `lmp` on PATH (apt-get install lammps)");
        return;
    };
    let dir = std::env::temp_dir().join(format!("slipmap-lmp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scripts/lammps/collision.in");
    let out = std::process::Command::new(lmp)
        .args(["-in", input, "-log", "none"])
        .env("OMP_NUM_THREADS", "1")
        .current_dir(&dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let field = |line: &str, key: &str| -> f64 {
        let l = text.lines().find(|l| l.starts_with("MEASURED") && l.contains(line)).expect("MEASURED line");
        let after = &l[l.find(key).unwrap() + key.len()..];
        after.split_whitespace().next().unwrap().parse().unwrap()
    };
    let (e_gg, n_gg) = (field("grain-grain", "e = "), field("grain-grain", "contact steps = "));
    let (e_gw, n_gw) = (field("grain-wall", "e = "), field("grain-wall", "contact steps = "));
    let law = anchor_hooke();
    let dt = 4.85366699070115e-3 / 50.0;
    let pair = [disk(DiskKind::Mobile, -0.0105 + 0.5, 0.5, 0.1, 0.0), disk(DiskKind::Mobile, 0.0105 + 0.5, 0.5, -0.1, 0.0)];
    let (e, t, _) = impact(law, &pair, (-1.0, 0.0), 515, dt);
    assert!((e - e_gg).abs() < 0.005, "grain-grain e: slipmap {e}, LAMMPS {e_gg}");
    assert!((t / dt - n_gg).abs() <= 1.0, "grain-grain contact: slipmap {} steps, LAMMPS {n_gg}", t / dt);
    let wall = [disk(DiskKind::Mobile, 0.5, 0.5 + 0.0205, 0.0, -0.1), disk(DiskKind::Bottom, 0.5, 0.5, 0.0, 0.0)];
    let (e, t, _) = impact(law, &wall, (0.0, 1.0), 515, dt);
    assert!((e - e_gw).abs() < 0.005, "grain-wall e: slipmap {e}, LAMMPS {e_gw}");
    assert!((t / dt - n_gw).abs() <= 1.0, "grain-wall contact: slipmap {} steps, LAMMPS {n_gw}", t / dt);
}

fn which_lmp() -> Result<String, ()> {
    std::env::var("PATH")
        .unwrap_or_default()
        .split(':')
        .map(|p| format!("{p}/lmp"))
        .find(|p| std::path::Path::new(p).exists())
        .ok_or(())
}

#[test]
fn every_instruction_set_gives_the_same_bytes() {
    // The step is compiled once per vector width (isa.rs); the arithmetic is the same IEEE
    // operations in the same order, so every build must give bit-identical states, with every
    // effect on (friction with sliding, rotation, cohesion forming and breaking, gravity).
    use slipmap_engine::Isa;
    let law = anchor_hooke();
    let coh = PaperCohesion { k: 300.0, range_fraction: 0.1 };
    let (disks, len) = gas(200, 5, 0.4);
    let m = model(law, Coulomb { mu: 0.5 }, coh, Spin, Weight { g: 20.0 }, still());
    let run = |isa: Isa| -> Option<World> {
        let mut e = Engine::new(World::new(len, &disks, 1.0), 4.8537e-3 / 50.0, 0.2 * D, 0.1 * D);
        if !e.set_isa(isa) {
            return None;
        }
        e.run(&m, 4000, u64::MAX, &mut NullSink).unwrap();
        Some(e.into_world())
    };
    let base = run(Isa::Baseline).unwrap();
    let bits = |w: &World| -> Vec<u64> {
        [&w.x(), &w.y(), &w.vx(), &w.vy(), &w.omega(), &w.fx(), &w.fy(), &w.torque()].iter().flat_map(|v| v.iter().map(|f| f.to_bits())).collect()
    };
    let mut compared = 0;
    for isa in [Isa::Avx2, Isa::Avx512] {
        if let Some(w) = run(isa) {
            assert!(bits(&w) == bits(&base), "{isa:?} differs from the baseline build");
            compared += 1;
        }
    }
    eprintln!("compared {compared} vector builds with the baseline");
    // Not vacuous: a CPU with AVX2 (with AVX-512) must have compared one (two) vector builds.
    let expected = [Isa::Avx2, Isa::Avx512].iter().filter(|i| i.supported()).count();
    assert_eq!(compared, expected, "vector builds compared");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        assert!(compared >= 1, "this CPU has AVX2: its vector build must be compared");
    }
}

#[test]
fn every_thread_count_gives_the_same_bytes() {
    // The threaded pair kernel (contact.rs, `pair_contacts_threaded`) sums each disk's forces in
    // the one-thread kernel's order, so any thread count gives bit-identical states: with every
    // effect on (friction with sliding, rotation, cohesion forming and breaking, gravity), and
    // without rotation and cohesion (the torque left alone, no bonds). Thread counts that cut
    // the list into uneven stretches (3, 7) and more threads than blocks (the 24-disk gas).
    let law = anchor_hooke();
    let bits = |w: &World| -> Vec<u64> {
        [&w.x(), &w.y(), &w.vx(), &w.vy(), &w.omega(), &w.fx(), &w.fy(), &w.torque()].iter().flat_map(|v| v.iter().map(|f| f.to_bits())).collect()
    };
    for (n, seed) in [(200, 5), (24, 6)] {
        let (disks, len) = gas(n, seed, 0.4);
        let all = model(law, Coulomb { mu: 0.5 }, PaperCohesion { k: 300.0, range_fraction: 0.1 }, Spin, Weight { g: 20.0 }, still());
        let plain = model(law, Coulomb { mu: 0.5 }, NoCohesion, NoSpin, Weight { g: 20.0 }, still());
        let run_all = |threads: usize| -> (World, f64) {
            let mut e = Engine::new(World::new(len, &disks, 1.0), 4.8537e-3 / 50.0, 0.2 * D, 0.1 * D);
            e.set_threads(threads).unwrap();
            e.run(&all, 4000, u64::MAX, &mut NullSink).unwrap();
            let ov = e.max_overlap();
            (e.into_world(), ov)
        };
        let run_plain = |threads: usize| -> (World, f64) {
            let mut e = Engine::new(World::new(len, &disks, 1.0), 4.8537e-3 / 50.0, 0.2 * D, 0.0);
            e.set_threads(threads).unwrap();
            e.run(&plain, 4000, u64::MAX, &mut NullSink).unwrap();
            let ov = e.max_overlap();
            (e.into_world(), ov)
        };
        let (one, ov1) = run_all(1);
        let (one_plain, ovp1) = run_plain(1);
        assert!(ov1 > 0.0 && ovp1 > 0.0, "the gas must collide for the test to mean anything");
        for threads in [2, 3, 7] {
            let (w, ov) = run_all(threads);
            assert!(bits(&w) == bits(&one), "{n} disks, every effect: {threads} threads differ from one");
            assert_eq!(ov.to_bits(), ov1.to_bits(), "{n} disks: largest overlap with {threads} threads");
            let (w, ov) = run_plain(threads);
            assert!(bits(&w) == bits(&one_plain), "{n} disks, no rotation or cohesion: {threads} threads differ from one");
            assert_eq!(ov.to_bits(), ovp1.to_bits(), "{n} disks, no rotation: largest overlap with {threads} threads");
        }
    }
}

/// A hand-rolled velocity Verlet over the mobile disks around the engine's pair kernel, so a test
/// can add an external force and look at each pair's spring before and after the kernel.
struct Bench<L, F, C, Ro> {
    w: World,
    nl: NeighborList,
    block: Box<slipmap_engine::contact::Block>,
    m: slipmap_engine::law::Model<L, F, C, Ro, NoGravity, ConstantVelocity>,
    dt: f64,
}

impl<L: ContactLaw, F: Friction, C: Cohesion, Ro: Rotation> Bench<L, F, C, Ro> {
    fn new(disks: &[Disk], len: f64, law: L, f: F, c: C, r: Ro, dt: f64) -> Self {
        let w = World::new(len, disks, 1.0);
        let mut nl = NeighborList::new(0.2 * D, 0.1 * D);
        nl.rebuild(&w).unwrap();
        let mut b = Bench { w, nl, block: Default::default(), m: model(law, f, c, r, NoGravity, still()), dt };
        b.forces();
        b
    }
    fn forces(&mut self) {
        if self.nl.needs_rebuild(&self.w) {
            self.nl.rebuild(&self.w).unwrap();
        }
        slipmap_engine::contact::clear_forces::<Ro>(&mut self.w);
        slipmap_engine::contact::pair_contacts(&mut self.w, &mut self.nl, &mut self.block, &self.m, self.dt);
    }
    /// One step with an external force `ext` on disk 0; `held` disks do not move.
    fn step(&mut self, ext: (f64, f64), held: usize) {
        let h = 0.5 * self.dt;
        let n = self.w.n_mobile() - held;
        let kick = |w: &mut World, ext: (f64, f64)| {
            for i in 0..n {
                let (ex, ey) = if i == 0 { ext } else { (0.0, 0.0) };
                let mut omega = w.omega()[i];
                if Ro::ON {
                    omega += w.torque()[i] / (0.5 * w.mass()[i] * w.radius()[i] * w.radius()[i]) * h;
                }
                let vx = w.vx()[i] + (w.fx()[i] + ex) * w.inv_mass()[i] * h;
                let vy = w.vy()[i] + (w.fy()[i] + ey) * w.inv_mass()[i] * h;
                w.set_grain_velocity(i, vx, vy, omega);
            }
        };
        kick(&mut self.w, ext);
        for i in 0..n {
            let w = &mut self.w;
            w.move_grain(i, w.x()[i] + w.vx()[i] * self.dt, w.y()[i] + w.vy()[i] * self.dt);
        }
        self.forces();
        kick(&mut self.w, ext);
    }
}

/// Equilibrium overlap of a bonded `hooke` pair with no load: k_n δ = F_coh(d̄ − δ) (eq. 6).
fn bonded_equilibrium(kn: f64, coh: &PaperCohesion) -> f64 {
    let mut delta = 0.0;
    for _ in 0..100 {
        delta = coh.force(D - delta, D, 0.1 * D) / kn;
    }
    delta
}

#[test]
fn cohesion_friction_cap() {
    // (a) A bonded grain resting against a held one (the normal along x), loaded along y. The
    // contact carries F_el = k_n δ = F_coh; the cap is μ (F_el + F_coh) (PHYSICS.md §2.5, LAMMPS
    // DMT): below it the grain holds, above it it slides. Before the fix the cap was μ|F_el − F_coh| ≈ 0.
    let law = anchor_hooke();
    let coh = PaperCohesion { k: 300.0, range_fraction: 0.1 };
    let mu = 0.5;
    let delta = bonded_equilibrium(law.kn, &coh);
    let cap = mu * (law.kn * delta + coh.force(D - delta, D, 0.1 * D));
    assert!(cap > 0.2, "the bond must make a real cap: {cap} dyn");
    let slide = |fraction: f64| -> (f64, bool) {
        let held = Disk { mass: 1e9, ..disk(DiskKind::Mobile, 0.5, 0.5, 0.0, 0.0) };
        let pair = [disk(DiskKind::Mobile, 0.5 + D - delta, 0.5, 0.0, 0.0), held];
        let mut b = Bench::new(&pair, 1.0, law, Coulomb { mu }, coh, NoSpin, 4.8537e-3 / 50.0);
        // The load rises over 0.3 s (12 periods of the tangential spring), so its overshoot
        // does not test the cap dynamically; then it is held for 1.6 s.
        for k in 0..20_000 {
            let ramp = (k as f64 * b.dt / 0.3).min(1.0);
            b.step((0.0, -fraction * cap * ramp), 1);
        }
        ((b.w.y()[0] - 0.5).abs() / D, b.nl.bonds() > 0)
    };
    let ((held, bonded), (slid, _)) = (slide(0.9), slide(1.1));
    assert!(bonded, "the held pair stays bonded");
    // Held: only the tangential spring's stretch, 0.9 cap / k_t ≈ 0.07 d.
    assert!(held < 0.1, "at 0.9 of the cap the grain moved {held} d: it should hold");
    assert!(slid > 1.0, "at 1.1 of the cap the grain moved {slid} d: it should slide");

    // (b) Friction never does positive work on the slip: for every touching pair, the tangential
    // force f_t = −(k_t s + c_t v_t) (after the cap) times the slip the cap removed from the
    // spring, s_trial − s, is ≤ 0. A cohesive, frictional, rotating, damped gas.
    let (disks, len) = gas(100, 21, 0.5);
    let mut b = Bench::new(&disks, len, law, Coulomb { mu }, coh, Spin, 4.8537e-3 / 50.0);
    let (mut slips, mut worst) = (0u64, 0.0f64);
    for _ in 0..6000 {
        // The kernel's inputs for each pair, the step's first half-kick and drift done by hand.
        let h = 0.5 * b.dt;
        let n = b.w.n_mobile();
        let kick = |w: &mut World| {
            for i in 0..n {
                let vx = w.vx()[i] + w.fx()[i] * w.inv_mass()[i] * h;
                let vy = w.vy()[i] + w.fy()[i] * w.inv_mass()[i] * h;
                let omega = w.omega()[i] + w.torque()[i] / (0.5 * M * R * R) * h;
                w.set_grain_velocity(i, vx, vy, omega);
            }
        };
        kick(&mut b.w);
        for i in 0..n {
            let w = &mut b.w;
            w.move_grain(i, w.x()[i] + w.vx()[i] * b.dt, w.y()[i] + w.vy()[i] * b.dt);
        }
        if b.nl.needs_rebuild(&b.w) {
            b.nl.rebuild(&b.w).unwrap();
        }
        let before: Vec<(f64, f64)> = (0..b.nl.len()).map(|k| b.nl.spring(k)).collect();
        slipmap_engine::contact::clear_forces::<Spin>(&mut b.w);
        slipmap_engine::contact::pair_contacts(&mut b.w, &mut b.nl, &mut b.block, &b.m, b.dt);
        let w = &b.w;
        for k in 0..b.nl.len() {
            let (i, j) = b.nl.pair(k);
            let (dx, dy) = (w.wrap_dx(w.x()[i] - w.x()[j]), w.y()[i] - w.y()[j]);
            let r = (dx * dx + dy * dy).sqrt();
            let rsum = w.radius()[i] + w.radius()[j];
            if r >= rsum {
                continue;
            }
            let rinv = 1.0 / r;
            let (nx, ny) = (dx * rinv, dy * rinv);
            let (dvx, dvy) = (w.vx()[i] - w.vx()[j], w.vy()[i] - w.vy()[j]);
            let vn = dvx * nx + dvy * ny;
            let wr = w.radius()[i] * w.omega()[i] + w.radius()[j] * w.omega()[j];
            let (vtx, vty) = (dvx - vn * nx + ny * wr, dvy - vn * ny - nx * wr);
            let (mut tx, mut ty) = (before[k].0 + vtx * b.dt, before[k].1 + vty * b.dt);
            let rsht = tx * nx + ty * ny;
            (tx, ty) = (tx - rsht * nx, ty - rsht * ny);
            let (sx, sy) = b.nl.spring(k);
            let meff = b.nl.reduced_mass(k);
            let (kt, ct) = law.tangential(r, rsum, meff);
            let (ftx, fty) = (-(kt * sx + ct * vtx), -(kt * sy + ct * vty));
            let slip = ((tx - sx), (ty - sy));
            // A slip, not the round-off of this reconstruction: more than 1e-6 of the spring.
            if slip.0.abs() + slip.1.abs() > 1e-6 * (tx.abs() + ty.abs()) && ftx.hypot(fty) > 0.0 {
                slips += 1;
                let power = (ftx * slip.0 + fty * slip.1) / b.dt;
                let c = power / (ftx.hypot(fty) * slip.0.hypot(slip.1) / b.dt);
                worst = worst.max(c);
            }
        }
        kick(&mut b.w);
    }
    assert!(slips > 100, "the run must slide: {slips} sliding contact-steps");
    assert!(worst <= 1e-9, "friction did positive work on the slip: cos(f_t, slip) = {worst}");
}

#[test]
fn limit_damping_keeps_a_separating_overdamped_contact_from_pulling() {
    // The paper's law is overdamped (ζ ≈ 1.34): two grains flying apart from an overlap feel
    // spring − dashpot < 0, a pull, unless limit_damping floors the contact force at 0 (LAMMPS).
    use slipmap_engine::law::LimitDamping;
    let law = PaperLaw { young: 14640.0, gamma: 70.0, kt_over_kn: 2.0 / 7.0, gamma_t_over_gamma_n: 0.5 };
    let pair = |v: f64| [disk(DiskKind::Mobile, 0.5 - 0.0099, 0.5, -v, 0.0), disk(DiskKind::Mobile, 0.5 + 0.0099, 0.5, v, 0.0)];
    let fx0 = |p: &[Disk; 2], limited: bool| -> f64 {
        if limited {
            Bench::new(p, 1.0, LimitDamping(law), Frictionless, NoCohesion, NoSpin, 1e-4).w.fx()[0]
        } else {
            Bench::new(p, 1.0, law, Frictionless, NoCohesion, NoSpin, 1e-4).w.fx()[0]
        }
    };
    // Separating fast: as written, disk 0 (on the left) is pulled to the right (+x).
    let sep = pair(1.0);
    assert!(fx0(&sep, false) > 0.0, "eq. 1 as written pulls a fast-separating contact");
    assert_eq!(fx0(&sep, true), 0.0, "limit_damping: no pull");
    // Approaching, or separating slowly, nothing changes, to the bit.
    for p in [pair(-1.0), pair(1e-4)] {
        assert!(fx0(&p, false) < 0.0);
        assert_eq!(fx0(&p, false).to_bits(), fx0(&p, true).to_bits());
    }
}

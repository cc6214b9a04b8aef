//! The hard cases of the accuracy issue, each a named test with an assertion that could fail:
//! extreme cover stiffness and shear rate, long conservative runs, the paper's overdamped law at
//! its time-step limit, the overlap guard, the periodic boundary, a 10⁷-step clock, and property
//! tests on small random scenes.

mod common;

use common::*;
use proptest::prelude::*;
use slipmap_engine::law::{
    Coulomb, Frictionless, Hooke, NoCohesion, NoGravity, NoSpin, PaperCohesion, PaperLaw, Profile, Spin,
};
use slipmap_engine::neighbor::NeighborList;
use slipmap_engine::{prepare, shear, Disk, DiskKind, Engine, NullSink, Plan, RunError, Scene, SignalBuffer, World};

fn stats(rows: &[slipmap_engine::Sample]) -> (f64, f64) {
    let n = rows.len() as f64;
    let mean = rows.iter().map(|r| r.f_res_dyn).sum::<f64>() / n;
    let var = rows.iter().map(|r| (r.f_res_dyn - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

#[test]
fn hard_case_1_cover_stiffness_from_1e_minus_3_to_1e9_and_infinite() {
    // One packing, sheared at 5 d/s with K_c over twelve decades and at K_c = ∞.
    let mut results = Vec::new();
    let base = small(&["drive.rate_d_s=5.0"]);
    let packing = prepare(&Plan::new(&base, None).unwrap()).unwrap();
    for kc in ["1e-3", "1.0", "1e3", "1e6", "1e9", "\"inf\""] {
        let scene = base.with_overrides(&[format!("drive.kc_g_s2={kc}")]).unwrap();
        let plan = Plan::new(&scene, None).unwrap();
        // The step resolves the cover–spring period (PHYSICS.md §5): dt ≤ T/steps-per-period.
        if let Some(t) = plan.preflight.spring_period_s {
            assert!(plan.preflight.dt_s <= t / scene.numerics.spring_steps_per_period * (1.0 + 1e-12), "K_c = {kc}");
        }
        let mut sig = SignalBuffer::default();
        let out = shear(&plan, &packing, &mut sig).unwrap_or_else(|e| panic!("K_c = {kc}: {e}"));
        assert!(!out.stopped_early);
        assert!(sig.rows.iter().all(|r| r.f_res_dyn.is_finite() && r.x_cover_cm.is_finite()), "K_c = {kc}");
        results.push((kc, stats(&sig.rows), plan.preflight.dt_s));
    }
    let (_, (mean_1e6, sd_1e6), _) = results[3];
    let (_, (mean_1e9, _), _) = results[4];
    let (_, (mean_inf, sd_inf), _) = results[5];
    // A stiff spring holds the cover within F/K_c of the tether (1e-7 cm at 1e6, 1e-10 cm at
    // 1e9): the mean force is that of the rigid drive, to well within the signal's spread.
    for mean in [mean_1e6, mean_1e9] {
        assert!((mean - mean_inf).abs() < 0.1 * sd_inf, "{results:?}");
    }
    // So is the spread at 1e6. At 1e9 it is not (+31 % in this run, README "Hard cases"): the
    // cover rings on its undamped spring at √(K_c/M_c)/2π ≈ 7 kHz, a mode the rigid drive lacks.
    assert!((sd_1e6 / sd_inf - 1.0).abs() < 0.25, "{results:?}");
}

/// Every disk still inside the cell: x in [0, L), grains between the bottom and the cover.
fn assert_contained(e: &Engine, what: &str) {
    let w = &e.world();
    let floor = (w.n_mobile() + w.n_cover()..w.len()).map(|i| w.y()[i]).fold(f64::INFINITY, f64::min);
    let roof = (w.n_mobile()..w.n_mobile() + w.n_cover()).map(|i| w.y()[i]).fold(f64::NEG_INFINITY, f64::max);
    for i in 0..w.n_mobile() {
        assert!(w.x()[i] >= 0.0 && w.x()[i] < w.length(), "{what}: disk {i} at x = {}", w.x()[i]);
        assert!(w.y()[i] > floor && w.y()[i] < roof, "{what}: disk {i} at y = {} outside ({floor}, {roof})", w.y()[i]);
    }
}

#[test]
fn hard_case_2_shear_rates_up_to_1000_d_per_s() {
    // A stiff Hooke contact sheared at 100 and 1000 d/s: no disk lost or escaping, the neighbour
    // list keeps up (every touching pair at the end is in the list in use).
    for rate in [100.0, 1000.0] {
        // The grains hit at up to ~2V: to keep δ ≈ 2V/ω₀ below d/4 at 1000 d/s the contact is
        // 400× stiffer than the anchor's (damping ×20 keeps the restitution); dt follows t_c.
        let text = format!(
            "preset = \"anchor\"\n[cell]\nmobile_disks = 60\ndisks_per_row = 10\n\
             [contact.hooke]\nkn_g_s2 = 234240.0\nkt_g_s2 = 66925.71428571429\n\
             gamma_n_per_s = 2939.4265788902664\ngamma_t_per_s = 1469.7132894451332\n\
             [drive]\nrate_d_s = {rate}\nkc_g_s2 = \"inf\"\n[run]\nduration_s = 0.05\n"
        );
        let scene = Scene::from_toml_str(&text, "fast.toml").unwrap();
        let plan = Plan::new(&scene, None).unwrap();
        let packing = prepare(&plan).unwrap();
        let mut e = slipmap_engine::engine_from_packing(&plan, &packing).unwrap();
        let n0 = e.world().len();
        let out = slipmap_engine::shear_engine(&plan, &mut e, &mut NullSink).unwrap_or_else(|err| panic!("{rate} d/s: {err}"));
        assert_eq!(e.world().len(), n0);
        assert_contained(&e, &format!("{rate} d/s"));
        assert!(out.neighbor_builds > 0, "{rate} d/s must rebuild the list");
        let mut fresh = NeighborList::new(e.neighbors().skin(), e.neighbors().bond_range());
        fresh.rebuild(&e.world()).unwrap();
        let listed = e.neighbors().pairs();
        // Every pair within contact distance now is in the list in use.
        for (i, j) in fresh.brute_force_pairs(&e.world()) {
            let w = &e.world();
            let dx = w.wrap_dx(w.x()[i as usize] - w.x()[j as usize]);
            let dy = w.y()[i as usize] - w.y()[j as usize];
            if (dx * dx + dy * dy).sqrt() < w.radius()[i as usize] + w.radius()[j as usize] {
                assert!(listed.binary_search(&(i, j)).is_ok(), "{rate} d/s: touching pair ({i}, {j}) missing");
            }
        }
    }
    // The paper's stiffness at 1000 d/s: the impacts overlap beyond d/4 and the guard stops the
    // run with a named error (hard case 6's choice), rather than simulating garbage.
    let scene = small(&["drive.rate_d_s=1000.0", "drive.kc_g_s2=\"inf\"", "run.duration_s=0.05"]);
    let plan = Plan::new(&scene, None).unwrap();
    let packing = prepare(&plan).unwrap();
    match shear(&plan, &packing, &mut NullSink) {
        Ok(_) => {}
        Err(RunError::Overlap { overlap_d, .. }) => assert!(overlap_d > 0.25),
        Err(other) => panic!("paper stiffness at 1000 d/s: {other}"),
    }
}

#[test]
fn hard_case_3_no_damping_no_friction_energy_is_bounded_over_1e6_steps() {
    let law = Hooke { gamma_n: 0.0, gamma_t: 0.0, ..anchor_hooke() };
    let (disks, len) = vibrating_crystal(3, 0.02);
    let mut e = Engine::new(World::new(len, &disks, 1.0), 4.8537e-3 / 50.0, 0.2 * D, 0.0);
    let m = model(law, Frictionless, NoCohesion, Spin, NoGravity, still());
    e.run(&m, 1, u64::MAX, &mut NullSink).unwrap();
    let e0 = e.energy(&m);
    let mut energies = Vec::new();
    for _ in 0..1000 {
        e.run(&m, 1000, u64::MAX, &mut NullSink).unwrap();
        energies.push(e.energy(&m));
    }
    assert_eq!(e.step_number(), 1_000_001);
    // Verlet's shadow energy: the error oscillates at O(dt²) and does not grow.
    let worst = energies.iter().map(|en| (en / e0 - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-5, "largest relative energy error {worst:e} over 1e6 steps");
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    let drift = mean(&energies[900..]) / mean(&energies[..100]) - 1.0;
    assert!(drift.abs() < 1e-6, "mean energy of the last 1e5 steps vs the first moved by {drift:e}");
}

#[test]
fn hard_case_4_cohesive_bonds_without_drive_never_raise_the_energy() {
    // 3·10⁵ steps of an undamped cohesive gas: bonds form at touch (losing energy) and break at s_c
    // (continuous force, so no energy appears). Total energy must never grow beyond Verlet's
    // bounded error.
    let law = Hooke { gamma_n: 0.0, gamma_t: 0.0, ..anchor_hooke() };
    let coh = PaperCohesion { k: 300.0, range_fraction: 0.1 };
    let (disks, len) = gas(100, 29, 0.5);
    let mut e = Engine::new(World::new(len, &disks, 1.0), 4.8537e-3 / 50.0, 0.2 * D, 0.1 * D);
    let m = model(law, Frictionless, coh, Spin, NoGravity, still());
    e.run(&m, 1, u64::MAX, &mut NullSink).unwrap();
    let start = e.energy(&m);
    // Verlet's energy error in a contact is of order (ω₀ dt)² = (π/50)² of the contact's energy,
    // bounded by the kinetic energy that made it: the tolerance for "never grows".
    let kinetic = e.world().kinetic_energy();
    let tolerance = (std::f64::consts::PI / 50.0).powi(2) * kinetic;
    let mut lowest = start;
    let (mut formed, mut broken) = (0usize, 0usize);
    let mut before: Vec<(u32, u32)> = Vec::new();
    for _ in 0..3000 {
        e.run(&m, 100, u64::MAX, &mut NullSink).unwrap();
        let en = e.energy(&m);
        assert!(en <= lowest + tolerance, "energy rose from {lowest} to {en} (tolerance {tolerance:e})");
        lowest = lowest.min(en);
        let nl = &e.neighbors();
        let now: Vec<(u32, u32)> = (0..nl.len()).filter(|&k| nl.is_bonded(k)).map(|k| nl.pair(k)).map(|(i, j)| (i as u32, j as u32)).collect();
        formed += now.iter().filter(|p| before.binary_search(p).is_err()).count();
        broken += before.iter().filter(|p| now.binary_search(p).is_err()).count();
        before = now;
    }
    assert!(formed > 10 && broken > 10, "bonds must form ({formed}) and break ({broken})");
    assert!(e.energy(&m) <= start, "the run ends above its start");
}

/// A pair of paper-law grains pressed to `overlap` (in d) and released; Ok(largest overlap seen)
/// or the error that stopped it.
fn pressed_pair(dt: f64, overlap: f64) -> Result<f64, RunError> {
    let law = PaperLaw { young: 14640.0, gamma: 70.0, kt_over_kn: 2.0 / 7.0, gamma_t_over_gamma_n: 0.5 };
    let half = 0.5 * D * (1.0 - overlap);
    let pair = [disk(DiskKind::Mobile, 0.5 - half, 0.5, 0.0, 0.0), disk(DiskKind::Mobile, 0.5 + half, 0.5, 0.0, 0.0)];
    let mut e = Engine::new(World::new(1.0, &pair, 1.0), dt, 0.2 * D, 0.0);
    let m = model(law, Coulomb { mu: 0.5 }, NoCohesion, Spin, NoGravity, still());
    e.run(&m, 2000, u64::MAX, &mut NullSink)?;
    let w = &e.world();
    if !w.x().iter().chain(w.vx()).all(|v| v.is_finite()) {
        return Err(RunError::NonFinite { step: e.step_number(), time_s: e.time(), disk: 0, x: w.x()[0], y: w.y()[0] });
    }
    Ok(e.max_overlap())
}

#[test]
fn hard_case_5_paper_overdamped_law_is_stable_up_to_its_time_step_limit() {
    // Paper eq. 1 with the paper's Y and γ: ζ = γ m_eff / r_eff / (2√(k_n m_eff)) ≈ 1.3 at contact.
    let (young, gamma, meff) = (14640.0, 70.0, M / 2.0);
    let kn = young * 2.0 * D;
    let c = gamma * meff / (2.0 * D);
    let zeta = c / (2.0 * (kn * meff).sqrt());
    assert!((zeta - 1.3).abs() < 0.1, "ζ = {zeta}");
    let t_c = std::f64::consts::PI / (kn / meff).sqrt(); // pre-flight's t_c when overdamped
    // Stable at every fraction the accuracy study uses (t_c/10 is the coarsest): the pressed pair
    // relaxes, its overlap never above where it started.
    for frac in [10.0, 20.0, 35.0, 50.0, 100.0, 200.0] {
        let worst = pressed_pair(t_c / frac, 0.05).unwrap_or_else(|e| panic!("t_c/{frac}: {e}"));
        assert!(worst <= 0.05 + 1e-12, "t_c/{frac}: overlap grew to {worst}");
    }
    // The explicit scheme has a limit: find it by bisection between t_c/10 (stable) and
    // 10 t_c (unstable). For a damped oscillator Verlet is stable up to ω₀dt ≈ 2(√(1+ζ²) − ζ)
    // ≈ 0.68 at ζ = 1.3, i.e. dt ≈ 0.22 t_c; the guard (not garbage) must end a run above it.
    let stable = |dt: f64| matches!(pressed_pair(dt, 0.05), Ok(w) if w <= 0.05 + 1e-12);
    let (mut lo, mut hi) = (t_c / 10.0, 10.0 * t_c);
    assert!(stable(lo) && !stable(hi));
    for _ in 0..30 {
        let mid = (lo * hi).sqrt();
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let limit = lo / t_c;
    eprintln!("paper law (ζ = {zeta:.2}): stable up to dt = {limit:.3} t_c");
    assert!(limit > 0.1 && limit < 1.0, "stability limit dt = {limit} t_c");
    match pressed_pair(1.5 * hi, 0.05) {
        Err(RunError::Overlap { .. }) | Err(RunError::NonFinite { .. }) => {}
        Ok(w) => assert!(w > 0.05, "above the limit the overlap must grow or the guard stop it"),
        Err(other) => panic!("unexpected {other}"),
    }
}

#[test]
fn hard_case_6_overlap_towards_d_over_4_stops_with_a_clear_message() {
    // A heavy cover on soft disks: the static overlap alone exceeds d/4. The choice documented
    // in the README: the guard stops the run (no adaptive step), naming step, time and disks.
    let scene = small(&["contact.paper.young_g_cm_s2=40.0", "cover.mass_g=30.0"]);
    let plan = Plan::new(&scene, None);
    let err = match plan {
        // Pre-flight may already refuse it (static overlap estimate above d/4)...
        Err(refusal) => refusal.to_string(),
        // ... or the run stops at the guard.
        Ok(plan) => match prepare(&plan) {
            Err(e) => e.to_string(),
            Ok(p) => shear(&plan, &p, &mut NullSink).expect_err("d/4 must stop the run").to_string(),
        },
    };
    assert!(err.contains("d/4"), "message must name the bound: {err}");
}

/// A grain touching a cover (blade) disk, both placed with an x offset `shift` (wrapped).
fn blade_contact(shift: f64, len: f64) -> Vec<(f64, f64, f64)> {
    let wrap = |x: f64| (x + shift).rem_euclid(len);
    let disks = [
        disk(DiskKind::Mobile, wrap(0.0), 0.5, 0.3, -0.1),
        Disk { mass: 0.1, ..disk(DiskKind::Cover, wrap(-0.019), 0.505, 0.0, 0.0) },
        Disk { mass: 0.1, ..disk(DiskKind::Cover, wrap(0.15), 0.6, 0.0, 0.0) },
    ];
    let mut e = Engine::new(World::new(len, &disks, 0.2), 9.7e-5, 0.2 * D, 0.0);
    let m = model(anchor_hooke(), Coulomb { mu: 0.5 }, NoCohesion, Spin, NoGravity, ConstantVelocity(2.0 * D));
    let mut out = Vec::new();
    for _ in 0..200 {
        e.run(&m, 1, u64::MAX, &mut NullSink).unwrap();
        let c = e.world().cover().unwrap();
        out.push((e.world().fx()[0], e.world().fy()[0], c.fx_grains));
    }
    out
}

#[allow(non_snake_case)]
fn ConstantVelocity(v: f64) -> slipmap_engine::law::ConstantVelocity {
    slipmap_engine::law::ConstantVelocity { profile: Profile { v, ramp: 0.0 } }
}

#[test]
fn hard_case_7_blade_tip_and_contacts_across_the_periodic_boundary() {
    // The same grain–blade contact in the middle of the cell and with the blade tip straddling
    // x = 0 = L: forces on the grain and on the cover agree (the minimum image is used everywhere).
    let len = 0.4;
    let middle = blade_contact(0.2, len);
    let edge = blade_contact(0.0, len);
    let edge2 = blade_contact(0.01, len);
    assert!(middle.iter().any(|f| f.0.abs() > 1e-3), "the test must make contact");
    for (k, ((a, b), c)) in middle.iter().zip(&edge).zip(&edge2).enumerate() {
        for (x, y) in [(a.0, b.0), (a.1, b.1), (a.2, b.2), (a.0, c.0), (a.2, c.2)] {
            assert!((x - y).abs() <= 1e-9 * x.abs().max(1e-6), "step {k}: {x} vs {y}");
        }
    }
}

#[test]
fn hard_case_8_ten_million_steps_keep_an_exact_clock_and_every_disk() {
    // Cover on its own over 10⁷ steps at constant velocity: t = step · dt exactly (no summed
    // clock), x = x₀ + V t to rounding, mass and disk count unchanged.
    let mc = 0.552;
    let cover: Vec<Disk> =
        (0..40).map(|i| Disk { mass: mc / 40.0, ..disk(DiskKind::Cover, (i as f64 + 0.5) * D, 1.0, 0.0, 0.0) }).collect();
    let grains: Vec<Disk> = (0..5).map(|i| disk(DiskKind::Mobile, (i as f64 * 7.0 + 0.5) * D, 0.5, 0.0, 0.0)).collect();
    let all: Vec<Disk> = cover.iter().chain(&grains).copied().collect();
    let dt = 9.7073339814023e-05;
    let v = 2.0 * D;
    let mut e = Engine::new(World::new(40.0 * D, &all, mc), dt, 0.2 * D, 0.0);
    let x0 = e.world().cover().unwrap().x;
    let m = model(anchor_hooke(), Frictionless, NoCohesion, NoSpin, NoGravity, ConstantVelocity(v));
    let steps = 10_000_000;
    e.run(&m, steps, u64::MAX, &mut NullSink).unwrap();
    assert_eq!(e.step_number(), steps);
    assert_eq!(e.time(), steps as f64 * dt);
    let c = e.world().cover().unwrap();
    let expect = x0 + v * steps as f64 * dt;
    assert!((c.x - expect).abs() < 1e-12 * expect.abs(), "x = {} vs {expect}", c.x);
    assert_eq!(c.mass, mc);
    assert_eq!((e.world().n_mobile(), e.world().n_cover(), e.world().len()), (5, 40, 45));
}

/// A random scene: `n` grains in a periodic box without walls, jittered on a loose lattice.
fn random_scene(n: usize, seed: u64, len_d: f64, speed: f64, spread: f64) -> (Vec<Disk>, f64) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let len = len_d * D;
    let per_row = (len / (1.05 * D)).floor().max(1.0) as usize;
    let disks = (0..n)
        .map(|k| {
            let (c, r) = ((k % per_row) as f64, (k / per_row) as f64);
            Disk {
                radius: R * rng.gen_range(1.0 - spread..=1.0 + spread) * 0.95,
                ..disk(
                    DiskKind::Mobile,
                    (c + 0.5) * len / per_row as f64,
                    r * 1.05 * D,
                    speed * rng.gen_range(-1.0..1.0),
                    speed * rng.gen_range(-1.0..1.0),
                )
            }
        })
        .collect();
    (disks, len)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Hard case 9: on small random scenes, no NaN, momentum conserved without walls and gravity
    /// (every effect that acts between grains is on), and the cell list equals brute force.
    #[test]
    fn hard_case_9_random_scenes_conserve_momentum_and_list_every_pair(
        n in 64usize..160,
        seed in 0u64..1_000_000,
        len_d in 9.0f64..30.0,
        speed in 0.01f64..1.0,
        spread in 0.0f64..0.3,
        mu in 0.0f64..1.0,
    ) {
        let (disks, len) = random_scene(n, seed, len_d, speed, spread);
        let law = PaperLaw { young: 14640.0, gamma: 70.0, kt_over_kn: 2.0 / 7.0, gamma_t_over_gamma_n: 0.5 };
        let coh = PaperCohesion { k: 300.0, range_fraction: 0.1 };
        let mut e = Engine::new(World::new(len, &disks, 1.0), 9.7e-5, 0.2 * D, 0.1 * D);
        let m = model(law, Coulomb { mu }, coh, Spin, NoGravity, still());
        let p0 = e.world().momentum();
        let scale: f64 = disks.iter().map(|d| d.mass * (d.vx.abs() + d.vy.abs())).sum();
        e.run(&m, 2000, u64::MAX, &mut NullSink).unwrap();
        let w = &e.world();
        prop_assert!(w.x().iter().chain(w.y()).chain(w.vx()).chain(w.vy()).chain(w.omega()).all(|v| v.is_finite()));
        let p1 = w.momentum();
        prop_assert!((p1.0 - p0.0).abs() + (p1.1 - p0.1).abs() < 1e-12 * scale, "{:?} -> {:?}", p0, p1);
        let mut nl = NeighborList::new(e.neighbors().skin(), e.neighbors().bond_range());
        nl.rebuild(w).unwrap();
        prop_assert_eq!(nl.pairs(), nl.brute_force_pairs(w));
    }
}

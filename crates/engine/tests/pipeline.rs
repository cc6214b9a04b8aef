//! Scene → plan → packing → shear: determinism, packing reuse, presets, refusals, the guard.

mod common;

use common::small;
use slipmap_engine::scene::{LawKind, Protocol};
use slipmap_engine::{prepare, shear, CsvSink, Packing, Plan, RunError, Scene, SceneError, Stiffness};

fn csv_of(plan: &Plan, packing: &Packing) -> Vec<u8> {
    let mut sink = CsvSink::new(Vec::new());
    shear(plan, packing, &mut sink).unwrap();
    sink.into_inner()
}

#[test]
fn same_scene_and_seed_give_identical_signal_bytes() {
    let scene = small(&["drive.kc_g_s2=10.0", "drive.rate_d_s=5.0"]);
    let plan = Plan::new(&scene, None).unwrap();
    let a = csv_of(&plan, &prepare(&plan).unwrap());
    let b = csv_of(&plan, &prepare(&plan).unwrap());
    assert!(a.len() > 1000);
    assert_eq!(a, b);
    let other = small(&["drive.kc_g_s2=10.0", "drive.rate_d_s=5.0", "packing.seed=99"]);
    let plan_other = Plan::new(&other, None).unwrap();
    assert_ne!(a, csv_of(&plan_other, &prepare(&plan_other).unwrap()), "the seed must matter");
}

#[test]
fn the_pair_kernels_threads_change_no_byte_of_the_signal() {
    // A cell with its cover, spring drive and cohesion: the signal rows and the final state with
    // the threaded pair kernel (2 and 3 threads) are the one-thread kernel's, to the byte.
    let scene = small(&["drive.kc_g_s2=10.0", "drive.rate_d_s=20.0", "cohesion.enabled=true"]);
    let plan = Plan::new(&scene, None).unwrap();
    let packing = prepare(&plan).unwrap();
    let run = |threads: usize| {
        let mut engine = slipmap_engine::engine_from_packing(&plan, &packing).unwrap();
        engine.set_threads(threads).unwrap();
        assert_eq!(engine.threads(), threads);
        let mut sink = CsvSink::new(Vec::new());
        slipmap_engine::shear_engine(&plan, &mut engine, &mut sink).unwrap();
        let w = engine.world();
        let state: Vec<u64> = [w.x(), w.y(), w.vx(), w.vy(), w.fx(), w.fy()].iter().flat_map(|v| v.iter().map(|f| f.to_bits())).collect();
        (sink.into_inner(), state)
    };
    let one = run(1);
    assert!(one.0.len() > 1000);
    for threads in [2, 3] {
        let got = run(threads);
        assert!(got.0 == one.0, "{threads} threads: the signal differs from one thread's");
        assert!(got.1 == one.1, "{threads} threads: the final state differs from one thread's");
    }
}

#[test]
fn timing_the_stages_changes_no_byte_and_times_every_stage_that_runs() {
    // Cohesion and a spring drive, with frames watched every 70 steps: the profiled run (stage
    // timers compiled in) and the plain one (no timer calls) must give the same rows and state.
    let scene = small(&["drive.kc_g_s2=10.0", "drive.rate_d_s=20.0", "cohesion.enabled=true"]);
    let plan = Plan::new(&scene, None).unwrap();
    let packing = prepare(&plan).unwrap();
    let run = |profile: Option<&mut slipmap_engine::StageTimer>| {
        let mut engine = slipmap_engine::engine_from_packing(&plan, &packing).unwrap();
        let mut sink = CsvSink::new(Vec::new());
        let mut frames = Vec::new();
        let out = slipmap_engine::shear_observed(&plan, &mut engine, &mut sink, 70, &mut |f| frames.push(f.engine.world().x().to_vec()), profile).unwrap();
        (sink.into_inner(), frames, out)
    };
    let mut timer = slipmap_engine::StageTimer::default();
    let (plain, plain_frames, plain_out) = run(None);
    let (timed, timed_frames, timed_out) = run(Some(&mut timer));
    assert!(plain.len() > 1000);
    assert_eq!(plain, timed, "profiling changed the signal");
    assert_eq!(plain_frames, timed_frames, "profiling changed the trajectory");
    assert_eq!(plain_out, timed_out);
    assert!(plain_out.neighbor_builds > 0, "the run must rebuild its list, so the rebuild stage is timed");
    for stage in slipmap_engine::Stage::ALL {
        assert!(timer.times.get(stage) > 0.0, "{stage:?} was not timed");
    }
    assert!(timer.times.get(slipmap_engine::Stage::Contacts) > timer.times.get(slipmap_engine::Stage::ClearForces));
}

#[test]
fn a_saved_packing_reused_for_another_drive_gives_the_same_run() {
    let scene = small::<&str>(&[]);
    let plan = Plan::new(&scene, None).unwrap();
    let packing = prepare(&plan).unwrap();
    // Another drive shares the packing key: prepare once, save, load, shear.
    let fast = scene.with_overrides(&["drive.kc_g_s2=\"inf\"".into(), "drive.rate_d_s=20.0".into()]).unwrap();
    assert_eq!(slipmap_engine::packing_key(&scene), slipmap_engine::packing_key(&fast));
    let plan_fast = Plan::new(&fast, None).unwrap();
    let saved = serde_json::to_string(&packing).unwrap();
    let loaded: Packing = serde_json::from_str(&saved).unwrap();
    assert_eq!(loaded, packing);
    assert_eq!(csv_of(&plan_fast, &loaded), csv_of(&plan_fast, &prepare(&plan_fast).unwrap()));
    // A packing of another scene is refused, not silently used.
    let other = small(&["contact.friction=0.3"]);
    let err = shear(&Plan::new(&other, None).unwrap(), &packing, &mut slipmap_engine::NullSink).unwrap_err();
    assert!(matches!(err, RunError::Packing { .. }));
}

#[test]
fn packings_settle_without_large_overlaps_for_every_protocol_and_cover() {
    let cases: [&[&str]; 4] = [
        &[],
        &["packing.protocol=\"loose\""],
        &["cover.blades=true", "cover.blade_count=1", "cover.blade_disks=2"],
        &["cohesion.enabled=true"],
    ];
    for extra in cases {
        let scene = small(extra);
        let plan = Plan::new(&scene, None).unwrap();
        let p = prepare(&plan).unwrap();
        let w = &p.world;
        let (max, _) = w.overlap_stats();
        assert!(max < 0.05, "{extra:?}: settled max overlap {max} d");
        let c = w.cover().unwrap();
        // Cover resting on the grains: above every grain, not flying off.
        assert!(c.y > w.top_of_grains() - 0.02 * 10.0, "{extra:?}");
        assert!(w.vy().iter().take(w.n_mobile()).all(|v| v.abs() < 0.5), "{extra:?}: grains still moving fast");
        assert_eq!(w.n_mobile(), 60);
    }
}

#[test]
fn blade_packing_starts_clear() {
    // The `paper` cell with blades (`slipmap run --preset paper --blades --steps 0`), prepared as
    // packing.rs says: grains settled around pillars where the blades go, the cover lowered
    // into the slots until its row rests on the bed. Before (n4), the cover stood on its blade
    // tips ~1 d into the settled bed, its row ~4 d above the grains. The largest overlap of the whole
    // preparation (run.json's `max_overlap_prepare_d`) stays that of a settled bed (it was
    // 0.179 d with the cover falling with the grains, 0.087 d with the blades pushed into a
    // settled bed without pillars).
    let scene = Scene::preset("paper").unwrap().with_overrides(&["cover.blades=true".into()]).unwrap();
    let plan = Plan::new(&scene, Some(0)).unwrap();
    let p = prepare(&plan).unwrap();
    eprintln!("blades: largest overlap in preparation {} d", p.max_overlap_d);
    assert!(p.max_overlap_d <= 0.05, "largest overlap in preparation {} d", p.max_overlap_d);
    let w = &p.world;
    assert_eq!(w.n_mobile(), 720);
    assert_eq!(w.n_bottom(), scene.cell.disks_per_row, "the pillars are gone");
    // Where figures 3 and 4 start (PHYSICS.md §1, §6): the cover rests on the grains (they
    // carry its weight), its blades buried h = 5 d among them.
    let c = w.cover().unwrap();
    let weight = scene.cover.mass_g * scene.cell.gravity_cm_s2;
    assert!((c.fy_grains / weight - 1.0).abs() < 0.05, "grains carry {} dyn of the cover's {weight} dyn", c.fy_grains);
    let d = scene.cell.diameter_cm;
    let row_dy = c.offsets.iter().map(|o| o.1).fold(f64::NEG_INFINITY, f64::max);
    let tip = c.y + c.offsets.iter().map(|o| o.1).fold(f64::INFINITY, f64::min);
    // Grains fill the space between the blades up to the cover: as many grains above the tips'
    // centres as the bed's own density below them gives for that space (between the tips and
    // the row's bottom, the blades' strips taken out). Measured: 139 of 180 (77 %); it was 62
    // of 180 (34 %) with the cover standing on its blade tips above the bed.
    let row_bottom = c.y + row_dy - 0.5 * d;
    let below = (0..w.n_mobile()).filter(|&i| w.y()[i] <= tip).count();
    let beside = w.n_mobile() - below;
    let density = below as f64 / (w.length() * tip);
    let space = w.length() * (row_bottom - tip) - scene.cover.blade_count as f64 * (row_bottom - tip) * d;
    let expected = density * space;
    eprintln!("{beside} grains above the blade tips, {expected:.0} at the bed's density");
    assert!(beside as f64 >= 0.7 * expected, "{beside} grains above the blade tips, {expected:.0} at the bed's density");
    // The row sits on the top grains: under the row disks away from the blades, the highest
    // grain's top is typically within 1 d of the disk's bottom, and nowhere a row of grains
    // missing (it was ~4 d everywhere). Measured: median 0.58 d, largest 1.39 d (a hole of
    // one grain under two row disks).
    let columns: Vec<f64> = c.offsets.iter().filter(|o| o.1 < row_dy - 0.5 * d).map(|o| o.0).collect();
    let mut gaps = Vec::new();
    for (k, o) in c.offsets.iter().enumerate().filter(|(_, o)| o.1 > row_dy - 0.5 * d) {
        if columns.iter().any(|&bx| (bx - o.0).abs() < 1.5 * d) {
            continue;
        }
        let (xc, bottom) = (w.x()[w.n_mobile() + k], c.y + o.1 - 0.5 * d);
        let top = (0..w.n_mobile())
            .filter(|&i| w.wrap_dx(w.x()[i] - xc).abs() < d)
            .map(|i| w.y()[i] + w.radius()[i])
            .fold(f64::NEG_INFINITY, f64::max);
        gaps.push((bottom - top) / d);
    }
    gaps.sort_by(f64::total_cmp);
    eprintln!("gap under the cover row (d): median {:.3}, largest {:.3}, {} disks", gaps[gaps.len() / 2], gaps[gaps.len() - 1], gaps.len());
    assert!(gaps.len() >= 20);
    assert!(gaps[gaps.len() / 2] <= 1.0, "gaps under the cover row {gaps:?} d");
    assert!(gaps[gaps.len() - 1] <= 1.5, "gaps under the cover row {gaps:?} d");
    // The same cell without blades, for comparison.
    let bare = prepare(&Plan::new(&Scene::preset("paper").unwrap(), Some(0)).unwrap()).unwrap();
    eprintln!("no blades: largest overlap in preparation {} d", bare.max_overlap_d);
    assert!(bare.max_overlap_d <= 0.05, "without blades {} d", bare.max_overlap_d);
}

#[test]
fn anchor_preset_matches_the_lammps_twin_number_for_number() {
    let s = Scene::preset("anchor").unwrap();
    assert_eq!(s.contact.law, LawKind::Hooke);
    // shearcell.in: kn = Y · 2d, kt = 2/7 kn, gamma_n from e = 0.7 for m_eff = m/2, gamma_t = gamma_n/2.
    let kn = 14640.0 * 2.0 * 0.02;
    assert_eq!(s.contact.hooke.kn_g_s2, kn);
    assert!((s.contact.hooke.kt_g_s2 - 2.0 / 7.0 * kn).abs() < 1e-9);
    let meff = 2.76e-3 / 2.0;
    let w0: f64 = (kn / meff).sqrt();
    let lne = 0.7f64.ln();
    let zeta = -lne / (std::f64::consts::PI.powi(2) + lne * lne).sqrt();
    assert!((s.contact.hooke.gamma_n_per_s - 2.0 * zeta * w0).abs() < 1e-9);
    assert!((s.contact.hooke.gamma_t_per_s - zeta * w0).abs() < 1e-9);
    assert_eq!((s.contact.friction, s.cell.gravity_cm_s2, s.numerics.skin_d, s.numerics.dt_fraction), (0.5, 1.0, 0.2, 50.0));
    assert_eq!((s.cell.mobile_disks, s.cell.disks_per_row, s.cover.mass_g, s.drive.ramp_s), (720, 40, 0.552, 0.0));
    assert_eq!(s.packing.protocol, Protocol::Dense);
    let pf = slipmap_engine::preflight(&s, None);
    // PHYSICS.md §4: t_c = 4.8537 ms, dt = 97.073 µs, 800 disks.
    assert!((pf.contact_time_s - 4.8537e-3).abs() < 1e-7);
    assert!((pf.dt_contact_s - 97.073e-6).abs() < 1e-9);
    assert_eq!(pf.disks, 800);
}

#[test]
fn paper_literal_is_refused_with_the_numbers_and_the_fix() {
    let s = Scene::preset("paper-literal").unwrap();
    let t = std::time::Instant::now();
    let err = Plan::new(&s, None).unwrap_err();
    assert!(t.elapsed().as_secs_f64() < 0.1);
    let msg = err.to_string();
    // PHYSICS.md §3: 5.3 d in a column, 3.1 d hexagonal.
    // The reduced-gravity advice names every constant that must scale (PHYSICS.md §4).
    for needle in ["3.07 d", "5.32 d", "d/4", "62.2", "gravity_cm_s2", "cohesion.k_g_cm_s2", "gamma_cm_s", "by √s"] {
        assert!(msg.contains(needle), "missing {needle:?} in: {msg}");
    }
}

#[test]
fn dt_respects_the_cover_spring_period() {
    let s = Scene::preset("paper").unwrap().with_overrides(&["drive.kc_g_s2=1e9".into()]).unwrap();
    let pf = slipmap_engine::preflight(&s, None);
    let period = 2.0 * std::f64::consts::PI * (0.552f64 / 1e9).sqrt();
    assert!(pf.dt_s <= period / 50.0 * (1.0 + 1e-12));
    assert!(pf.dt_s < pf.dt_contact_s);
}

#[test]
fn bad_scenes_name_the_file_the_field_and_what_is_accepted() {
    let cases: &[(&str, &str)] = &[
        ("[cell]\nfoo = 1\n", "unknown field `cell.foo`"),
        ("[contact]\nfriction = -0.1\n", "contact.friction"),
        ("[drive]\nkc_g_s2 = 0.0\n", "drive.kc_g_s2"),
        ("[drive]\nkc_g_s2 = nan\n", "drive.kc_g_s2"),
        ("[cover]\nmass_g = -1.0\n", "cover.mass_g"),
        ("[cell]\ndisk_mass_g = nan\n", "cell.disk_mass_g"),
        ("[drive]\nrate_d_s = \"fast\"\n", "rate_d_s"),
        ("preset = \"nope\"\n", "paper, paper-literal, anchor"),
        ("[cell\n", "not valid TOML"),
        ("[packing]\nprotocol = \"tight\"\n", "protocol"),
    ];
    for (text, needle) in cases {
        let err = Scene::from_toml_str(text, "bad.toml").unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("bad.toml"), "{text:?}: {msg}");
        assert!(msg.contains(needle), "{text:?}: expected {needle:?} in {msg}");
    }
    let missing = Scene::from_file(std::path::Path::new("/nonexistent/scene.toml")).unwrap_err();
    assert!(matches!(missing, SceneError::Read { .. }));
    assert!(missing.to_string().contains("/nonexistent/scene.toml"));
}

#[test]
fn kc_accepts_any_positive_number_or_inf() {
    for (v, want) in [("\"inf\"", Stiffness::Infinite), ("inf", Stiffness::Infinite), ("1e-3", Stiffness::Finite(1e-3)), ("1e9", Stiffness::Finite(1e9)), ("10", Stiffness::Finite(10.0))] {
        let s = Scene::from_toml_str(&format!("[drive]\nkc_g_s2 = {v}\n"), "k.toml").unwrap();
        assert_eq!(s.drive.kc_g_s2, want, "{v}");
    }
}

#[test]
fn scaled_twin_at_hundred_times_the_stiffness_is_the_same_run_in_rescaled_time() {
    // PHYSICS.md §4: every stiffness (Y, K_c, K) × s and every damping (γ, and the preparation's
    // viscous drag) × √s at g × s is the same run with time ÷ √s and forces × s. s = 100, with
    // cohesion, friction and rotation, spring drive: the signals agree to round-off.
    let base = ["cohesion.enabled=true", "drive.kc_g_s2=10.0", "drive.rate_d_s=2.0", "numerics.sample_every_steps=20"];
    let a = small(&base);
    let mut twin_sets: Vec<String> = base.iter().map(|s| s.to_string()).collect();
    twin_sets.extend(
        [
            "cell.gravity_cm_s2=100.0",
            "contact.paper.young_g_cm_s2=1464000.0",
            "contact.paper.gamma_cm_s=700.0",
            "cohesion.k_g_cm_s2=30000.0",
            "drive.kc_g_s2=1000.0",
            "drive.rate_d_s=20.0",
            "packing.settle_s=0.04",
            "packing.relax_s=0.01",
            "packing.cover_settle_s=0.02",
            "packing.viscous_g_s=0.05",
            "packing.initial_speed_cm_s=0.707",
            "run.duration_s=0.03",
        ]
        .map(String::from),
    );
    let b = small(&twin_sets);
    let run = |scene: &Scene| {
        let plan = Plan::new(scene, None).unwrap();
        let mut sig = slipmap_engine::SignalBuffer::default();
        shear(&plan, &prepare(&plan).unwrap(), &mut sig).unwrap();
        (plan.preflight, sig.rows)
    };
    let ((pa, ra), (pb, rb)) = (run(&a), run(&b));
    assert_eq!((pa.prepare_steps, pa.shear_steps), (pb.prepare_steps, pb.shear_steps));
    assert!((pb.dt_s * 10.0 / pa.dt_s - 1.0).abs() < 1e-14);
    assert_eq!(ra.len(), rb.len());
    assert!(ra.len() > 100);
    let scale = ra.iter().map(|r| r.f_res_dyn.abs()).fold(0.0, f64::max);
    assert!(scale > 1e-3, "the run must load the cover: max |F_res| {scale} dyn");
    let mut worst = 0.0f64;
    for (x, y) in ra.iter().zip(&rb) {
        assert!((x.t_s - 10.0 * y.t_s).abs() <= 1e-12 * x.t_s, "t {} vs {}", x.t_s, 10.0 * y.t_s);
        worst = worst.max((x.f_res_dyn - y.f_res_dyn / 100.0).abs() / scale);
        worst = worst.max((x.f_spring_dyn - y.f_spring_dyn / 100.0).abs() / scale);
        worst = worst.max((x.x_cover_cm - y.x_cover_cm).abs() / 0.02);
        worst = worst.max((x.y_cover_cm - y.y_cover_cm).abs() / 0.02);
    }
    eprintln!("scaled twin: largest difference {worst:e} (of the largest |F_res|, or of d)");
    assert!(worst < 1e-9, "the scaled twin differs by {worst:e}");
}

#[test]
fn paper_bond_keeps_the_papers_bond_number_and_nothing_else_changes() {
    // PHYSICS.md §4: Bo = F_coh/(m g) with F_coh = 2 K d² (eq. 6 at touching). `paper-bond` keeps
    // the literal Bo at g = 1 by scaling K with g; `paper` keeps K (so K/Y) and has Bo 981× larger.
    let bond = |s: &Scene| 2.0 * s.cohesion.k_g_cm_s2 * s.cell.diameter_cm.powi(2) / (s.cell.disk_mass_g * s.cell.gravity_cm_s2);
    let (literal, paper, pb) = (Scene::preset("paper-literal").unwrap(), Scene::preset("paper").unwrap(), Scene::preset("paper-bond").unwrap());
    assert!((bond(&pb) / bond(&literal) - 1.0).abs() < 1e-12, "Bo {} vs the paper's {}", bond(&pb), bond(&literal));
    assert!((bond(&literal) - 0.0887).abs() < 1e-3);
    assert!((bond(&paper) / bond(&literal) - 981.0).abs() < 1e-9);
    assert_eq!(pb.cohesion.k_g_cm_s2, 300.0 / 981.0);
    let mut same = pb.clone();
    same.cohesion.k_g_cm_s2 = paper.cohesion.k_g_cm_s2;
    assert_eq!(same, paper, "only K differs from `paper`");
}

#[test]
fn no_interacting_pair_is_missing_from_the_list_while_the_cover_shears() {
    // The rebuild test is centred on half the cover's displacement (NeighborList::needs_rebuild):
    // after every step of a fast shear with cohesion (so the interaction range reaches beyond
    // contact), every pair within r_i + r_j + bond range must be in the list the forces used.
    let scene = small(&["drive.kc_g_s2=\"inf\"", "drive.rate_d_s=50.0", "cohesion.enabled=true", "numerics.sample_every_steps=1"]);
    let plan = Plan::new(&scene, Some(600)).unwrap();
    let packing = prepare(&plan).unwrap();
    let mut engine = slipmap_engine::engine_from_packing(&plan, &packing).unwrap();
    let builds_before = engine.neighbors().builds();
    let (mut frames, mut missing) = (0u64, Vec::new());
    let mut sink = CsvSink::new(Vec::new());
    slipmap_engine::shear_observed(&plan, &mut engine, &mut sink, 1, &mut |f| {
        if f.steps == 0 {
            return; // before the first step the list may still be a restored history, built for no world
        }
        frames += 1;
        let (w, nl) = (f.engine.world(), f.engine.neighbors());
        let listed: std::collections::HashSet<(u32, u32)> = nl.pairs().into_iter().collect();
        let (x, y, r) = (w.x(), w.y(), w.radius());
        for i in 0..w.n_mobile() {
            for j in i + 1..w.len() {
                let (dx, dy) = (w.wrap_dx(x[i] - x[j]), y[i] - y[j]);
                let reach = r[i] + r[j] + nl.bond_range();
                if dx * dx + dy * dy < reach * reach && !listed.contains(&(i as u32, j as u32)) {
                    missing.push((f.steps, i, j));
                }
            }
        }
    }, None)
    .unwrap();
    assert!(frames >= 600, "observed every step: {frames} frames");
    // The cover moved many skins, so the list was rebuilt many times along the way.
    assert!(engine.neighbors().builds() - builds_before > 5, "{} rebuilds", engine.neighbors().builds() - builds_before);
    assert!(missing.is_empty(), "interacting pairs not listed (step, i, j): {:?}", &missing[..missing.len().min(10)]);
}

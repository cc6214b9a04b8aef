//! Golden files, in the style of LAMMPS' `unittest/force-styles/tests/*.yaml`: a small
//! configuration (disks with positions, velocities and spins; the pairs' stored history), then,
//! for every effect combination that applies to it, the forces, torques, per-pair history and
//! energies after one force evaluation (and, for the full model, after a short run), with a
//! stated tolerance. Each file is replayed through every combination and every instruction set
//! this CPU has ([`Isa`]).
//!
//! The files are `tests/golden/*.yaml`. `SLIPMAP_BLESS=1 cargo test -p slipmap-engine --test
//! golden` rewrites them from the current engine (only for a change meant to alter the numbers,
//! with an ENGINE_VERSION bump); without it a missing or different file fails.
//!
//! Also here: the `finite_difference_*` tests, the normal and cohesion forces against minus the
//! derivative of the energy functions the energy tests use.

mod common;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

use common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slipmap_engine::law::{
    Cohesion, ContactLaw, Coulomb, Friction, Frictionless, Gravity, Hooke, LimitDamping, Model, NoCohesion, NoSpin, PaperCohesion,
    PaperLaw, Rotation, Spin,
};
use slipmap_engine::{Disk, DiskKind, Engine, Isa, NullSink, World};

/// The `paper` preset's law and cohesion (checked against the preset below).
const PAPER: PaperLaw = PaperLaw { young: 14640.0, gamma: 70.0, kt_over_kn: 2.0 / 7.0, gamma_t_over_gamma_n: 0.5 };
const COHESION: PaperCohesion = PaperCohesion { k: 300.0, range_fraction: 0.1 };
const MU: f64 = 0.5;
/// Relative tolerance of every compared number (LAMMPS' `epsilon`), with a floor at 1e-3 of the
/// largest magnitude in the same column (a component that nearly cancels is compared with the
/// forces around it). Every build does the same IEEE operations in the same order, so the
/// numbers agree to the bit; the tolerance leaves room for another platform's `sqrt`/`powi`
/// rounding and nothing more.
const EPSILON: f64 = 1e-12;
const RUN_STEPS: u64 = 20;
/// dt = t_c / 50 of the `anchor` law (s), about that of the paper law at touching contact.
const DT: f64 = 4.8537e-3 / 50.0;
const COVER_MASS: f64 = 0.552;

/// A configuration: disks (mobile, then cover, then bottom, as [`World`] orders them) and the
/// stored history of some pairs (i, j, s_x, s_y, bonded), sorted by (i, j).
struct Config {
    length: f64,
    disks: Vec<Disk>,
    history: Vec<(u32, u32, f64, f64, bool)>,
}

/// The configuration files start from, rounded to 6 significant digits so the file states it
/// exactly: two staggered rows of 4 sites 0.985 d apart (≈1 % overlaps, one pair across
/// x = 0 = L), radii ±2 % (some pairs open, some at 3 %), the top row's last site taken by a blade
/// disk hanging below a cover disk, two frozen bottom disks. With `history`, every pair within
/// 0.05 d carries a tangential spring and every grain pair a bond (some stretched, not touching).
fn generate(seed: u64, history: bool) -> Config {
    let round = |v: f64| -> f64 { format!("{v:.5e}").parse().unwrap() };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let a = 0.985 * D;
    let len = round(4.0 * a);
    let mut disks = Vec::new();
    let jitter = |rng: &mut ChaCha8Rng, v: f64, s: f64| round(v + rng.gen_range(-s..s));
    for row in 0..2 {
        for c in 0..4 {
            let x = (c as f64 + 0.5 * row as f64) * a;
            let y = D + row as f64 * 0.86 * D;
            if row == 1 && c == 3 {
                continue;
            }
            disks.push(Disk {
                kind: DiskKind::Mobile,
                x: jitter(&mut rng, x, 0.003 * D),
                y: jitter(&mut rng, y, 0.003 * D),
                vx: jitter(&mut rng, 0.0, 0.2),
                vy: jitter(&mut rng, 0.0, 0.2),
                omega: jitter(&mut rng, 0.0, 10.0),
                radius: jitter(&mut rng, R, 0.02 * R),
                mass: M,
            });
        }
    }
    let cover = |x: f64, y: f64| Disk { kind: DiskKind::Cover, x, y, vx: 0.0, vy: -0.02, omega: 0.0, radius: R, mass: round(COVER_MASS / 2.0) };
    disks.push(cover(round(2.0 * a), round(D + 1.72 * D)));
    disks.push(cover(round(3.5 * a), round(D + 0.86 * D)));
    for c in [0.0, 2.0] {
        disks.push(disk(DiskKind::Bottom, round(c * a), round(0.01 * D), 0.0, 0.0));
    }
    let mut pairs = Vec::new();
    if history {
        let w = World::new(len, &disks, COVER_MASS);
        for i in 0..w.n_mobile() {
            for j in i + 1..w.len() {
                let dx = w.wrap_dx(w.x()[i] - w.x()[j]);
                let dy = w.y()[i] - w.y()[j];
                let r = dx.hypot(dy);
                if r - w.radius()[i] - w.radius()[j] < 0.05 * D {
                    let s = round(rng.gen_range(-2e-4..2e-4));
                    pairs.push((i as u32, j as u32, round(-dy / r * s), round(dx / r * s), j < w.n_mobile()));
                }
            }
        }
    }
    Config { length: len, disks, history: pairs }
}

/// What the files are: name, description, seed, preloaded history.
const FILES: [(&str, &str, u64, bool); 3] = [
    ("hooke", "the anchor law (LAMMPS gran/hooke/history numbers), fresh contacts", 1, false),
    ("paper", "the paper's law (eqs. 1-2), fresh contacts", 2, false),
    ("paper-cohesion", "the paper's law with cohesion (eq. 6): preloaded springs, bonds (some stretched)", 3, true),
];

type Blocks = BTreeMap<String, Vec<Vec<f64>>>;

fn engine_for(cfg: &Config) -> Engine {
    let mut e = Engine::new(World::new(cfg.length, &cfg.disks, COVER_MASS), DT, 0.2 * D, 0.1 * D);
    e.restore_history(&cfg.history);
    e
}

/// kinetic, normal springs, tangential springs, bonds (erg): the terms `Engine::energy` sums.
fn energies<L: ContactLaw, F: Friction, C: Cohesion, R, G: Gravity, D>(e: &Engine, m: &Model<L, F, C, R, G, D>) -> Vec<f64> {
    let t = e.energy_terms(m);
    vec![t.kinetic, t.normal, t.tangential, t.bond]
}

fn forces<Ro: Rotation>(w: &World) -> Vec<Vec<f64>> {
    (0..w.len())
        .map(|i| if Ro::ON { vec![i as f64, w.fx()[i], w.fy()[i], w.torque()[i]] } else { vec![i as f64, w.fx()[i], w.fy()[i]] })
        .collect()
}

/// Pairs with a spring or a bond: i j s_x s_y bonded.
fn history(e: &Engine) -> Vec<Vec<f64>> {
    let nl = &e.neighbors();
    (0..nl.len())
        .filter(|&k| nl.spring(k) != (0.0, 0.0) || nl.is_bonded(k))
        .map(|k| {
            let ((i, j), (sx, sy)) = (nl.pair(k), nl.spring(k));
            vec![i as f64, j as f64, sx, sy, nl.is_bonded(k) as u8 as f64]
        })
        .collect()
}

/// One combination on one instruction set (`None` if the CPU lacks it): its blocks, named
/// `name/init_forces` etc. The full model also runs `RUN_STEPS` steps.
fn replay<L: ContactLaw, F: Friction, C: Cohesion, Ro: Rotation>(
    cfg: &Config,
    isa: Isa,
    name: &str,
    full: bool,
    law: L,
    f: F,
    c: C,
    r: Ro,
) -> Option<Blocks> {
    let m = model(law, f, c, r, slipmap_engine::law::NoGravity, still());
    let mut e = engine_for(cfg);
    if !e.set_isa(isa) {
        return None;
    }
    e.evaluate_forces(&m).unwrap();
    let mut b = Blocks::new();
    b.insert(format!("{name}/init_forces"), forces::<Ro>(&e.world()));
    if F::ON || C::ON {
        b.insert(format!("{name}/init_history"), history(&e));
    }
    b.insert(format!("{name}/init_energy"), vec![energies(&e, &m)]);
    if full {
        e.run(&m, RUN_STEPS, u64::MAX, &mut NullSink).unwrap();
        let w = &e.world();
        let state = (0..w.n_mobile() + w.n_cover()).map(|i| vec![i as f64, w.x()[i], w.y()[i], w.vx()[i], w.vy()[i], w.omega()[i]]);
        b.insert(format!("{name}/run_state"), state.collect());
        b.insert(format!("{name}/run_forces"), forces::<Ro>(w));
        b.insert(format!("{name}/run_history"), history(&e));
        b.insert(format!("{name}/run_energy"), vec![energies(&e, &m)]);
    }
    Some(b)
}

/// Friction × rotation with one law and cohesion choice; `full`: the first one also runs.
fn four<L: ContactLaw, C: Cohesion>(cfg: &Config, isa: Isa, law: L, c: C, prefix: &str, full: bool) -> Vec<Option<Blocks>> {
    let n = |effects: &str| format!("{prefix}{effects}");
    let mu = Coulomb { mu: MU };
    vec![
        replay(cfg, isa, &n("friction+rotation"), full, law, mu, c, Spin),
        replay(cfg, isa, &n("friction"), false, law, mu, c, NoSpin),
        replay(cfg, isa, &n("rotation"), false, law, Frictionless, c, Spin),
        replay(cfg, isa, &n("none"), false, law, Frictionless, c, NoSpin),
    ]
}

/// Every combination of friction, rotation and limit_damping (the cohesive file: each with
/// cohesion, the effect it is for), on one instruction set; the first one is the full model.
fn combinations<L: ContactLaw, C: Cohesion>(cfg: &Config, isa: Isa, law: L, c: C, prefix: &str) -> Vec<Option<Blocks>> {
    let mut out = four(cfg, isa, law, c, prefix, true);
    out.extend(four(cfg, isa, LimitDamping(law), c, &format!("{prefix}limit_damping+"), false));
    out
}

fn all_combinations(file: &str, cfg: &Config, isa: Isa) -> Vec<Option<Blocks>> {
    match file {
        "hooke" => combinations(cfg, isa, anchor_hooke(), NoCohesion, ""),
        "paper" => combinations(cfg, isa, PAPER, NoCohesion, ""),
        _ => combinations(cfg, isa, PAPER, COHESION, "cohesion+"),
    }
}

fn golden_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden").join(format!("{name}.yaml"))
}

fn write_rows(out: &mut String, key: &str, rows: &[Vec<f64>]) {
    writeln!(out, "{key}: ! |").unwrap();
    // Shortest round-trip form; whole numbers (indices, flags, zeros) as integers.
    let cell = |v: &f64| if v.fract() == 0.0 && v.abs() < 1e9 { format!("{}", *v as i64) } else { format!("{v:?}") };
    for row in rows {
        let cells: Vec<String> = row.iter().map(cell).collect();
        writeln!(out, "  {}", cells.join(" ")).unwrap();
    }
}

fn kind_code(k: DiskKind) -> f64 {
    match k {
        DiskKind::Mobile => 0.0,
        DiskKind::Cover => 1.0,
        DiskKind::Bottom => 2.0,
    }
}

fn write_golden(description: &str, cfg: &Config, blocks: &Blocks) -> String {
    let mut s = String::from("---\n");
    s += "# slipmap golden file, in the style of LAMMPS unittest/force-styles YAML. Written by\n";
    s += "# SLIPMAP_BLESS=1 cargo test -p slipmap-engine --test golden; read by the same test. CGS units.\n";
    s += "# disks: index kind(0 mobile, 1 cover, 2 bottom) x y vx vy omega radius mass (cm, cm/s, rad/s, g)\n";
    s += "# history: i j s_x s_y bonded (cm); *_forces: index f_x f_y [torque] (dyn, dyn cm)\n";
    s += "# *_energy: kinetic normal_springs tangential_springs bonds (erg)\n";
    s += "# run_*: after run_steps steps of dt_s; run_state: index x y vx vy omega\n";
    s += "# `KEY: same as OTHER`: the block equals OTHER's\n";
    s += "# Tolerance: |file - computed| <= epsilon * max(|file|, |computed|, 1e-3 * column's largest |file|)\n";
    writeln!(s, "description: {description}").unwrap();
    writeln!(s, "engine_version: {}", slipmap_engine::ENGINE_VERSION).unwrap();
    writeln!(s, "epsilon: {EPSILON:e}").unwrap();
    writeln!(s, "friction_mu: {MU:?}").unwrap();
    writeln!(s, "dt_s: {DT:?}").unwrap();
    writeln!(s, "run_steps: {RUN_STEPS}").unwrap();
    writeln!(s, "length_cm: {:?}", cfg.length).unwrap();
    writeln!(s, "cover_mass_g: {COVER_MASS:?}").unwrap();
    let disks: Vec<Vec<f64>> = cfg
        .disks
        .iter()
        .enumerate()
        .map(|(i, d)| vec![i as f64, kind_code(d.kind), d.x, d.y, d.vx, d.vy, d.omega, d.radius, d.mass])
        .collect();
    write_rows(&mut s, "disks", &disks);
    let hist: Vec<Vec<f64>> = cfg.history.iter().map(|h| vec![h.0 as f64, h.1 as f64, h.2, h.3, h.4 as u8 as f64]).collect();
    write_rows(&mut s, "history", &hist);
    // A block equal to an earlier one (e.g. limit_damping where no contact pulls) names it.
    let mut written: Vec<(&Vec<Vec<f64>>, &String)> = Vec::new();
    for (key, rows) in blocks {
        match written.iter().find(|(r, _)| *r == rows) {
            Some((_, earlier)) => writeln!(s, "{key}: same as {earlier}").unwrap(),
            None => {
                write_rows(&mut s, key, rows);
                written.push((rows, key));
            }
        }
    }
    s
}

/// Read the subset of YAML written above: `key: value` lines and `key: ! |` blocks of number rows.
fn read_golden(path: &std::path::Path) -> (BTreeMap<String, String>, Blocks) {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e} (`SLIPMAP_BLESS=1 cargo test -p slipmap-engine --test golden` writes it)", path.display()));
    let (mut scalars, mut blocks) = (BTreeMap::new(), Blocks::new());
    let mut current: Option<String> = None;
    for (n, line) in text.lines().enumerate() {
        if line.starts_with('#') || line == "---" {
            continue;
        }
        let at = || format!("{} line {}", path.display(), n + 1);
        if let Some(row) = line.strip_prefix("  ") {
            let key = current.clone().unwrap_or_else(|| panic!("{}: a row outside a block", at()));
            let nums = row.split_whitespace().map(|x| x.parse().unwrap_or_else(|_| panic!("{}: `{x}` is not a number", at())));
            blocks.entry(key).or_insert_with(Vec::new).push(nums.collect());
            continue;
        }
        let (k, v) = line.split_once(": ").unwrap_or_else(|| panic!("{}: expected `key: value`", at()));
        if v == "! |" {
            blocks.insert(k.to_string(), Vec::new());
            current = Some(k.to_string());
        } else if let Some(earlier) = v.strip_prefix("same as ") {
            let rows = blocks.get(earlier).cloned().unwrap_or_else(|| panic!("{}: no earlier block `{earlier}`", at()));
            blocks.insert(k.to_string(), rows);
            current = None;
        } else {
            scalars.insert(k.to_string(), v.to_string());
            current = None;
        }
    }
    (scalars, blocks)
}

/// The configuration a file states (the replay's input, as LAMMPS reads its coordinates).
fn config_of(scalars: &BTreeMap<String, String>, blocks: &Blocks) -> Config {
    let kind = |c: f64| match c as u8 {
        0 => DiskKind::Mobile,
        1 => DiskKind::Cover,
        _ => DiskKind::Bottom,
    };
    let disks = blocks["disks"]
        .iter()
        .map(|r| Disk { kind: kind(r[1]), x: r[2], y: r[3], vx: r[4], vy: r[5], omega: r[6], radius: r[7], mass: r[8] })
        .collect();
    let history = blocks["history"].iter().map(|r| (r[0] as u32, r[1] as u32, r[2], r[3], r[4] == 1.0)).collect();
    Config { length: scalars["length_cm"].parse().unwrap(), disks, history }
}

fn compare(what: &str, want: &[Vec<f64>], got: &[Vec<f64>]) {
    assert_eq!(want.len(), got.len(), "{what}: {} rows in the file, {} computed", want.len(), got.len());
    let ncol = want.first().map_or(0, |r| r.len());
    let floor: Vec<f64> = (0..ncol).map(|c| want.iter().map(|r| r[c].abs()).fold(0.0, f64::max) * 1e-3).collect();
    for (k, (w, g)) in want.iter().zip(got).enumerate() {
        assert_eq!(w.len(), g.len(), "{what}: row {k} has {} numbers in the file, {} computed", w.len(), g.len());
        for c in 0..w.len() {
            let tol = EPSILON * w[c].abs().max(g[c].abs()).max(floor[c]);
            assert!((w[c] - g[c]).abs() <= tol, "{what}: row {k} column {c}: file {:e}, computed {:e}", w[c], g[c]);
        }
    }
}

#[test]
fn golden_forces_torques_history_and_energies_for_every_combination_and_instruction_set() {
    let bless = std::env::var("SLIPMAP_BLESS").is_ok_and(|v| v == "1");
    let (mut replays, mut vector_replays) = (0, 0);
    for (file, description, seed, preload) in FILES {
        let path = golden_path(file);
        if bless {
            let cfg = generate(seed, preload);
            let mut blocks = Blocks::new();
            all_combinations(file, &cfg, Isa::Baseline).into_iter().for_each(|b| blocks.extend(b.expect("baseline runs")));
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(&path, write_golden(description, &cfg, &blocks)).unwrap();
        }
        let (scalars, want) = read_golden(&path);
        assert_eq!(scalars["epsilon"].parse::<f64>().unwrap(), EPSILON, "{file}: epsilon");
        assert_eq!(scalars["dt_s"].parse::<f64>().unwrap(), DT, "{file}: dt");
        let cfg = config_of(&scalars, &want);
        let mut keys_seen = std::collections::BTreeSet::new();
        for isa in [Isa::Baseline, Isa::Avx2, Isa::Avx512] {
            for got in all_combinations(file, &cfg, isa) {
                let Some(got) = got else { continue };
                for (key, rows) in &got {
                    let w = want.get(key).unwrap_or_else(|| panic!("{}: no block `{key}`", path.display()));
                    compare(&format!("{file} {isa:?} {key}"), w, rows);
                    keys_seen.insert(key.clone());
                }
                replays += 1;
                if isa != Isa::Baseline {
                    vector_replays += 1;
                }
            }
        }
        // Every block of the file was compared, and the replay is not vacuous: most disks carry
        // a force, springs are loaded, and the cohesive file holds bonds that store energy.
        let in_file = want.keys().filter(|k| k.contains('/')).count();
        assert_eq!(keys_seen.len(), in_file, "{file}: blocks in the file that no replay computes");
        let full = if preload { "cohesion+friction+rotation" } else { "friction+rotation" };
        let loaded = want[&format!("{full}/init_forces")].iter().filter(|r| r[1] != 0.0).count();
        assert!(loaded >= cfg.disks.len() - 1, "{file}: {loaded} disks carry a force");
        assert!(want[&format!("{full}/init_history")].len() >= 10, "{file}: too few springs");
        if preload {
            assert!(want[&format!("{full}/init_history")].iter().filter(|r| r[4] == 1.0).count() >= 5, "{file}: bonds");
            assert!(want[&format!("{full}/init_energy")][0][3] < 0.0, "{file}: bonds store (negative) energy");
        }
    }
    eprintln!("golden: {replays} replays, {vector_replays} on vector builds");
    assert!(replays >= 3 * 8, "{replays} replays");
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        assert!(vector_replays >= 3 * 8, "this CPU has AVX2: every file must be replayed on a vector build");
    }
}

/// Central difference of `u` at r, step h.
fn derivative(u: impl Fn(f64) -> f64, r: f64, h: f64) -> f64 {
    (u(r + h) - u(r - h)) / (2.0 * h)
}

#[test]
fn finite_difference_normal_force_is_minus_the_energy_gradient() {
    // The spring's force along the normal (repulsive > 0) is −dU/dr for both laws, with U the
    // `normal_energy` the energy tests sum, over overlaps 0.5–20 % of d̄ and unequal radii.
    // Central differences with h = 1e-6 d̄: truncation ~h² U''' and round-off ~1e-16 U / h are
    // both below 1e-8 of the force; the tolerance is 1e-6 of it.
    let mut checked = 0;
    for rsum in [0.02, 0.017, 0.023] {
        for k in 1..=40 {
            let r = rsum * (1.0 - 0.005 * k as f64);
            let h = 1e-6 * rsum;
            let laws: [(&str, f64, f64); 2] = [
                ("hooke", anchor_hooke().normal(r, rsum, M).0, -derivative(|s| anchor_hooke().normal_energy(s, rsum), r, h)),
                ("paper", PAPER.normal(r, rsum, M).0, -derivative(|s| PAPER.normal_energy(s, rsum), r, h)),
            ];
            for (name, force, minus_grad) in laws {
                assert!(force > 0.0);
                assert!((force - minus_grad).abs() <= 1e-6 * force, "{name} at r = {r}, d̄ = {rsum}: force {force:e}, −dU/dr {minus_grad:e}");
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 240);
}

#[test]
fn finite_difference_cohesion_force_is_minus_the_energy_gradient() {
    // The bond pulls: its force along the normal is −F_coh(r) = −dU_coh/dr, with U_coh the
    // `energy` the energy tests sum, in contact and along the stretched tail up to s_c, away
    // from the kinks at touching and at s_c (F_coh is continuous there, not smooth). Same
    // differences and tolerance as above (relative to the pull at touching where it is small).
    let rsum = 2.0 * R;
    let range = COHESION.range(R, R);
    let at_touch = COHESION.force(rsum, rsum, range);
    let mut checked = 0;
    for k in 1..200 {
        let r = rsum * 0.8 + (rsum * 0.2 + range) * k as f64 / 200.0;
        let h = 1e-7 * rsum;
        if (r - rsum).abs() < 2.0 * h || (r - rsum - range).abs() < 2.0 * h {
            continue;
        }
        let pull = COHESION.force(r, rsum, range);
        let grad = derivative(|s| COHESION.energy(s, rsum, range), r, h);
        assert!((pull - grad).abs() <= 1e-6 * pull.max(1e-3 * at_touch), "r = {r}: F_coh {pull:e}, dU/dr {grad:e}");
        checked += 1;
    }
    assert!(checked > 190, "{checked} points");
    // The tail ends at s_c: no force, no energy beyond.
    assert_eq!(COHESION.force(rsum + range * 1.01, rsum, range), 0.0);
    assert_eq!(COHESION.energy(rsum + range * 1.01, rsum, range), 0.0);
}

#[test]
fn golden_laws_are_the_presets() {
    let s = slipmap_engine::Scene::preset("paper").unwrap();
    let p = &s.contact.paper;
    assert_eq!((PAPER.young, PAPER.gamma, PAPER.gamma_t_over_gamma_n), (p.young_g_cm_s2, p.gamma_cm_s, p.gamma_t_over_gamma_n));
    assert!((PAPER.kt_over_kn - p.kt_over_kn).abs() < 1e-15);
    assert_eq!((COHESION.k, COHESION.range_fraction, MU), (s.cohesion.k_g_cm_s2, s.cohesion.range_fraction, s.contact.friction));
    let a = slipmap_engine::Scene::preset("anchor").unwrap();
    let h: Hooke = anchor_hooke();
    assert_eq!((h.kn, h.kt), (a.contact.hooke.kn_g_s2, a.contact.hooke.kt_g_s2));
}

//! Packing preparation, deterministic from the seed (the protocol of
//! `../shared/anchors/lammps/shearcell.in`), and its reuse across drives.
//!
//! 1. A frozen bottom row of touching disks at y = 0; grains on a loose staggered lattice (two per
//!    2d in x, rows 1.1 d apart, from y = 2.2 d), jittered ±jitter·d, Gaussian velocities with zero
//!    total momentum. With blades, frozen pillars stand where the blades will hang, from the
//!    blade tips' final height (a hexagonal packing's lower bound) up past the lattice, and no
//!    site lies within (1 + 2·jitter) d of a pillar disk.
//! 2. Settle `settle_s` under gravity with extra viscous damping, then `relax_s` without.
//!    `dense`: frictionless so far; `loose`: with the scene's μ.
//! 3. Without blades: switch the scene's μ on (history starts from zero), relax `relax_s`, and
//!    place the cover row 1 d above the highest grain centre. With blades: the cover placed with
//!    its blade tips 1 d above the highest grain centre, inside the pillars (cover and frozen
//!    disks do not interact), and lowered at [`LOWERING_D_S`] until the grains carry its weight
//!    on its row; the pillars removed, the cover free, relax `relax_s` with the settling model,
//!    then μ on and relax `relax_s`. The cover then rests on the bed, its blades buried
//!    h = 5 d among the grains (PHYSICS.md §1, §6).
//! 4. The cover settles `cover_settle_s`, held in x.
//!
//! A packing depends only on the scene without its drive and run length: [`packing_key`] is that
//! content hash, so runs that differ only in K_c or V reuse one packing.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::RunError;
use crate::integrator::Engine;
use crate::law::ModelSpec;
use crate::neighbor::PairHistory;
use crate::plan::{cover_disks, model_spec, Plan};
use crate::scene::{Protocol, Scene};
use crate::program::{Frame, Run};
use crate::sink::{Flow, NullSink};
use crate::world::{Disk, DiskKind, World};

/// A prepared packing: the state at the end of the preparation, contact history included.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Packing {
    /// [`packing_key`] of the scene it was made for.
    pub key: String,
    pub world: World,
    /// Pairs in the neighbour list with their tangential spring and bond: (i, j, s_x, s_y, bonded).
    pub history: Vec<PairHistory>,
    /// Largest overlap seen during the preparation (d).
    pub max_overlap_d: f64,
}

/// What the packing depends on: the scene without drive, run length and output settings.
pub fn packing_key(scene: &Scene) -> String {
    #[derive(Serialize)]
    struct Key<'a> {
        engine: &'a str,
        cell: &'a crate::scene::CellSpec,
        cover: &'a crate::scene::CoverSpec,
        contact: &'a crate::scene::ContactSpec,
        cohesion: &'a crate::scene::CohesionSpec,
        packing: &'a crate::scene::PackingSpec,
        dt_fraction: f64,
        skin_d: f64,
    }
    let k = Key {
        engine: crate::ENGINE_VERSION,
        cell: &scene.cell,
        cover: &scene.cover,
        contact: &scene.contact,
        cohesion: &scene.cohesion,
        packing: &scene.packing,
        dt_fraction: scene.numerics.dt_fraction,
        skin_d: scene.numerics.skin_d,
    };
    let json = serde_json::to_string(&k).expect("serialisable");
    let h = Sha256::digest(json.as_bytes());
    h.iter().take(12).map(|b| format!("{b:02x}")).collect()
}

/// One preparation stage: `seconds` of the model `spec` (a stage always starts from forces
/// evaluated afresh under its model, [`Engine::run_scene`]).
fn stage(engine: &mut Engine, spec: &ModelSpec, seconds: f64) -> Result<(), RunError> {
    let steps = (seconds / engine.dt()).round() as u64;
    engine.run_scene(spec, Run::steps(steps), &mut NullSink)?;
    Ok(())
}

/// The engine's disks rebuilt into a new engine: a cover row (with its blades) added at height
/// `y` (cm) if given; unless `keep_pillars`, the bottom disks past the bottom row (the pillars)
/// removed with their pairs' history; every other disk and pair's history kept.
fn rebuilt(engine: Engine, scene: &Scene, cover_at: Option<f64>, keep_pillars: bool) -> Engine {
    let w = engine.world();
    let bottom_kept = if keep_pillars { w.len() } else { w.n_mobile + w.n_cover + scene.cell.disks_per_row };
    let old: Vec<(Option<usize>, Disk)> = (0..bottom_kept)
        .map(|i| (Some(i), w.disk(i)))
        .chain(cover_at.into_iter().flat_map(|y| cover_row(scene, y)).map(|d| (None, d)))
        .collect();
    // World::new orders the disks by kind, stable within a kind: the same order here gives each
    // kept disk its new index.
    let mut new_index = vec![u32::MAX; bottom_kept];
    let mut next = 0u32;
    for kind in [DiskKind::Mobile, DiskKind::Cover, DiskKind::Bottom] {
        for (o, d) in &old {
            if d.kind == kind {
                if let Some(i) = o {
                    new_index[*i] = next;
                }
                next += 1;
            }
        }
    }
    let history: Vec<_> = engine
        .history()
        .into_iter()
        .filter(|&(_, j, ..)| (j as usize) < bottom_kept)
        .map(|(i, j, sx, sy, b)| (new_index[i as usize], new_index[j as usize], sx, sy, b))
        .collect();
    let disks: Vec<Disk> = old.into_iter().map(|(_, d)| d).collect();
    engine.with_world(World::new(w.length(), &disks, scene.cover.mass_g), &history)
}

/// Speed at which the bladed cover is lowered into the settled bed (d/s).
pub const LOWERING_D_S: f64 = 2.0;

/// Lower the cover at [`LOWERING_D_S`] until the grains under its row carry its weight, then let
/// it go (at rest, free in y). The blades are pushed into the bed on the way, the grains they
/// displace rising between them; the row, not the blade tips, ends on the bed. Refused if the
/// row has not met the grains when the blade tips reach the bottom row.
fn lower_cover(engine: &mut Engine, spec: &ModelSpec, scene: &Scene) -> Result<(), RunError> {
    let d = scene.cell.diameter_cm;
    let speed = LOWERING_D_S * d;
    // At most until the blade tips reach the bottom row (a short settling may leave the bed
    // still falling: the cover follows it).
    let c = engine.world().cover().expect("a bladed cell has a cover");
    let depth = c.y - scene.cover.blade_disks as f64 * d;
    let max_steps = (depth / speed / engine.dt()).ceil() as u64;
    let weight = scene.cover.mass_g * scene.cell.gravity_cm_s2;
    // Short runs until the grains' upward force on the cover row's disks (the first
    // `disks_per_row` cover disks) reaches the cover's weight: whole chunks of 10 steps, so the
    // last may pass `max_steps`.
    const CHUNK: u64 = 10;
    let (first, row) = (engine.world().n_mobile(), scene.cell.disks_per_row);
    let mut carried = |f: &Frame<'_>| {
        let sum = f.engine.world().fy()[first..first + row].iter().sum::<f64>();
        if f.steps > 0 && sum > 0.0 && sum >= weight {
            Flow::Stop
        } else {
            Flow::Continue
        }
    };
    engine.set_cover_descent(speed);
    let run = Run { steps: max_steps.div_ceil(CHUNK) * CHUNK, chunk: CHUNK, between: Some(&mut carried), ..Run::steps(0) };
    let steps = engine.run_scene(spec, run, &mut NullSink)?;
    engine.release_cover();
    if steps >= max_steps {
        return Err(RunError::Packing {
            reason: format!(
                "the cover's row did not meet the grains after lowering it {:.1} d, its blade tips down to the bottom row",
                depth / d
            ),
        });
    }
    Ok(())
}

/// Prepare the packing of `plan` (deterministic from `packing.seed`).
pub fn prepare(plan: &Plan) -> Result<Packing, RunError> {
    let scene = &plan.scene;
    let d = scene.cell.diameter_cm;
    let m = scene.cell.disk_mass_g;
    let len = scene.length_cm();
    let n_row = scene.cell.disks_per_row;
    let r = 0.5 * d;
    let mut rng = ChaCha8Rng::seed_from_u64(scene.packing.seed);

    let mut disks: Vec<Disk> = (0..n_row)
        .map(|i| disk(DiskKind::Bottom, (i as f64 + 0.5) * d, 0.0, r, m))
        .collect();

    // With blades, the grains settle around pillars: frozen columns of disks where the blades
    // will hang, from the blade tips' final height up past the lattice, so the bed forms around
    // them instead of the blades being pushed into a settled, crystallised bed (a periodic row of
    // touching disks has no room to open). The tips' height is the lower bound of a perfect
    // hexagonal packing of the grains plus the blade disks; vacancies only raise the bed, so
    // the blades, lowered later into the slots the pillars leave, end at or above it.
    let per_row = (n_row / 2).max(1);
    let pitch_x = len / per_row as f64;
    let pitch_y = 1.1 * d;
    let y0 = 2.2 * d;
    let blade_total = if scene.cover.blades { scene.cover.blade_count * scene.cover.blade_disks } else { 0 };
    let hex_top = (scene.cell.mobile_disks + blade_total) as f64 / n_row as f64 * 0.75f64.sqrt() * d;
    let pillar_bottom = hex_top - (scene.cover.blade_disks as f64 - 1.0) * d;
    // Lattice sites, bottom up; a site closer than (1 + 2·jitter) d to a pillar disk is left out
    // (so no grain starts overlapping one, whatever its jitter), and the lattice grows until it
    // holds every grain. Without blades there are no pillars: the plain lattice.
    let clearance = (1.0 + 2.0 * scene.packing.jitter_d) * d;
    let mut sites = Vec::new();
    let mut rows = scene.cell.mobile_disks.div_ceil(per_row);
    let mut pillars;
    loop {
        sites.clear();
        let top = y0 + (rows as f64 - 1.0) * pitch_y;
        pillars = Vec::new();
        for bx in blade_columns(scene) {
            let mut y = pillar_bottom;
            while y < top + 2.0 * d {
                pillars.push(disk(DiskKind::Bottom, bx, y, r, m));
                y += d;
            }
        }
        for row in 0..rows {
            let y = y0 + row as f64 * pitch_y;
            let shift = if row % 2 == 0 { 0.25 } else { 0.75 };
            for c in 0..per_row {
                let x = (c as f64 + shift) * pitch_x;
                let clear = pillars.iter().all(|p: &Disk| {
                    let dx = crate::world::wrap(x - p.x, len);
                    let dy = y - p.y;
                    dx * dx + dy * dy >= clearance * clearance
                });
                if clear {
                    sites.push((x, y));
                }
            }
        }
        if sites.len() >= scene.cell.mobile_disks {
            break;
        }
        rows += 1;
    }
    sites.truncate(scene.cell.mobile_disks);
    let jitter = scene.packing.jitter_d * d;
    let sigma = scene.packing.initial_speed_cm_s;
    let mut grains: Vec<Disk> = sites
        .iter()
        .map(|&(x, y)| {
            let jx = rng.gen_range(-1.0..=1.0) * jitter;
            let jy = rng.gen_range(-1.0..=1.0) * jitter;
            let mut g = disk(DiskKind::Mobile, x + jx, y + jy, r, m);
            g.vx = sigma * gaussian(&mut rng);
            g.vy = sigma * gaussian(&mut rng);
            g
        })
        .collect();
    // Zero total momentum, as LAMMPS `velocity ... mom yes`.
    let n = grains.len().max(1) as f64;
    let (mvx, mvy) = grains.iter().fold((0.0, 0.0), |a, g| (a.0 + g.vx, a.1 + g.vy));
    for g in &mut grains {
        g.vx -= mvx / n;
        g.vy -= mvy / n;
    }
    disks.extend(grains);
    // After the bottom row and the grains: the pillars are the last bottom disks.
    disks.extend(pillars);

    let dt = plan.preflight.dt_contact_s;
    let bond_range = if scene.cohesion.enabled { scene.cohesion.range_fraction * d } else { 0.0 };
    let mut engine = Engine::new(World::new(len, &disks, scene.cover.mass_g), dt, scene.numerics.skin_d * d, bond_range);
    let p = &scene.packing;
    let settle_friction = p.protocol == Protocol::Loose;
    let settle = model_spec(scene, settle_friction, None);
    let shear_mu = model_spec(scene, true, None);

    engine.set_viscous(p.viscous_g_s);
    stage(&mut engine, &settle, p.settle_s)?;
    engine.set_viscous(0.0);
    stage(&mut engine, &settle, p.relax_s)?;
    let top_centre = |e: &Engine| e.world().y()[..e.world().n_mobile()].iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    if scene.cover.blades {
        // The blade tips 1 d above the highest grain centre, then the cover lowered into the
        // bed (still the settling model: frictionless for `dense`) until its row rests on the
        // grains, the blades buried among them (PHYSICS.md §1 and §6: n = 13 rows shear below
        // the tips). Then μ on and relax, as without blades.
        let tip = scene.cover.blade_disks as f64 * d;
        let y = top_centre(&engine) + d + tip;
        engine = rebuilt(engine, scene, Some(y), true);
        lower_cover(&mut engine, &settle, scene)?;
        engine = rebuilt(engine, scene, None, false);
        // The cover free on the bed, the pillars gone: the grains between the blades and in
        // the slots the pillars left below the tips compact under it, still frictionless.
        stage(&mut engine, &settle, p.relax_s)?;
        stage(&mut engine, &shear_mu, p.relax_s)?;
    } else {
        stage(&mut engine, &shear_mu, p.relax_s)?;
        // Cover centre 1 d above the highest grain centre (shearcell.in).
        let y = top_centre(&engine) + d;
        engine = rebuilt(engine, scene, Some(y), false);
    }
    stage(&mut engine, &shear_mu, p.cover_settle_s)?;
    Ok(Packing { key: packing_key(scene), history: engine.history(), max_overlap_d: engine.max_overlap(), world: engine.into_world() })
}

/// An engine ready to shear from `packing` with the plan's time step; the clock starts at 0 and
/// the tether at the cover's position.
pub fn engine_from_packing(plan: &Plan, packing: &Packing) -> Result<Engine, RunError> {
    let scene = &plan.scene;
    if packing.key != packing_key(scene) {
        return Err(RunError::Packing {
            reason: format!("packing key {} is not this scene's {}", packing.key, packing_key(scene)),
        });
    }
    packing.world.check().map_err(|reason| RunError::Packing { reason })?;
    let d = scene.cell.diameter_cm;
    let bond_range = if scene.cohesion.enabled { scene.cohesion.range_fraction * d } else { 0.0 };
    let mut engine = Engine::new(packing.world.clone(), plan.preflight.dt_s, scene.numerics.skin_d * d, bond_range);
    engine.restore_history(&packing.history);
    engine.reset_clock();
    Ok(engine)
}

fn disk(kind: DiskKind, x: f64, y: f64, radius: f64, mass: f64) -> Disk {
    Disk { kind, x, y, vx: 0.0, vy: 0.0, omega: 0.0, radius, mass }
}

/// x of each blade column (cm): under cover disks spaced `blade_spacing_d`, centred in the cell.
fn blade_columns(scene: &Scene) -> Vec<f64> {
    if !scene.cover.blades {
        return Vec::new();
    }
    let d = scene.cell.diameter_cm;
    let n = scene.cover.blade_count;
    let len = scene.length_cm();
    let step = scene.cover.blade_spacing_d * d;
    let first = 0.5 * len - 0.5 * step * (n as f64 - 1.0);
    // Snap to a cover-disk centre, (k + 0.5) d.
    (0..n).map(|k| (((first + k as f64 * step) / d).floor() + 0.5) * d).collect()
}

/// The cover row at height y, and its blade columns hanging below (touching disks).
fn cover_row(scene: &Scene, y: f64) -> Vec<Disk> {
    let d = scene.cell.diameter_cm;
    let n = cover_disks(scene);
    let m_disk = scene.cover.mass_g / n as f64;
    let mut v: Vec<Disk> = (0..scene.cell.disks_per_row)
        .map(|i| disk(DiskKind::Cover, (i as f64 + 0.5) * d, y, 0.5 * d, m_disk))
        .collect();
    for bx in blade_columns(scene) {
        for k in 1..=scene.cover.blade_disks {
            v.push(disk(DiskKind::Cover, bx, y - k as f64 * d, 0.5 * d, m_disk));
        }
    }
    v
}

/// Standard normal deviate (Box–Muller), from the deterministic stream.
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.gen_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.gen();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

//! Packing preparation, deterministic from the seed (the protocol of
//! `../shared/anchors/lammps/shearcell.in`), and its reuse across drives.
//!
//! 1. A frozen bottom row of touching disks at y = 0; grains on a loose staggered lattice (two per
//!    2d in x, rows 1.1 d apart, from y = 2.2 d), jittered ±jitter·d, Gaussian velocities with zero
//!    total momentum. With blades, no site lies within (1 + 2·jitter) d of a cover or blade disk.
//! 2. Settle `settle_s` under gravity with extra viscous damping, then `relax_s` without.
//!    `dense`: frictionless so far; `loose`: with the scene's μ.
//! 3. Switch the scene's μ on (history starts from zero) and relax `relax_s`.
//! 4. Without blades: place the cover row 1 d above the highest grain centre. With blades the cover
//!    and its blades were there from step 1 (the lattice leaves room for the blades) and were
//!    lowered with the grains through the whole preparation: never faster than the grains among
//!    the blades, nor than 1 d/s (so the cover does not land on the bed but comes to rest with it).
//!    The cover settles `cover_settle_s`, held in x.
//!
//! A packing depends only on the scene without its drive and run length: [`packing_key`] is that
//! content hash, so runs that differ only in K_c or V reuse one packing.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::RunError;
use crate::integrator::Engine;
use crate::law::{dispatch, Cohesion, ContactLaw, Drive, Friction, Gravity, Model, ModelSpec, ModelVisitor, Rotation};
use crate::plan::{cover_disks, model_spec, Plan};
use crate::scene::{Protocol, Scene};
use crate::sink::NullSink;
use crate::world::{Disk, DiskKind, World};

/// A prepared packing: the state at the end of the preparation, contact history included.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Packing {
    /// [`packing_key`] of the scene it was made for.
    pub key: String,
    pub world: World,
    /// Pairs in the neighbour list with their tangential spring and bond: (i, j, s_x, s_y, bonded).
    pub history: Vec<(u32, u32, f64, f64, bool)>,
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

/// Run one preparation stage with the given model.
struct Stage<'a> {
    engine: &'a mut Engine,
    steps: u64,
}

impl ModelVisitor for Stage<'_> {
    type Out = Result<u64, RunError>;
    fn visit<L: ContactLaw, F: Friction, C: Cohesion, R: Rotation, G: Gravity, D: Drive>(
        self,
        m: Model<L, F, C, R, G, D>,
    ) -> Self::Out {
        self.engine.invalidate();
        self.engine.run(&m, self.steps, u64::MAX, &mut NullSink)
    }
}

fn stage(engine: &mut Engine, spec: &ModelSpec, seconds: f64) -> Result<(), RunError> {
    let steps = (seconds / engine.dt).round() as u64;
    dispatch(spec, Stage { engine, steps })?;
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

    // Blades: the cover starts above the lattice, blades reaching into it.
    let per_row = (n_row / 2).max(1);
    let pitch_x = len / per_row as f64;
    let pitch_y = 1.1 * d;
    let y0 = 2.2 * d;
    let rows_needed = |skip: usize| (scene.cell.mobile_disks + skip).div_ceil(per_row);
    // Lattice sites, bottom up; with blades, a site closer than (1 + 2·jitter) d to any cover or
    // blade disk is left out (so no grain starts overlapping one, whatever its jitter), and the
    // lattice grows until it holds every grain.
    let clearance = (1.0 + 2.0 * scene.packing.jitter_d) * d;
    let mut sites = Vec::new();
    let mut rows = rows_needed(0);
    let mut cover_y;
    loop {
        sites.clear();
        let top = y0 + (rows as f64 - 1.0) * pitch_y;
        cover_y = top + 1.5 * d;
        let cover = if scene.cover.blades { cover_row(scene, cover_y) } else { Vec::new() };
        for row in 0..rows {
            let y = y0 + row as f64 * pitch_y;
            let shift = if row % 2 == 0 { 0.25 } else { 0.75 };
            for c in 0..per_row {
                let x = (c as f64 + shift) * pitch_x;
                let clear = cover.iter().all(|c| {
                    let dx = crate::world::wrap(x - c.x, len);
                    let dy = y - c.y;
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
    if scene.cover.blades {
        disks.extend(cover_row(scene, cover_y));
    }

    let dt = plan.preflight.dt_contact_s;
    let bond_range = if scene.cohesion.enabled { scene.cohesion.range_fraction * d } else { 0.0 };
    let mut engine = Engine::new(World::new(len, &disks, scene.cover.mass_g), dt, scene.numerics.skin_d * d, bond_range);
    let p = &scene.packing;
    let settle_friction = p.protocol == Protocol::Loose;
    let settle = model_spec(scene, settle_friction, None);
    let shear_mu = model_spec(scene, true, None);

    engine.viscous = p.viscous_g_s;
    engine.viscous_cover = p.viscous_g_s * cover_disks(scene) as f64;
    // With blades the cover falls with the grains. Left free, it is 200 grains' weight pressing
    // on the settling column (its terminal speed under this damping is 3x the grains') and the
    // column lands at ~0.65 cm/s, the blade tips digging 0.12 d into the grains below them.
    // Instead it is lowered with the bed, as a hand would: it never descends faster than the
    // grains among its blades, or than 1 d/s once they are still, so it comes to rest with them
    // and meets the settled bed at a creep; its weight then presses quasi-statically (the
    // paper law is overdamped: no overshoot). It stays so for the whole preparation (a short
    // settling may end with the bed still falling); a cover at rest on the bed is not braked,
    // so the grains carry its full weight at the end. The shear's engine has no brake.
    engine.cover_lowering_cm_s = if scene.cover.blades { d } else { 0.0 };
    stage(&mut engine, &settle, p.settle_s)?;
    engine.viscous = 0.0;
    engine.viscous_cover = 0.0;
    stage(&mut engine, &settle, p.relax_s)?;
    stage(&mut engine, &shear_mu, p.relax_s)?;
    if !scene.cover.blades {
        // Cover centre 1 d above the highest grain centre (shearcell.in).
        let w = &engine.world;
        let top_centre = (0..w.n_mobile).map(|i| w.y[i]).fold(f64::NEG_INFINITY, f64::max);
        let mut all: Vec<Disk> = (0..w.len())
            .map(|i| Disk {
                kind: w.kind(i),
                x: w.x[i],
                y: w.y[i],
                vx: w.vx[i],
                vy: w.vy[i],
                omega: w.omega[i],
                radius: w.radius[i],
                mass: w.mass[i],
            })
            .collect();
        all.extend(cover_row(scene, top_centre + d));
        let history = snapshot_history(&engine);
        let mut world = World::new(len, &all, scene.cover.mass_g);
        // Mobile disks keep their indices (the cover goes between mobile and bottom), so the
        // history of grain–grain pairs is kept; grain–bottom pairs shift by n_cover.
        let shift = world.n_cover as u32;
        let nm = world.n_mobile as u32;
        let history = history
            .into_iter()
            .map(|(i, j, sx, sy, b)| (i, if j >= nm { j + shift } else { j }, sx, sy, b))
            .collect::<Vec<_>>();
        world.fx.iter_mut().for_each(|f| *f = 0.0);
        let max_overlap = engine.max_overlap;
        engine = Engine::new(world, dt, scene.numerics.skin_d * d, bond_range);
        engine.max_overlap = max_overlap;
        restore_history(&mut engine, &history);
    }
    stage(&mut engine, &shear_mu, p.cover_settle_s)?;
    Ok(Packing {
        key: packing_key(scene),
        history: snapshot_history(&engine),
        max_overlap_d: engine.max_overlap,
        world: engine.world,
    })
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
    let d = scene.cell.diameter_cm;
    let bond_range = if scene.cohesion.enabled { scene.cohesion.range_fraction * d } else { 0.0 };
    let mut engine = Engine::new(packing.world.clone(), plan.preflight.dt_s, scene.numerics.skin_d * d, bond_range);
    restore_history(&mut engine, &packing.history);
    engine.reset_clock();
    Ok(engine)
}

fn snapshot_history(e: &Engine) -> Vec<(u32, u32, f64, f64, bool)> {
    let nl = &e.neighbors;
    (0..nl.len())
        .filter(|&k| nl.shear_x[k] != 0.0 || nl.shear_y[k] != 0.0 || nl.bonded[k])
        .map(|k| (nl.pi[k], nl.pj[k], nl.shear_x[k], nl.shear_y[k], nl.bonded[k]))
        .collect()
}

fn restore_history(e: &mut Engine, h: &[(u32, u32, f64, f64, bool)]) {
    let nl = &mut e.neighbors;
    nl.pi = h.iter().map(|t| t.0).collect();
    nl.pj = h.iter().map(|t| t.1).collect();
    nl.shear_x = h.iter().map(|t| t.2).collect();
    nl.shear_y = h.iter().map(|t| t.3).collect();
    nl.bonded = h.iter().map(|t| t.4).collect();
    e.invalidate();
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

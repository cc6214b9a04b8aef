//! Velocity Verlet (the scheme of LAMMPS `nve/sphere`): symplectic and time-reversible for the
//! conservative part, so the energy of an undamped system does not drift (tested).
//!
//! [`Engine::verlet_step`] reads as the loop it is, one named stage after another: half kick →
//! drift → neighbour rebuild → clearing forces → contacts (with the overlap guard) → walls and
//! body forces → cover and drive → half kick; the run loop adds the output. Each stage ends with
//! a lap of a [`Timer`]: the step is generic over it, so with [`NoTimer`] (every run but
//! `slipmap run --profile`) the laps compile to nothing. The public entry points (`run`,
//! `step_once`, `evaluate_forces`, and [`Engine::run_scene`] for a scene's model) compile the
//! step for the CPU's widest vector unit ([`Isa`]); the per-disk loops run over zipped slices so
//! they vectorise, and the pair kernel is in [`crate::contact`].

use crate::error::{Overload, PairKind, RunError};
use crate::isa::Isa;
use crate::law::{Cohesion, ContactLaw, Drive, Friction, Gravity, Model, Rotation};
use crate::neighbor::{NeighborList, PairHistory};
use crate::profile::{NoTimer, Stage, Timer};
use crate::sink::{Flow, Sample, Sink};
use crate::world::{DiskKind, World};

/// A world, its neighbour list and its clock.
///
/// Read through accessors; changed only by the engine's operations, each of which marks the
/// forces stale when it must (a caller never has to).
#[derive(Clone, Debug)]
pub struct Engine {
    world: World,
    neighbors: NeighborList,
    /// Time step (s).
    dt: f64,
    /// Steps since the clock's origin (the start of the drive): t = step · dt, never accumulated.
    step: u64,
    /// Extra viscous damping on mobile disks (g/s); only the preparation uses it.
    viscous: f64,
    /// Preparation with blades only (cm/s; 0 = off, as in every shear run): the cover descends
    /// at exactly this speed, whatever the forces on it, so its blades are pushed into the bed
    /// (see [`crate::packing`]).
    cover_descent_cm_s: f64,
    /// Overlap guard, as a fraction of the pair's mean diameter (paper: d/4).
    overlap_limit: f64,
    /// Largest overlap seen since the last reset (fraction of the pair's mean diameter).
    max_overlap: f64,
    /// False when the state or the model changed since the last force evaluation: the next run
    /// then rebuilds the list and evaluates the forces before its first step.
    forces_current: bool,
    /// The instruction set the step is compiled for (speed only: every choice gives the same bytes).
    isa: Isa,
    /// The pair kernel's scratch.
    block: Box<crate::contact::Block>,
    /// 1/I of each disk, from the world's masses and radii at construction.
    inv_inertia: Vec<f64>,
    /// Threads of the pair kernel (1: the one-thread kernel, no pool) and what the threaded
    /// kernel keeps ([`crate::contact::pair_contacts_threaded`]; the same bytes either way).
    threads: usize,
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    threaded: Box<crate::contact::Threaded>,
}

impl Engine {
    /// An engine over `world` with time step `dt` (s), neighbour skin `skin` (cm) and interaction
    /// range beyond contact `bond_range` (cm). Panics if `world`'s arrays differ in length
    /// ([`World::check`]; a world from [`World::new`] never does).
    pub fn new(world: World, dt: f64, skin: f64, bond_range: f64) -> Engine {
        if let Err(e) = world.check() {
            panic!("{e}");
        }
        Engine {
            inv_inertia: world.inverse_inertia(),
            world,
            neighbors: NeighborList::new(skin, bond_range),
            dt,
            step: 0,
            viscous: 0.0,
            cover_descent_cm_s: 0.0,
            overlap_limit: crate::OVERLAP_LIMIT_D,
            max_overlap: 0.0,
            forces_current: false,
            isa: Isa::detect(),
            block: Default::default(),
            threads: 1,
            pool: None,
            threaded: Default::default(),
        }
    }

    /// Threads of the pair kernel (speed only: any count gives the same bytes). 1, the default,
    /// runs the one-thread kernel; more pay only on large cells (README, "Threads inside one
    /// cell"). Sweeps keep one thread per cell.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), RunError> {
        if threads <= 1 {
            (self.threads, self.pool) = (1, None);
            return Ok(());
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|k| format!("slipmap-pairs-{k}"))
            .build()
            .map_err(|e| RunError::Threads { threads, reason: e.to_string() })?;
        (self.threads, self.pool) = (threads, Some(std::sync::Arc::new(pool)));
        Ok(())
    }

    /// Threads of the pair kernel ([`Engine::set_threads`]).
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// The disks and the cover.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The disks, the engine given up.
    pub fn into_world(self) -> World {
        self.world
    }

    /// The neighbour list with the contacts' history.
    pub fn neighbors(&self) -> &NeighborList {
        &self.neighbors
    }

    /// Time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Change the time step (s); the clock's time is then step · new dt. The forces are evaluated
    /// afresh before the next step (a tangential spring's increment is v_t dt).
    pub fn set_time_step(&mut self, dt: f64) {
        self.dt = dt;
        self.forces_current = false;
    }

    /// Steps since the clock's origin (the start of the drive).
    pub fn step_number(&self) -> u64 {
        self.step
    }

    /// Largest overlap since the engine was made or the run began (fraction of the pair's mean
    /// diameter).
    pub fn max_overlap(&self) -> f64 {
        self.max_overlap
    }

    /// The instruction set the step runs with.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Choose the instruction set; refused (returns false, nothing changes) if this CPU lacks it.
    pub fn set_isa(&mut self, isa: Isa) -> bool {
        if isa.supported() {
            self.isa = isa;
        }
        self.isa == isa
    }

    /// Time since the clock's origin (s).
    #[inline]
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// Restart the clock (the drive's t = 0) with the cover's tether at its current x.
    pub fn reset_clock(&mut self) {
        self.step = 0;
        if let Some(c) = &mut self.world.cover {
            c.x0 = c.x;
        }
        self.forces_current = false;
    }

    /// Move the cover's tether (where the drive pulls from, PHYSICS.md §2.7) by `dx_cm` in x.
    pub fn move_tether(&mut self, dx_cm: f64) {
        if let Some(c) = &mut self.world.cover {
            c.x0 += dx_cm;
        }
        self.forces_current = false;
    }

    /// The contacts' history (springs and bonds), as a packing stores it.
    pub fn history(&self) -> Vec<PairHistory> {
        self.neighbors.history()
    }

    /// Give the contacts a stored history (e.g. a packing's); the next run rebuilds the list
    /// around it.
    pub fn restore_history(&mut self, h: &[PairHistory]) {
        self.neighbors.restore_history(h);
        self.forces_current = false;
    }

    /// The next run rebuilds the list and evaluates the forces before its first step.
    pub(crate) fn mark_forces_stale(&mut self) {
        self.forces_current = false;
    }

    /// Start the largest-overlap record afresh (at the start of a shear).
    pub(crate) fn reset_max_overlap(&mut self) {
        self.max_overlap = 0.0;
    }

    /// Extra viscous damping on the grains (g/s; 0 = none), for the preparation's settling.
    pub(crate) fn set_viscous(&mut self, g_s: f64) {
        self.viscous = g_s;
        self.forces_current = false;
    }

    /// Lower the cover at `cm_s` whatever the forces on it (0 = free again), for the bladed
    /// preparation.
    pub(crate) fn set_cover_descent(&mut self, cm_s: f64) {
        self.cover_descent_cm_s = cm_s;
    }

    /// Stop the cover in y and leave it free there.
    pub(crate) fn release_cover(&mut self) {
        self.cover_descent_cm_s = 0.0;
        if let Some(c) = &mut self.world.cover {
            c.vy = 0.0;
        }
        self.world.place_cover_disks();
        self.forces_current = false;
    }

    /// The same engine (time step, list parameters, largest overlap so far) over new disks with
    /// the given contact history.
    pub(crate) fn with_world(&self, world: World, history: &[PairHistory]) -> Engine {
        let mut e = Engine::new(world, self.dt, self.neighbors.skin(), self.neighbors.bond_range());
        e.max_overlap = self.max_overlap;
        (e.threads, e.pool) = (self.threads, self.pool.clone());
        e.restore_history(history);
        e
    }

    /// Run `steps` steps, sending a row to `sink` every `sample_every` steps. Returns the steps
    /// taken (fewer if the sink stopped the run). Continues from the last step's forces unless
    /// the state changed since.
    pub fn run<L, F, C, R, G, D, S>(
        &mut self,
        m: &Model<L, F, C, R, G, D>,
        steps: u64,
        sample_every: u64,
        sink: &mut S,
    ) -> Result<u64, RunError>
    where
        L: ContactLaw,
        F: Friction,
        C: Cohesion,
        R: Rotation,
        G: Gravity,
        D: Drive,
        S: Sink + ?Sized,
    {
        self.run_timed(m, steps, sample_every, sink, &mut NoTimer)
    }

    /// [`Engine::run`], each stage's time added to `timer`.
    pub(crate) fn run_timed<L, F, C, R, G, D, S, T>(
        &mut self,
        m: &Model<L, F, C, R, G, D>,
        steps: u64,
        sample_every: u64,
        sink: &mut S,
        timer: &mut T,
    ) -> Result<u64, RunError>
    where
        L: ContactLaw,
        F: Friction,
        C: Cohesion,
        R: Rotation,
        G: Gravity,
        D: Drive,
        S: Sink + ?Sized,
        T: Timer,
    {
        let isa = self.isa;
        isa.run(#[inline(always)] || self.run_loop(m, steps, sample_every, sink, timer))
    }

    #[inline(always)]
    fn run_loop<L, F, C, R, G, D, S, T>(
        &mut self,
        m: &Model<L, F, C, R, G, D>,
        steps: u64,
        sample_every: u64,
        sink: &mut S,
        timer: &mut T,
    ) -> Result<u64, RunError>
    where
        L: ContactLaw,
        F: Friction,
        C: Cohesion,
        R: Rotation,
        G: Gravity,
        D: Drive,
        S: Sink + ?Sized,
        T: Timer,
    {
        let io = |e: std::io::Error| RunError::Sink { reason: e.to_string() };
        let every = sample_every.max(1);
        timer.restart();
        if !self.forces_current {
            self.refresh_neighbors()?;
            timer.lap(Stage::NeighborRebuild);
            self.forces(m, timer)?;
        }
        let (mut sum_fx, mut sum_fy, mut n_acc) = (0.0, 0.0, 0u64);
        for k in 1..=steps {
            self.verlet_step(m, timer)?;
            // Output: the grains' force on the cover, averaged over the output interval.
            if let Some(c) = &self.world.cover {
                sum_fx += c.fx_grains;
                sum_fy += c.fy_grains;
            }
            n_acc += 1;
            if k % every == 0 {
                let c = self.world.cover.as_ref();
                let s = Sample {
                    step: self.step,
                    t_s: self.time(),
                    f_res_dyn: -sum_fx / n_acc as f64,
                    f_y_dyn: sum_fy / n_acc as f64,
                    f_spring_dyn: c.map_or(0.0, |c| c.f_drive),
                    x_cover_cm: c.map_or(0.0, |c| c.x),
                    y_cover_cm: c.map_or(0.0, |c| c.y),
                    vx_cover_cm_s: c.map_or(0.0, |c| c.vx),
                };
                (sum_fx, sum_fy, n_acc) = (0.0, 0.0, 0);
                if sink.record(&s).map_err(io)? == Flow::Stop {
                    timer.lap(Stage::Output);
                    return Ok(k);
                }
            }
            timer.lap(Stage::Output);
        }
        Ok(steps)
    }

    /// One velocity-Verlet step (a run of one step without output).
    pub fn step_once<L, F, C, R, G, D>(&mut self, m: &Model<L, F, C, R, G, D>) -> Result<(), RunError>
    where
        L: ContactLaw,
        F: Friction,
        C: Cohesion,
        R: Rotation,
        G: Gravity,
        D: Drive,
    {
        self.run(m, 1, u64::MAX, &mut crate::sink::NullSink).map(|_| ())
    }

    /// One velocity-Verlet step, stage by stage (each stage's time lapped into `timer`).
    #[inline(always)]
    fn verlet_step<L, F, C, R, G, D, T>(&mut self, m: &Model<L, F, C, R, G, D>, timer: &mut T) -> Result<(), RunError>
    where
        L: ContactLaw,
        F: Friction,
        C: Cohesion,
        R: Rotation,
        G: Gravity,
        D: Drive,
        T: Timer,
    {
        let dt = self.dt;
        self.half_kick(m, 0.5 * dt);
        timer.lap(Stage::HalfKick);
        self.drift(m, dt);
        timer.lap(Stage::Drift);
        self.update_neighbors()?;
        timer.lap(Stage::NeighborRebuild);
        self.forces(m, timer)?;
        self.half_kick(m, 0.5 * dt);
        timer.lap(Stage::HalfKick);
        Ok(())
    }

    /// Neighbour update (when a disk moved more than skin/2) and every force at the current
    /// positions: the middle of the step, also used alone by the contact-kernel benchmark.
    pub fn evaluate_forces<L, F, C, R, G, D>(&mut self, m: &Model<L, F, C, R, G, D>) -> Result<(), RunError>
    where
        L: ContactLaw,
        F: Friction,
        C: Cohesion,
        R: Rotation,
        G: Gravity,
        D: Drive,
    {
        let isa = self.isa;
        isa.run(
            #[inline(always)]
            || {
                self.update_neighbors()?;
                self.forces(m, &mut NoTimer)
            },
        )
    }

    /// Stage "neighbour rebuild": the list rebuilt when some disk moved more than skin/2.
    #[inline(always)]
    fn update_neighbors(&mut self) -> Result<(), RunError> {
        if self.neighbors.needs_rebuild(&self.world) {
            self.refresh_neighbors()?;
        }
        Ok(())
    }

    fn refresh_neighbors(&mut self) -> Result<(), RunError> {
        self.neighbors.rebuild(&self.world).map_err(|disk| self.non_finite(disk))
    }

    fn non_finite(&self, disk: usize) -> RunError {
        RunError::NonFinite { step: self.step, time_s: self.time(), disk, x: self.world.x[disk], y: self.world.y[disk] }
    }

    /// Each interacting pair's contact force at this instant (for output: the contact dump),
    /// from the step's own law code and the stored springs and bonds, which are not changed:
    /// positions and velocities as they are now, tangential springs at their stored elongation
    /// (no increment: LAMMPS `compute pair/local` semantics). Summed per disk, these are exactly
    /// the contact forces a force evaluation with no spring increment applies (tested). Outside
    /// the step and only computed when called; a stale neighbour list is rebuilt on a copy.
    pub fn contact_forces<L, F, C, R, G, D>(&self, m: &Model<L, F, C, R, G, D>) -> Result<Vec<crate::contact::PairForce>, RunError>
    where
        L: ContactLaw,
        F: Friction,
        C: Cohesion,
        R: Rotation,
    {
        if self.neighbors.needs_rebuild(&self.world) {
            let mut nl = self.neighbors.clone();
            nl.rebuild(&self.world).map_err(|disk| self.non_finite(disk))?;
            return Ok(crate::contact::pair_forces(&self.world, &nl, m, 0.0));
        }
        Ok(crate::contact::pair_forces(&self.world, &self.neighbors, m, 0.0))
    }

    /// v += a h (and ω += τ/I h) for the mobile disks; the cover's free directions likewise.
    #[inline(always)]
    fn half_kick<L, F, C, R, G, D: Drive>(&mut self, m: &Model<L, F, C, R, G, D>, h: f64)
    where
        R: Rotation,
        G: Gravity,
    {
        let w = &mut self.world;
        let n = w.n_mobile;
        // Zipped slices of one length: no bounds checks, so these loops vectorise.
        for (((vx, vy), (fx, fy)), inv_m) in
            w.vx[..n].iter_mut().zip(&mut w.vy[..n]).zip(w.fx[..n].iter().zip(&w.fy[..n])).zip(&w.inv_mass[..n])
        {
            let a = inv_m * h;
            *vx += fx * a;
            *vy += fy * a;
        }
        if R::ON {
            for ((om, tq), inv_i) in w.omega[..n].iter_mut().zip(&w.torque[..n]).zip(&self.inv_inertia[..n]) {
                *om += tq * inv_i * h;
            }
        }
        if let Some(c) = &mut w.cover {
            let weight = if G::ON { c.mass * m.gravity.g() } else { 0.0 };
            c.vy += (c.fy_grains - weight) / c.mass * h;
            if D::SPRING {
                c.vx += (c.fx_grains + c.f_drive) / c.mass * h;
            }
            if self.cover_descent_cm_s > 0.0 {
                c.vy = -self.cover_descent_cm_s;
            }
        }
    }

    /// x += v dt; the clock advances; a constant-velocity cover is placed exactly at x₀ + X(t).
    #[inline(always)]
    fn drift<L, F, C, R, G, D: Drive>(&mut self, m: &Model<L, F, C, R, G, D>, dt: f64) {
        let w = &mut self.world;
        let len = w.length;
        let n = w.n_mobile;
        for ((x, y), (vx, vy)) in w.x[..n].iter_mut().zip(&mut w.y[..n]).zip(w.vx[..n].iter().zip(&w.vy[..n])) {
            // Back into [0, L) by selects (no branch, so the loop vectorises).
            let xn = *x + vx * dt;
            let minus = if xn >= len { len } else { 0.0 };
            let plus = if xn < 0.0 { len } else { 0.0 };
            *x = xn - minus + plus;
            *y += vy * dt;
        }
        self.step += 1;
        let t = self.step as f64 * dt;
        if let Some(c) = &mut w.cover {
            c.y += c.vy * dt;
            if D::SPRING {
                c.x += c.vx * dt;
            } else {
                let (dx, v) = m.drive.profile().at(t);
                c.x = c.x0 + dx;
                c.vx = v;
            }
        }
        w.place_cover_disks();
    }

    /// All forces at the current positions, in four stages: clearing forces, contacts (and the
    /// overlap guard), walls and body forces (gravity, the preparation's damping), cover and
    /// drive.
    #[inline(always)]
    fn forces<L, F, C, R, G, D, T>(&mut self, m: &Model<L, F, C, R, G, D>, timer: &mut T) -> Result<(), RunError>
    where
        L: ContactLaw,
        F: Friction,
        C: Cohesion,
        R: Rotation,
        G: Gravity,
        D: Drive,
        T: Timer,
    {
        let worst = match &self.pool {
            None => {
                crate::contact::clear_forces::<R>(&mut self.world);
                timer.lap(Stage::ClearForces);
                crate::contact::pair_contacts(&mut self.world, &mut self.neighbors, &mut self.block, m, self.dt)
            }
            // The threaded kernel writes every disk's force itself.
            Some(pool) => crate::contact::pair_contacts_threaded(&mut self.world, &mut self.neighbors, &mut self.threaded, m, self.dt, pool, self.threads, self.isa),
        };
        self.max_overlap = self.max_overlap.max(worst);
        if worst > self.overlap_limit {
            return Err(self.overlap_error(m));
        }
        timer.lap(Stage::Contacts);
        self.body_forces(m);
        timer.lap(Stage::WallsAndBodyForces);
        self.cover_and_drive(m);
        timer.lap(Stage::CoverAndDrive);
        self.forces_current = true;
        Ok(())
    }

    /// Gravity on the grains (paper: g) and the preparation's extra damping. The walls — the
    /// bottom row and the cover — act through contacts.
    #[inline(always)]
    fn body_forces<L, F, C, R, G: Gravity, D>(&mut self, m: &Model<L, F, C, R, G, D>) {
        let w = &mut self.world;
        if G::ON {
            let g = m.gravity.g();
            for i in 0..w.n_mobile {
                w.fy[i] -= w.mass[i] * g;
            }
        }
        if self.viscous > 0.0 {
            for i in 0..w.n_mobile {
                w.fx[i] -= self.viscous * w.vx[i];
                w.fy[i] -= self.viscous * w.vy[i];
            }
        }
    }

    /// The grains' force on the cover (summed over its disks) and the drive's.
    #[inline(always)]
    fn cover_and_drive<L, F, C, R, G, D: Drive>(&mut self, m: &Model<L, F, C, R, G, D>) {
        let w = &mut self.world;
        let t = self.step as f64 * self.dt;
        let range = w.cover_range();
        if let Some(c) = &mut w.cover {
            let (fx, fy) = range.fold((0.0, 0.0), |(a, b), i| (a + w.fx[i], b + w.fy[i]));
            c.fx_grains = fx;
            c.fy_grains = fy;
            c.f_drive = if D::SPRING {
                // PHYSICS.md §2.7: M_c ẍ = F_x + K_c (x₀ + X(t) − x).
                let (dx, _) = m.drive.profile().at(t);
                m.drive.kc() * (c.x0 + dx - c.x)
            } else {
                -fx
            };
        }
    }

    fn overlap_error<L: ContactLaw, F, C, R, G, D>(&self, m: &Model<L, F, C, R, G, D>) -> RunError {
        let overloads = self.overloads(&m.law);
        let (i, j, overlap_d) = overloads.first().map_or((0, 0, 0.0), |o| (o.i, o.j, o.overlap_d));
        RunError::Overlap { step: self.step, time_s: self.time(), i, j, overlap_d, overloads }
    }

    /// Every listed pair overlapping beyond the guard's limit, worst first: which bodies it joins
    /// and whether it is an impact or a slow overload ([`Overload`]).
    pub fn overloads<L: ContactLaw>(&self, law: &L) -> Vec<Overload> {
        let w = &self.world;
        let nl = &self.neighbors;
        // A blade disk hangs below the cover row: its offset is below the row's (the highest).
        let row_dy = w.cover.as_ref().map_or(0.0, |c| c.offsets.iter().map(|o| o.1).fold(f64::NEG_INFINITY, f64::max));
        let mut out = Vec::new();
        for k in 0..nl.pi.len() {
            let (i, j) = (nl.pi[k] as usize, nl.pj[k] as usize);
            let dx = w.wrap_dx(w.x[i] - w.x[j]);
            let dy = w.y[i] - w.y[j];
            let r = (dx * dx + dy * dy).sqrt();
            let rsum = w.radius[i] + w.radius[j];
            let o = (rsum - r) / rsum;
            if !(o > self.overlap_limit) {
                continue;
            }
            let kind = match w.kind(j) {
                DiskKind::Mobile => PairKind::GrainGrain,
                DiskKind::Bottom => PairKind::GrainBottom,
                DiskKind::Cover => {
                    let c = w.cover.as_ref().expect("a cover disk has a cover");
                    if c.offsets[j - w.n_mobile].1 < row_dy - 0.5 * w.radius[j] {
                        PairKind::GrainBlade
                    } else {
                        PairKind::GrainCover
                    }
                }
            };
            let approach = -((w.vx[i] - w.vx[j]) * dx + (w.vy[i] - w.vy[j]) * dy) / r;
            let meff = 1.0 / (w.inv_mass[i] + w.inv_mass[j]);
            let (f_spring, _) = law.normal(r, rsum, meff);
            // Contact forces only: the guard runs before gravity is added (at g = 1 a grain's
            // weight is ~1e-3 of a spring force at d/4).
            let impact = w.fx[i].hypot(w.fy[i]) >= 0.5 * f_spring;
            out.push(Overload { i, j, kind, overlap_d: o, approach_cm_s: approach, impact });
        }
        out.sort_by(|a, b| b.overlap_d.total_cmp(&a.overlap_d));
        out
    }

    /// Total mechanical energy (erg): the sum of [`Engine::energy_terms`]. Exact for conservative
    /// models; with damping it can only decrease.
    pub fn energy<L, F, C, R, G, D>(&self, m: &Model<L, F, C, R, G, D>) -> f64
    where
        L: ContactLaw,
        F: Friction,
        C: Cohesion,
        G: Gravity,
    {
        self.energy_terms(m).total()
    }

    /// The mechanical energy's terms (erg), each summed on its own (the golden files keep them apart).
    pub fn energy_terms<L, F, C, R, G, D>(&self, m: &Model<L, F, C, R, G, D>) -> EnergyTerms
    where
        L: ContactLaw,
        F: Friction,
        C: Cohesion,
        G: Gravity,
    {
        let w = &self.world;
        let nl = &self.neighbors;
        let mut t = EnergyTerms { kinetic: w.kinetic_energy(), ..EnergyTerms::default() };
        for k in 0..nl.pi.len() {
            let (i, j) = (nl.pi[k] as usize, nl.pj[k] as usize);
            let dx = w.wrap_dx(w.x[i] - w.x[j]);
            let dy = w.y[i] - w.y[j];
            let r = (dx * dx + dy * dy).sqrt();
            let rsum = w.radius[i] + w.radius[j];
            if r < rsum {
                t.normal += m.law.normal_energy(r, rsum);
                if F::ON {
                    let meff = 1.0 / (w.inv_mass[i] + w.inv_mass[j]);
                    let (kt, _) = m.law.tangential(r, rsum, meff);
                    t.tangential += 0.5 * kt * (nl.shear_x[k].powi(2) + nl.shear_y[k].powi(2));
                }
            }
            if C::ON && nl.bonded[k] {
                t.bond += m.cohesion.energy(r, rsum, m.cohesion.range(w.radius[i], w.radius[j]));
            }
        }
        if G::ON {
            let g = m.gravity.g();
            for i in 0..w.n_mobile {
                t.gravity += w.mass[i] * g * w.y[i];
            }
            if let Some(c) = &w.cover {
                t.gravity += c.mass * g * c.y;
            }
        }
        t
    }
}

/// The terms of the mechanical energy (erg), from [`Engine::energy_terms`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyTerms {
    pub kinetic: f64,
    /// Normal springs (eq. 1's elastic part).
    pub normal: f64,
    /// Tangential springs (the friction history).
    pub tangential: f64,
    /// Cohesive bonds.
    pub bond: f64,
    /// Gravity (mobile disks and the cover).
    pub gravity: f64,
}

impl EnergyTerms {
    pub fn total(&self) -> f64 {
        self.kinetic + self.normal + self.tangential + self.bond + self.gravity
    }
}

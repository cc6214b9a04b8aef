//! The pair kernel: every contact force of one step (paper eqs. 1–6, PHYSICS.md §2.1–2.5).
//!
//! The neighbour list is walked in blocks of [`BLOCK`] pairs, in three passes per block:
//!
//! 1. **gather** (scalar): the pair's relative position and velocity from the disk arrays;
//! 2. **laws** (branch-free, so the compiler vectorises it): normal spring and dashpot, bond,
//!    Cundall–Strack spring with the Coulomb cap. A listed pair that is not touching goes through
//!    the same arithmetic with weight 0 — its force is 0 and its spring resets — and a sliding
//!    contact is chosen by a select, not a branch. Four loops over the block (geometry, normal
//!    force, spring, Coulomb cap), each holding part of the law's chain of square roots and
//!    divisions, so the CPU overlaps more lanes than one long loop lets it (~15 % on Zen 2);
//! 3. **scatter** (scalar, in pair order): forces and torques onto the disks.
//!
//! Pass 2 does, lane by lane, exactly the arithmetic a scalar loop would, in the same order
//! (Rust never contracts a·b + c into a fused multiply-add), so the result does not depend on
//! the vector width: the AVX2 and AVX-512 builds of the step picked at run time
//! ([`crate::isa::Isa`]) give the same bytes as the baseline one (tested).

use crate::law::{Cohesion, ContactLaw, Friction, Model, Rotation};
use crate::neighbor::NeighborList;
use crate::world::{wrap, World};

/// Pairs per block: the block's scratch (28 arrays of 64 f64, ~14 KB) stays in L1.
pub const BLOCK: usize = 64;

/// Per-block scratch, one lane per pair; kept by the engine so a step allocates and clears nothing.
#[derive(Clone)]
pub struct Block {
    dx: [f64; BLOCK],
    dy: [f64; BLOCK],
    dvx: [f64; BLOCK],
    dvy: [f64; BLOCK],
    /// r_i ω_i + r_j ω_j (cm/s), the rolling part of the contact velocity (eq. 5).
    wr: [f64; BLOCK],
    /// Bond range s_c (cm) and "both are grains" (1/0), cohesion only.
    range: [f64; BLOCK],
    grains: [f64; BLOCK],
    bond: [f64; BLOCK],
    fx: [f64; BLOCK],
    fy: [f64; BLOCK],
    /// Tangential force's moment arm factor n × f_t (dyn); the disks' torques are −r · tor.
    tor: [f64; BLOCK],
    /// Handed from loop to loop of the laws pass: unit normal, distance (cm), touching (1/0);
    /// with friction, the tangential velocity (cm/s) and the force pressing the surfaces (dyn).
    nx: [f64; BLOCK],
    ny: [f64; BLOCK],
    r: [f64; BLOCK],
    on: [f64; BLOCK],
    vtx: [f64; BLOCK],
    vty: [f64; BLOCK],
    press: [f64; BLOCK],
    /// Handed from the spring loop to the Coulomb loop: the spring's elongation (cm) and force
    /// (dyn) before the cap, |f|², the cap μ|f_n| (dyn), c_t/k_t (s), and |s|² before projection.
    sx: [f64; BLOCK],
    sy: [f64; BLOCK],
    fsx: [f64; BLOCK],
    fsy: [f64; BLOCK],
    fs2: [f64; BLOCK],
    cap: [f64; BLOCK],
    ct: [f64; BLOCK],
    smag2: [f64; BLOCK],
    /// Per lane, over all blocks of the step: the (δ, d̄) of the largest overlap ratio δ/d̄ seen,
    /// kept as a pair so the step divides once, not once per contact.
    best_delta: [f64; BLOCK],
    best_rsum: [f64; BLOCK],
}

impl std::fmt::Debug for Block {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Block")
    }
}

impl Default for Box<Block> {
    fn default() -> Box<Block> {
        Box::new(Block::new())
    }
}

impl Block {
    fn new() -> Block {
        let z = [0.0; BLOCK];
        Block {
            dx: z,
            dy: z,
            dvx: z,
            dvy: z,
            wr: z,
            range: z,
            grains: z,
            bond: z,
            fx: z,
            fy: z,
            tor: z,
            nx: z,
            ny: z,
            r: z,
            on: z,
            vtx: z,
            vty: z,
            press: z,
            sx: z,
            sy: z,
            fsx: z,
            fsy: z,
            fs2: z,
            cap: z,
            ct: z,
            smag2: z,
            best_delta: z,
            best_rsum: [1.0; BLOCK],
        }
    }
}

/// A stretch of the pair list as the kernel sees it: what it reads of each pair, and the history
/// (springs, bonds) it updates. The whole list for one thread; a whole number of blocks of it for
/// each thread of [`pair_contacts_threaded`] (their stretches are disjoint, so each owns its
/// history).
struct Pairs<'a> {
    pi: &'a [u32],
    pj: &'a [u32],
    rsum: &'a [f64],
    meff: &'a [f64],
    shear_x: &'a mut [f64],
    shear_y: &'a mut [f64],
    bonded: &'a mut [bool],
}

impl<'a> Pairs<'a> {
    fn of(nl: &'a mut NeighborList) -> Pairs<'a> {
        Pairs {
            pi: &nl.pi,
            pj: &nl.pj,
            rsum: &nl.rsum,
            meff: &nl.meff,
            shear_x: &mut nl.shear_x,
            shear_y: &mut nl.shear_y,
            bonded: &mut nl.bonded,
        }
    }

    fn len(&self) -> usize {
        self.pi.len()
    }

    /// The first k pairs and the rest.
    fn split_at(self, k: usize) -> (Pairs<'a>, Pairs<'a>) {
        let (sx0, sx1) = self.shear_x.split_at_mut(k);
        let (sy0, sy1) = self.shear_y.split_at_mut(k);
        let (b0, b1) = self.bonded.split_at_mut(k);
        (
            Pairs { pi: &self.pi[..k], pj: &self.pj[..k], rsum: &self.rsum[..k], meff: &self.meff[..k], shear_x: sx0, shear_y: sy0, bonded: b0 },
            Pairs { pi: &self.pi[k..], pj: &self.pj[k..], rsum: &self.rsum[k..], meff: &self.meff[k..], shear_x: sx1, shear_y: sy1, bonded: b1 },
        )
    }
}

/// Zero every disk's force (and torque, with rotation) before the contacts are summed.
#[inline(always)]
pub fn clear_forces<R: Rotation>(w: &mut World) {
    w.fx.iter_mut().for_each(|f| *f = 0.0);
    w.fy.iter_mut().for_each(|f| *f = 0.0);
    if R::ON {
        w.torque.iter_mut().for_each(|t| *t = 0.0);
    }
}

/// Every listed pair's contact force added into `w.fx`, `w.fy`, `w.torque` (zeroed first by
/// [`clear_forces`]: the step's two stages "clearing forces" and "contacts"). Updates the springs
/// and bonds in `nl`. Returns the largest overlap / d̄ of a touching pair. Inlined into the step,
/// so it is compiled for the vector width the step was ([`crate::Isa`]).
///
/// Panics if `nl` was not last rebuilt for a world of `w`'s size (an O(1) check: the indices
/// themselves were validated at that rebuild).
#[inline(always)]
pub fn pair_contacts<L, F, C, R, G, D>(
    w: &mut World,
    nl: &mut NeighborList,
    b: &mut Block,
    m: &Model<L, F, C, R, G, D>,
    dt: f64,
) -> f64
where
    L: ContactLaw,
    F: Friction,
    C: Cohesion,
    R: Rotation,
{
    let np = nl.pj.len();
    assert!(nl.is_built_for(w) && w.is_consistent(), "neighbour list is stale: rebuild it after changing the world");
    b.best_delta = [0.0; BLOCK];
    b.best_rsum = [1.0; BLOCK];
    // Disk i's force and torque are summed in registers over its consecutive pairs (the list is
    // sorted by i) and stored once: no read-modify-write chain through memory.
    let mut acc = Accumulator { cur: usize::MAX, ax: 0.0, ay: 0.0, at: 0.0 };
    let mut p = Pairs::of(nl);
    let mut k0 = 0;
    while k0 < np {
        let n = BLOCK.min(np - k0);
        gather::<C, R>(w, &p, &m.cohesion, k0, n, b);
        laws(m, &mut p, k0, n, dt, b);
        scatter::<C, R>(w, &mut p, k0, n, b, &mut acc);
        k0 += n;
    }
    acc.flush::<R>(&mut w.fx, &mut w.fy, &mut w.torque);
    largest_overlap(b)
}

/// The largest δ/d̄ over a block's lanes (one division).
fn largest_overlap(b: &Block) -> f64 {
    let (d, r) = (0..BLOCK).fold((0.0, 1.0), |(d, r), l| {
        if b.best_delta[l] * r > d * b.best_rsum[l] {
            (b.best_delta[l], b.best_rsum[l])
        } else {
            (d, r)
        }
    });
    d / r
}

/// What the threaded kernel ([`pair_contacts_threaded`]) keeps between steps: each thread's block
/// scratch, every pair's force, and for each disk the pairs whose forces it sums, in the order
/// the one-thread kernel adds them (rebuilt with the list).
#[derive(Clone, Debug, Default)]
pub struct Threaded {
    blocks: Vec<Box<Block>>,
    /// Each pair's force on i (dyn) and the tangential force's n × f_t (dyn), as the laws pass
    /// leaves them in the block: one record per pair, so the second pass, which reads a disk's
    /// incoming pairs scattered over the list, loads one cache line per pair, not three.
    force: Vec<[f64; 3]>,
    /// The list build ([`NeighborList::builds`], pairs, disks) the orders below are for.
    built_for: Option<(u64, usize, usize)>,
    /// The pairs where disk d is the partner j, in pair order: `incoming[in_start[d]..in_start[d + 1]]`.
    in_start: Vec<u32>,
    incoming: Vec<u32>,
    /// Disk d's own pairs (the list is sorted by i): `own_start[d]..own_start[d + 1]`.
    own_start: Vec<u32>,
}

impl Threaded {
    /// The orders for the list as last rebuilt (a counting sort of the pairs by j, which keeps
    /// their order; and the runs of equal i).
    fn refresh(&mut self, nl: &NeighborList, n: usize, threads: usize) {
        let np = nl.pi.len();
        if self.built_for != Some((nl.builds(), np, n)) {
            starts_of(&nl.pj, n, &mut self.in_start);
            self.incoming.clear();
            self.incoming.resize(np, 0);
            let mut fill = self.in_start[..n].to_vec();
            for (k, &j) in nl.pj.iter().enumerate() {
                self.incoming[fill[j as usize] as usize] = k as u32;
                fill[j as usize] += 1;
            }
            starts_of(&nl.pi, n, &mut self.own_start);
            self.built_for = Some((nl.builds(), np, n));
        }
        self.force.resize(np, [0.0; 3]);
        self.blocks.resize_with(threads, Default::default);
    }
}

/// `starts[d]..starts[d + 1]`: where disk d's entries would sit in `disks` sorted (a counting
/// sort's offsets; n + 1 of them).
fn starts_of(disks: &[u32], n: usize, starts: &mut Vec<u32>) {
    starts.clear();
    starts.resize(n + 1, 0);
    for &d in disks {
        starts[d as usize + 1] += 1;
    }
    for d in 0..n {
        starts[d + 1] += starts[d];
    }
}

/// [`pair_contacts`] on `threads` threads of `pool`, each step's bytes the same as one thread's
/// (tested), whatever the thread count. Also zeroes the forces (no [`clear_forces`] needed).
///
/// Two passes. (1) The list cut into `threads` stretches of whole blocks: each thread gathers and
/// applies the laws to its stretch's blocks, exactly as the one-thread kernel does (the blocks,
/// hence the lanes, are the same) and keeps every pair's force. (2) The disks cut into `threads`
/// ranges: each disk's force is summed in the one-thread kernel's order — first, from zero, the
/// pairs where it is the partner j, in pair order (those all come before its own pairs, the
/// list being sorted by i < j), then the sum of its own pairs, from zero — so the additions are
/// the same IEEE operations in the same order. Every `isa` build gives the same bytes too: each
/// thread's work is compiled for `isa`.
#[allow(clippy::too_many_arguments)]
pub fn pair_contacts_threaded<L, F, C, R, G, D>(
    w: &mut World,
    nl: &mut NeighborList,
    t: &mut Threaded,
    m: &Model<L, F, C, R, G, D>,
    dt: f64,
    pool: &rayon::ThreadPool,
    threads: usize,
    isa: crate::isa::Isa,
) -> f64
where
    L: ContactLaw,
    F: Friction,
    C: Cohesion,
    R: Rotation,
    G: Sync,
    D: Sync,
{
    assert!(nl.is_built_for(w) && w.is_consistent(), "neighbour list is stale: rebuild it after changing the world");
    let (np, n) = (nl.pi.len(), w.len());
    t.refresh(nl, n, threads);
    let Threaded { blocks, force, in_start, incoming, own_start, .. } = t;
    // (1) Each thread's stretch of whole blocks and its share of the per-pair forces.
    let nblocks = np.div_ceil(BLOCK);
    let mut stretches = Vec::with_capacity(threads);
    let (mut rest, mut forces) = (Pairs::of(nl), &mut force[..]);
    let mut taken = 0;
    for c in 0..threads {
        let end = ((c + 1) * nblocks / threads * BLOCK).min(np);
        let k = end - taken;
        let (p, r) = rest.split_at(k);
        let (f, f2) = forces.split_at_mut(k);
        stretches.push((p, f));
        (rest, forces, taken) = (r, f2, end);
    }
    let world: &World = w;
    pool.scope(|s| {
        for ((p, f), b) in stretches.into_iter().zip(blocks.iter_mut()) {
            s.spawn(move |_| isa.run(#[inline(always)] || stretch_forces(world, p, m, dt, b, f)));
        }
    });
    // (2) Each thread's range of disks.
    let (force, in_start, incoming, own_start) = (&force[..], &in_start[..], &incoming[..], &own_start[..]);
    let rad = &w.radius[..];
    let per = n.div_ceil(threads).max(1);
    pool.scope(|s| {
        let ranges = w.fx.chunks_mut(per).zip(w.fy.chunks_mut(per)).zip(w.torque.chunks_mut(per)).enumerate();
        for (c, ((fx, fy), tq)) in ranges {
            s.spawn(move |_| {
                isa.run(
                    #[inline(always)]
                    || {
                        for (o, d) in (c * per..c * per + fx.len()).enumerate() {
                            let r = rad[d];
                            let (mut sx, mut sy, mut st) = (0.0, 0.0, 0.0);
                            for &k in &incoming[in_start[d] as usize..in_start[d + 1] as usize] {
                                let [fx, fy, tor] = force[k as usize];
                                sx -= fx;
                                sy -= fy;
                                if R::ON {
                                    st -= r * tor;
                                }
                            }
                            let own = own_start[d] as usize..own_start[d + 1] as usize;
                            if !own.is_empty() {
                                let (mut ax, mut ay, mut at) = (0.0, 0.0, 0.0);
                                for &[fx, fy, tor] in &force[own] {
                                    ax += fx;
                                    ay += fy;
                                    if R::ON {
                                        at -= r * tor;
                                    }
                                }
                                sx += ax;
                                sy += ay;
                                st += at;
                            }
                            fx[o] = sx;
                            fy[o] = sy;
                            if R::ON {
                                tq[o] = st;
                            }
                        }
                    },
                )
            });
        }
    });
    // The largest overlap: lane by lane over the threads' blocks in list order, as one thread's
    // block sees them.
    let mut all = Block::new();
    for b in blocks.iter() {
        for l in 0..BLOCK {
            if b.best_delta[l] * all.best_rsum[l] > all.best_delta[l] * b.best_rsum[l] {
                (all.best_delta[l], all.best_rsum[l]) = (b.best_delta[l], b.best_rsum[l]);
            }
        }
    }
    largest_overlap(&all)
}

/// Pass (1) of [`pair_contacts_threaded`] over one stretch: the one-thread kernel's gather and
/// laws, block by block, each pair's force kept.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn stretch_forces<L, F, C, R, G, D>(w: &World, mut p: Pairs<'_>, m: &Model<L, F, C, R, G, D>, dt: f64, b: &mut Block, force: &mut [[f64; 3]])
where
    L: ContactLaw,
    F: Friction,
    C: Cohesion,
    R: Rotation,
{
    b.best_delta = [0.0; BLOCK];
    b.best_rsum = [1.0; BLOCK];
    let np = p.len();
    let mut k0 = 0;
    while k0 < np {
        let n = BLOCK.min(np - k0);
        gather::<C, R>(w, &p, &m.cohesion, k0, n, b);
        laws(m, &mut p, k0, n, dt, b);
        for (l, f) in force[k0..k0 + n].iter_mut().enumerate() {
            *f = [b.fx[l], b.fy[l], if R::ON { b.tor[l] } else { 0.0 }];
        }
        if C::ON {
            keep_bonds(&mut p, k0, n, b);
        }
        k0 += n;
    }
}

struct Accumulator {
    cur: usize,
    ax: f64,
    ay: f64,
    at: f64,
}

impl Accumulator {
    #[inline(always)]
    fn flush<R: Rotation>(&mut self, fx: &mut [f64], fy: &mut [f64], torque: &mut [f64]) {
        if self.cur != usize::MAX {
            fx[self.cur] += self.ax;
            fy[self.cur] += self.ay;
            if R::ON {
                torque[self.cur] += self.at;
            }
        }
    }
}

/// Disk arrays read by index from the pair list without a bounds check per access.
///
/// Sound because of the neighbour list's invariant: its last rebuild checked every pair index
/// against the size of the world it was built for ([`NeighborList::rebuild`]), the world's
/// per-disk arrays all have that length ([`World::check`], asserted at the same rebuild), and
/// `pair_contacts` / `pair_forces` refuse a list not built for a world of this size
/// ([`NeighborList::is_built_for`]) and a world whose arrays differ in length (O(1) checks). So no per-step scan of the indices is needed.
#[inline(always)]
fn at(v: &[f64], i: usize) -> f64 {
    debug_assert!(i < v.len());
    // SAFETY: i < v.len(), by the rebuild invariant above.
    unsafe { *v.get_unchecked(i) }
}

#[inline(always)]
fn at_mut(v: &mut [f64], i: usize) -> &mut f64 {
    debug_assert!(i < v.len());
    // SAFETY: as for `at`.
    unsafe { v.get_unchecked_mut(i) }
}

/// Pass 1: relative position (minimum image in x) and velocity of each pair, j to i.
#[inline(always)]
fn gather<C: Cohesion, R: Rotation>(w: &World, p: &Pairs<'_>, cohesion: &C, k0: usize, n: usize, b: &mut Block) {
    let (pi, pj) = (&p.pi[k0..k0 + n], &p.pj[k0..k0 + n]);
    let len = w.length;
    let (x, y, vx, vy, om, rad) = (&w.x[..], &w.y[..], &w.vx[..], &w.vy[..], &w.omega[..], &w.radius[..]);
    for l in 0..n {
        let (i, j) = (pi[l] as usize, pj[l] as usize);
        b.dx[l] = wrap(at(x, i) - at(x, j), len);
        b.dy[l] = at(y, i) - at(y, j);
        b.dvx[l] = at(vx, i) - at(vx, j);
        b.dvy[l] = at(vy, i) - at(vy, j);
        if R::ON {
            b.wr[l] = at(rad, i) * at(om, i) + at(rad, j) * at(om, j);
        }
        if C::ON {
            b.range[l] = cohesion.range(at(rad, i), at(rad, j));
            b.bond[l] = if p.bonded[k0 + l] { 1.0 } else { 0.0 };
            b.grains[l] = if j < w.n_mobile { 1.0 } else { 0.0 };
        }
    }
}

/// Pass 2: the force laws, branch-free (selects only), one lane per pair, in four loops: the
/// geometry (distance and unit normal), the normal force (and the bond), then friction's spring
/// and its Coulomb cap. Each loop's lanes are independent and its dependency chain a part of the
/// law's (the square roots and divisions are spread over them), so the CPU overlaps more lanes;
/// the operations and their order are the one-loop law's (same bytes).
#[inline(always)]
fn laws<L, F, C, R, G, D>(m: &Model<L, F, C, R, G, D>, p: &mut Pairs<'_>, k0: usize, n: usize, dt: f64, b: &mut Block)
where
    L: ContactLaw,
    F: Friction,
    C: Cohesion,
    R: Rotation,
{
    normal_laws::<L, F, C, R, G, D>(m, p, k0, n, b);
    if F::ON {
        friction_laws::<L, F, C, R, G, D>(m, p, k0, n, dt, b);
    }
}

/// Pass 2a, first loop: each pair's distance, unit normal and contact (and the lane's largest
/// overlap), for the laws after it: a square root and a division per lane, nothing else on
/// their dependency chain.
#[inline(always)]
fn geometry(rsums: &[f64], n: usize, b: &mut Block) {
    for l in 0..n {
        let (dx, dy) = (b.dx[l], b.dy[l]);
        let rsum = rsums[l];
        let rsq = dx * dx + dy * dy;
        let touching = rsq < rsum * rsum;
        let r = rsq.sqrt();
        let rinv = 1.0 / r;
        // Unit normal, from j to i.
        (b.nx[l], b.ny[l], b.r[l], b.on[l]) = (dx * rinv, dy * rinv, r, if touching { 1.0 } else { 0.0 });
        // Largest δ/d̄ of the lane: δ/d̄ > δ_best/d̄_best without dividing (d̄ > 0).
        let delta = rsum - r;
        let larger = delta * b.best_rsum[l] > b.best_delta[l] * rsum;
        b.best_delta[l] = if larger { delta } else { b.best_delta[l] };
        b.best_rsum[l] = if larger { rsum } else { b.best_rsum[l] };
    }
}

/// Pass 2a: the geometry loop, then normal spring and dashpot (eq. 1) and the cohesion bond
/// (eq. 6); with friction, what the tangential pass needs.
#[inline(always)]
fn normal_laws<L, F, C, R, G, D>(m: &Model<L, F, C, R, G, D>, p: &Pairs<'_>, k0: usize, n: usize, b: &mut Block)
where
    L: ContactLaw,
    F: Friction,
    C: Cohesion,
    R: Rotation,
{
    let rsums = &p.rsum[k0..k0 + n];
    let meffs = &p.meff[k0..k0 + n];
    geometry(rsums, n, b);
    for l in 0..n {
        let (dx, dy) = (b.dx[l], b.dy[l]);
        let rsum = rsums[l];
        let (nx, ny, r, on) = (b.nx[l], b.ny[l], b.r[l], b.on[l]);
        let touching = on != 0.0;
        let (vrx, vry) = (b.dvx[l], b.dvy[l]);
        let vn = vrx * nx + vry * ny;
        let meff = meffs[l];
        let (f_spring, c_n) = m.law.normal(r, rsum, meff);
        // The contact's normal force along n (repulsive > 0): spring minus dashpot (eq. 1),
        // floored at 0 under limit_damping.
        let f_contact = L::contact_force(f_spring, c_n, vn);
        let mut fx = f_contact * nx * on;
        let mut fy = f_contact * ny * on;
        // What presses the surfaces together, for the Coulomb cap: the contact's force plus,
        // with cohesion, the bond's pull (PHYSICS.md §2.5; LAMMPS' DMT cap μ|F_n + 2 F_pulloff|
        // with F_n = F_contact − F_coh). The bond raises the cap: a bonded pair at rest, where
        // spring and bond balance, keeps its friction.
        let mut f_pressing = f_contact;
        if C::ON {
            // A grain–grain bond forms at touch and pulls until it breaks (PHYSICS.md §2.5).
            let range = b.range[l];
            let alive = touching || (b.bond[l] != 0.0 && r < rsum + range);
            let bond = if alive { b.grains[l] } else { 0.0 };
            let fc = bond * m.cohesion.force(r, rsum, range);
            let f_over_r = fc / r;
            fx = if touching { fx - fc * nx } else { -(f_over_r * dx) };
            fy = if touching { fy - fc * ny } else { -(f_over_r * dy) };
            f_pressing += fc;
            b.bond[l] = bond;
        }
        if F::ON {
            // Relative tangential velocity at the contact, with rotation (eqs. 3–5).
            let mut vtx = vrx - vn * nx;
            let mut vty = vry - vn * ny;
            if R::ON {
                let wr = b.wr[l];
                vtx += ny * wr;
                vty -= nx * wr;
            }
            (b.vtx[l], b.vty[l], b.press[l]) = (vtx, vty, f_pressing);
        }
        b.fx[l] = fx;
        b.fy[l] = fy;
        // Without friction there is no torque (with it, the Coulomb loop writes it).
        if !F::ON {
            b.tor[l] = 0.0;
        }
    }
}

/// Pass 2b: the Cundall–Strack spring with its dashpot and the Coulomb cap (eqs. 3–4).
#[inline(always)]
fn friction_laws<L, F, C, R, G, D>(m: &Model<L, F, C, R, G, D>, p: &mut Pairs<'_>, k0: usize, n: usize, dt: f64, b: &mut Block)
where
    L: ContactLaw,
    F: Friction,
{
    let rsums = &p.rsum[k0..k0 + n];
    let meffs = &p.meff[k0..k0 + n];
    let shx = &mut p.shear_x[k0..k0 + n];
    let shy = &mut p.shear_y[k0..k0 + n];
    let mu = m.friction.mu();
    // The spring, up to its force before the cap.
    for l in 0..n {
        let (nx, ny, r) = (b.nx[l], b.ny[l], b.r[l]);
        let (vtx, vty) = (b.vtx[l], b.vty[l]);
        let (rsum, meff) = (rsums[l], meffs[l]);
        // Cundall–Strack spring: integrate the elongation, keep it in the tangent plane.
        let mut sx = shx[l] + vtx * dt;
        let mut sy = shy[l] + vty * dt;
        let shr_mag2 = sx * sx + sy * sy;
        let rsht = sx * nx + sy * ny;
        sx -= rsht * nx;
        sy -= rsht * ny;
        let (kt, c_t) = m.law.tangential(r, rsum, meff);
        let fsx = -(kt * sx + c_t * vtx);
        let fsy = -(kt * sy + c_t * vty);
        (b.sx[l], b.sy[l], b.fsx[l], b.fsy[l]) = (sx, sy, fsx, fsy);
        b.fs2[l] = fsx * fsx + fsy * fsy;
        b.cap[l] = mu * b.press[l].abs();
        b.ct[l] = c_t / kt;
        b.smag2[l] = shr_mag2;
    }
    // Coulomb: |f_t| ≤ μ|f_n|; a sliding spring slips to the length that gives the cap (an
    // unstretched one just carries no force). Both outcomes are computed, one kept.
    for l in 0..n {
        let (nx, ny, on) = (b.nx[l], b.ny[l], b.on[l]);
        let (vtx, vty) = (b.vtx[l], b.vty[l]);
        let (sx, sy, fsx, fsy) = (b.sx[l], b.sy[l], b.fsx[l], b.fsy[l]);
        let (fs2, cap, ct) = (b.fs2[l], b.cap[l], b.ct[l]);
        let slide = fs2 > cap * cap;
        let ratio = cap / fs2.sqrt();
        let sx_slip = ratio * (sx + ct * vtx) - ct * vtx;
        let sy_slip = ratio * (sy + ct * vty) - ct * vty;
        let (fsx, fsy, sx, sy) = match (slide, b.smag2[l] != 0.0) {
            (false, _) => (fsx, fsy, sx, sy),
            (true, true) => (fsx * ratio, fsy * ratio, sx_slip, sy_slip),
            (true, false) => (0.0, 0.0, sx, sy),
        };
        // Contact lost: the tangential spring is reset (paper, below eq. 4).
        shx[l] = sx * on;
        shy[l] = sy * on;
        b.fx[l] += fsx * on;
        b.fy[l] += fsy * on;
        b.tor[l] = (nx * fsy - ny * fsx) * on;
    }
}

/// Pass 3: forces onto the disks in pair order.
#[inline(always)]
fn scatter<C: Cohesion, R: Rotation>(
    w: &mut World,
    p: &mut Pairs<'_>,
    k0: usize,
    n: usize,
    b: &Block,
    acc: &mut Accumulator,
) {
    let (pi, pj) = (&p.pi[k0..k0 + n], &p.pj[k0..k0 + n]);
    let rad = &w.radius[..];
    let (fxs, fys, tqs) = (&mut w.fx[..], &mut w.fy[..], &mut w.torque[..]);
    for l in 0..n {
        let (i, j) = (pi[l] as usize, pj[l] as usize);
        if i != acc.cur {
            acc.flush::<R>(fxs, fys, tqs);
            (acc.cur, acc.ax, acc.ay, acc.at) = (i, 0.0, 0.0, 0.0);
        }
        let (fx, fy) = (b.fx[l], b.fy[l]);
        acc.ax += fx;
        acc.ay += fy;
        *at_mut(fxs, j) -= fx;
        *at_mut(fys, j) -= fy;
        if R::ON {
            let tor = b.tor[l];
            acc.at -= at(rad, i) * tor;
            *at_mut(tqs, j) -= at(rad, j) * tor;
        }
    }
    if C::ON {
        keep_bonds(p, k0, n, b);
    }
}

/// The block's bonds back into the history (cohesion only).
#[inline(always)]
fn keep_bonds(p: &mut Pairs<'_>, k0: usize, n: usize, b: &Block) {
    for l in 0..n {
        p.bonded[k0 + l] = b.bond[l] != 0.0;
    }
}

/// One interacting pair's force, as the pair kernel computes it (see [`pair_forces`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairForce {
    /// The pair's disks (world indices; i is mobile, i < j).
    pub i: usize,
    pub j: usize,
    /// Branch vector from j's centre to i's (cm), the minimum image across the periodic x.
    pub dx: f64,
    pub dy: f64,
    /// True while the disks overlap; false for a cohesion bond stretched past contact.
    pub touching: bool,
    /// Force on i by j (dyn); j feels its opposite (Newton's third law).
    pub fx: f64,
    pub fy: f64,
    /// Normal component f · n, n the unit branch vector (dyn; repulsive > 0, a bond's pull < 0):
    /// spring, dashpot and bond together (eqs. 1, 6).
    pub f_normal: f64,
    /// Tangential component along t = (−n_y, n_x) (dyn): the Cundall–Strack spring and its
    /// dashpot after the Coulomb cap (eqs. 3–4), |f_t| ≤ μ |f_normal + 2 f_cohesion| (the contact's
    /// force plus the bond's pull, PHYSICS.md §2.5). Disk i's
    /// torque from it is −r_i · f_t, j's −r_j · f_t.
    pub f_tangential: f64,
    /// The cohesion bond's pull (dyn, ≥ 0; 0 without a bond), included in `f_normal` (PHYSICS.md §2.5).
    pub f_cohesion: f64,
}

/// Every interacting pair's force (touching, or held by a cohesion bond) at `w`'s positions and
/// velocities with the springs and bonds of `nl`, computed by the step's own passes (gather, laws)
/// on a copy of the history: nothing in `nl` changes. `dt` is the spring's increment as in the
/// step: [`pair_contacts`] with the same `dt` adds exactly these forces (tested); dt = 0 gives the
/// springs at their stored elongation (LAMMPS `compute pair/local` semantics). Allocates; for
/// output, never called by the step. `nl` must be current for `w` (see [`NeighborList::needs_rebuild`]).
pub fn pair_forces<L, F, C, R, G, D>(w: &World, nl: &NeighborList, m: &Model<L, F, C, R, G, D>, dt: f64) -> Vec<PairForce>
where
    L: ContactLaw,
    F: Friction,
    C: Cohesion,
    R: Rotation,
{
    assert!(nl.is_built_for(w) && w.is_consistent(), "neighbour list is stale: rebuild it after changing the world");
    let mut history = nl.clone();
    let mut b = Block::new();
    let mut out = Vec::new();
    let np = nl.pj.len();
    let mut k0 = 0;
    while k0 < np {
        let n = BLOCK.min(np - k0);
        let mut p = Pairs::of(&mut history);
        gather::<C, R>(w, &p, &m.cohesion, k0, n, &mut b);
        laws(m, &mut p, k0, n, dt, &mut b);
        for l in 0..n {
            let k = k0 + l;
            let (dx, dy, rsum) = (b.dx[l], b.dy[l], nl.rsum[k]);
            let touching = dx * dx + dy * dy < rsum * rsum;
            if !touching && !(C::ON && b.bond[l] != 0.0) {
                continue;
            }
            let r = (dx * dx + dy * dy).sqrt();
            let (nx, ny) = (dx / r, dy / r);
            let (fx, fy) = (b.fx[l], b.fy[l]);
            out.push(PairForce {
                i: nl.pi[k] as usize,
                j: nl.pj[k] as usize,
                dx,
                dy,
                touching,
                fx,
                fy,
                f_normal: fx * nx + fy * ny,
                f_tangential: b.tor[l],
                f_cohesion: if C::ON { b.bond[l] * m.cohesion.force(r, rsum, b.range[l]) } else { 0.0 },
            });
        }
        k0 += n;
    }
    out
}

//! Half Verlet neighbour list built from a cell list, with the contact history in flat arrays.
//!
//! Pairs (i, j) have i < j and i mobile, sorted by (i, j). The list holds every pair closer than
//! `cutoff = r_i + r_j + bond range + skin` at build time; it is rebuilt when any disk has moved
//! more than skin/2 since, measured from half the cover's own displacement (so no pair can come
//! into range unseen; see [`NeighborList::needs_rebuild`]). The tangential spring and the
//! cohesion bond live in arrays parallel to the pairs and are carried to the new list by a merge
//! of the two sorted lists: history survives rebuilds and the periodic wrap (the pair keeps its
//! indices; its separation is always the minimum image).

use crate::world::World;

/// A contact's history as it is stored with a packing: (i, j, tangential spring x, y (cm), bonded).
pub type PairHistory = (u32, u32, f64, f64, bool);

/// Pairs and their history.
///
/// Invariant (what lets the pair kernel index the disk arrays unchecked): after a rebuild for a
/// world of n disks, every pair index is below n, and all per-pair arrays have one length. Only
/// [`NeighborList::rebuild`] sets the pairs for use; a restored history must be rebuilt first
/// ([`NeighborList::is_built_for`] is false until then).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NeighborList {
    pub(crate) pi: Vec<u32>,
    pub(crate) pj: Vec<u32>,
    /// Tangential spring (Cundall–Strack elongation vector, cm), paper eqs. 3–4.
    pub(crate) shear_x: Vec<f64>,
    pub(crate) shear_y: Vec<f64>,
    /// Cohesion bond present (PHYSICS.md §2.5).
    pub(crate) bonded: Vec<bool>,
    /// Per pair, computed once per rebuild: sum of radii (d̄) and reduced mass m_i m_j/(m_i + m_j)
    /// (m_i for a frozen partner), so the step does no division for them.
    pub(crate) rsum: Vec<f64>,
    pub(crate) meff: Vec<f64>,
    /// Positions at the last build, for the displacement check; empty until the first build
    /// (and after a restored history), so the list counts as built for no world.
    x_built: Vec<f64>,
    y_built: Vec<f64>,
    /// The cover body's position at the last build (cm; 0 without a cover).
    cover_built: (f64, f64),
    /// Skin (cm) and the extra range beyond contact (bond range, cm).
    skin: f64,
    extra: f64,
    builds: u64,
    // Scratch, kept to avoid allocating on rebuild.
    cell_start: Vec<u32>,
    cell_disks: Vec<u32>,
    cell_fill: Vec<u32>,
    scratch_j: Vec<u32>,
    old_sx: Vec<f64>,
    old_sy: Vec<f64>,
    old_bonded: Vec<bool>,
    new_pi: Vec<u32>,
    new_pj: Vec<u32>,
}

impl NeighborList {
    pub fn new(skin: f64, extra: f64) -> NeighborList {
        NeighborList { skin, extra, ..Default::default() }
    }

    pub fn len(&self) -> usize {
        self.pi.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pi.is_empty()
    }

    /// Skin (cm): the margin beyond the interaction range kept in the list.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// The range beyond contact at which pairs interact (the cohesion bond's range, cm).
    pub fn bond_range(&self) -> f64 {
        self.extra
    }

    /// Rebuilds since the list was made.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// True when the list was last built for a world of `w`'s size: its pair indices are then
    /// valid indices of `w`'s disk arrays (the invariant above).
    #[inline(always)]
    pub fn is_built_for(&self, w: &World) -> bool {
        self.x_built.len() == w.len()
    }

    /// Pair k's disks (i mobile, i < j).
    pub fn pair(&self, k: usize) -> (usize, usize) {
        (self.pi[k] as usize, self.pj[k] as usize)
    }

    /// Pair k's tangential spring (Cundall–Strack elongation, cm; paper eqs. 3–4).
    pub fn spring(&self, k: usize) -> (f64, f64) {
        (self.shear_x[k], self.shear_y[k])
    }

    /// True while pair k holds a cohesion bond (PHYSICS.md §2.5).
    pub fn is_bonded(&self, k: usize) -> bool {
        self.bonded[k]
    }

    /// Cohesion bonds held.
    pub fn bonds(&self) -> usize {
        self.bonded.iter().filter(|&&b| b).count()
    }

    /// Pair k's reduced mass m_i m_j/(m_i + m_j) (g; m_i for a frozen partner).
    pub fn reduced_mass(&self, k: usize) -> f64 {
        self.meff[k]
    }

    /// The pairs that carry history (a stretched spring or a bond), as a packing stores them.
    pub fn history(&self) -> Vec<PairHistory> {
        (0..self.len())
            .filter(|&k| self.shear_x[k] != 0.0 || self.shear_y[k] != 0.0 || self.bonded[k])
            .map(|k| (self.pi[k], self.pj[k], self.shear_x[k], self.shear_y[k], self.bonded[k]))
            .collect()
    }

    /// Replace the list with a stored history. The list is then built for no world: the next
    /// rebuild keeps the history of the pairs it finds in range (and validates their indices).
    pub fn restore_history(&mut self, h: &[PairHistory]) {
        self.pi = h.iter().map(|t| t.0).collect();
        self.pj = h.iter().map(|t| t.1).collect();
        self.shear_x = h.iter().map(|t| t.2).collect();
        self.shear_y = h.iter().map(|t| t.3).collect();
        self.bonded = h.iter().map(|t| t.4).collect();
        self.rsum.clear();
        self.meff.clear();
        self.x_built.clear();
        self.y_built.clear();
    }

    /// True when some disk's displacement since the last build is more than skin/2 away from a
    /// reference displacement u, or a position is not finite (NaN compares false, so it triggers
    /// a rebuild, where it is reported).
    ///
    /// Why any u will do: a pair's separation changes by |d_i − d_j| ≤ |d_i − u| + |d_j − u| ≤ skin,
    /// so no pair farther than its cutoff at the build comes within its interaction range unseen.
    /// u = 0 is the textbook rule (a disk moved skin/2). Here u is half the cover's displacement:
    /// in a shear the grains move between the frozen bottom (0) and the cover (d_c), so all stay
    /// within |d_c|/2 of u until the cover has moved a whole skin, not half of one: at 50 d/s the
    /// list is rebuilt a third less often. Which pairs are listed changes nothing in the forces (a
    /// listed pair apart adds exactly nothing), so the results are the same bytes.
    #[inline(always)]
    pub fn needs_rebuild(&self, w: &World) -> bool {
        if self.x_built.len() != w.len() {
            return true;
        }
        let lim = 0.25 * self.skin * self.skin;
        let n = w.len();
        let (ux, uy) = w.cover.as_ref().map_or((0.0, 0.0), |c| (0.5 * (c.x - self.cover_built.0), 0.5 * (c.y - self.cover_built.1)));
        let (x0, y0) = (&self.x_built[..n], &self.y_built[..n]);
        // Branch-free any(), so the check over all disks vectorises.
        let mut moved = false;
        for ((x, y), (xb, yb)) in w.x[..n].iter().zip(&w.y[..n]).zip(x0.iter().zip(y0)) {
            let dx = w.wrap_dx(x - xb) - ux;
            let dy = y - yb - uy;
            // NaN must compare as "moved too far".
            moved |= !(dx * dx + dy * dy <= lim);
        }
        moved
    }

    /// Rebuild from a cell list, keeping the history of pairs that persist.
    /// Returns the index of a disk with a non-finite position, if any (nothing is built then).
    ///
    /// Panics on a world whose arrays differ in length ([`World::check`]; the engine checks a
    /// world from a file before it gets here).
    pub fn rebuild(&mut self, w: &World) -> Result<(), usize> {
        if let Err(e) = w.check() {
            panic!("{e}");
        }
        if let Some(bad) = (0..w.len()).find(|&i| !(w.x[i].is_finite() && w.y[i].is_finite())) {
            return Err(bad);
        }
        let rmax = w.radius.iter().cloned().fold(0.0, f64::max);
        let cutoff = 2.0 * rmax + self.extra + self.skin;
        self.new_pi.clear();
        self.new_pj.clear();
        let ncx = (w.length / cutoff).floor() as usize;
        if ncx < 3 || w.len() < 64 {
            self.candidates_brute(w);
        } else {
            self.candidates_cells(w, ncx, cutoff);
        }
        self.carry_history();
        // The invariant the pair kernel's unchecked indexing rests on, checked once here rather
        // than every step: the candidates came from `0..w.len()`, so this never fails.
        let max = |v: &[u32]| v.iter().fold(0u32, |a, &b| a.max(b));
        assert!(
            self.pi.len() == self.pj.len() && (self.pi.is_empty() || (max(&self.pi) as usize) < w.len() && (max(&self.pj) as usize) < w.len()),
            "neighbour list: a pair index outside the world"
        );
        self.rsum.clear();
        self.meff.clear();
        for k in 0..self.pi.len() {
            let (i, j) = (self.pi[k] as usize, self.pj[k] as usize);
            self.rsum.push(w.radius[i] + w.radius[j]);
            self.meff.push(1.0 / (w.inv_mass[i] + w.inv_mass[j]));
        }
        self.x_built.clear();
        self.x_built.extend_from_slice(&w.x);
        self.y_built.clear();
        self.y_built.extend_from_slice(&w.y);
        self.cover_built = w.cover.as_ref().map_or((0.0, 0.0), |c| (c.x, c.y));
        self.builds += 1;
        Ok(())
    }

    #[inline(always)]
    fn within(&self, w: &World, i: usize, j: usize) -> bool {
        let dx = w.wrap_dx(w.x[i] - w.x[j]);
        let dy = w.y[i] - w.y[j];
        let c = w.radius[i] + w.radius[j] + self.extra + self.skin;
        dx * dx + dy * dy < c * c
    }

    fn candidates_brute(&mut self, w: &World) {
        for i in 0..w.n_mobile {
            for j in i + 1..w.len() {
                if self.within(w, i, j) {
                    self.new_pi.push(i as u32);
                    self.new_pj.push(j as u32);
                }
            }
        }
    }

    fn candidates_cells(&mut self, w: &World, ncx: usize, cutoff: f64) {
        let ymin = w.y.iter().cloned().fold(f64::INFINITY, f64::min);
        let ymax = w.y.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let cw = w.length / ncx as f64;
        let ncy = (((ymax - ymin) / cutoff).floor() as usize).max(1);
        let ch = ((ymax - ymin) / ncy as f64).max(cutoff);
        // Multiply by the inverse sizes: a disk within rounding of a cell edge may land in the
        // next cell, which the 3×3 stencil covers (cells are at least one cutoff wide).
        let (inv_cw, inv_ch) = (1.0 / cw, 1.0 / ch);
        let cell_of = |i: usize| -> (usize, usize) {
            let cx = ((w.x[i] * inv_cw) as usize).min(ncx - 1);
            let cy = (((w.y[i] - ymin) * inv_ch) as usize).min(ncy - 1);
            (cx, cy)
        };
        // Counting sort of disks into cells.
        let ncell = ncx * ncy;
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        for i in 0..w.len() {
            let (cx, cy) = cell_of(i);
            self.cell_start[cy * ncx + cx + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_disks.clear();
        self.cell_disks.resize(w.len(), 0);
        let mut fill = std::mem::take(&mut self.cell_fill);
        fill.clear();
        fill.extend_from_slice(&self.cell_start[..ncell]);
        for i in 0..w.len() {
            let (cx, cy) = cell_of(i);
            let c = cy * ncx + cx;
            self.cell_disks[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        self.cell_fill = fill;
        let mut js = std::mem::take(&mut self.scratch_j);
        let (start, disks) = (&self.cell_start, &self.cell_disks);
        for i in 0..w.n_mobile {
            let (cx, cy) = cell_of(i);
            // The stencil's cells, as runs of `cell_disks`: a row of three neighbouring cells is one
            // contiguous run unless it wraps around x.
            let mut runs = [(0usize, 0usize); 9];
            let mut nruns = 0;
            for yy in cy.saturating_sub(1)..(cy + 2).min(ncy) {
                let row = yy * ncx;
                if cx >= 1 && cx + 1 < ncx {
                    runs[nruns] = (start[row + cx - 1] as usize, start[row + cx + 2] as usize);
                    nruns += 1;
                } else {
                    for xx in [(cx + ncx - 1) % ncx, cx, (cx + 1) % ncx] {
                        runs[nruns] = (start[row + xx] as usize, start[row + xx + 1] as usize);
                        nruns += 1;
                    }
                }
            }
            // Keep the candidates j > i within the cutoff by branch-free compaction: the test
            // passes for a third of them at random, which a branch would mispredict.
            let total: usize = runs[..nruns].iter().map(|r| r.1 - r.0).sum();
            js.clear();
            js.resize(total, 0);
            let mut kept = 0;
            for &(a, b) in &runs[..nruns] {
                for &j in &disks[a..b] {
                    js[kept] = j;
                    kept += (j as usize > i && self.within(w, i, j as usize)) as usize;
                }
            }
            js.truncate(kept);
            js.sort_unstable();
            for &j in &js {
                self.new_pi.push(i as u32);
                self.new_pj.push(j);
            }
        }
        self.scratch_j = js;
    }

    /// Move history from the old sorted pair list to the new one (merge join).
    fn carry_history(&mut self) {
        let n = self.new_pi.len();
        // The old history moves to scratch; the live arrays are refilled for the new pairs.
        std::mem::swap(&mut self.shear_x, &mut self.old_sx);
        std::mem::swap(&mut self.shear_y, &mut self.old_sy);
        std::mem::swap(&mut self.bonded, &mut self.old_bonded);
        self.shear_x.clear();
        self.shear_x.resize(n, 0.0);
        self.shear_y.clear();
        self.shear_y.resize(n, 0.0);
        self.bonded.clear();
        self.bonded.resize(n, false);
        let mut a = 0;
        for b in 0..n {
            let key = (self.new_pi[b], self.new_pj[b]);
            while a < self.pi.len() && (self.pi[a], self.pj[a]) < key {
                a += 1;
            }
            if a < self.pi.len() && (self.pi[a], self.pj[a]) == key {
                self.shear_x[b] = self.old_sx[a];
                self.shear_y[b] = self.old_sy[a];
                self.bonded[b] = self.old_bonded[a];
            }
        }
        std::mem::swap(&mut self.pi, &mut self.new_pi);
        std::mem::swap(&mut self.pj, &mut self.new_pj);
    }

    /// Every pair closer than the cutoff, by brute force (for tests).
    pub fn brute_force_pairs(&self, w: &World) -> Vec<(u32, u32)> {
        let mut v = Vec::new();
        for i in 0..w.n_mobile {
            for j in i + 1..w.len() {
                if self.within(w, i, j) {
                    v.push((i as u32, j as u32));
                }
            }
        }
        v
    }

    pub fn pairs(&self) -> Vec<(u32, u32)> {
        self.pi.iter().copied().zip(self.pj.iter().copied()).collect()
    }
}

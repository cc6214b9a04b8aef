//! The state: disks in structure-of-arrays form, the cover body, the periodic cell.
//!
//! Disk indices are laid out by kind: mobile `[0, n_mobile)`, cover `[n_mobile, n_mobile +
//! n_cover)`, bottom (frozen) after. A pair is simulated only if its lower index is mobile, which
//! is exactly LAMMPS' exclusion of cover–cover, bottom–bottom and cover–bottom pairs.

use serde::{Deserialize, Serialize};

/// What a disk is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DiskKind {
    /// A grain: translates and rotates.
    Mobile,
    /// Part of the cover (row or blade): moves with the cover body, no rotation.
    Cover,
    /// Frozen bottom disk: infinite mass.
    Bottom,
}

/// One disk as a builder describes it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Disk {
    pub kind: DiskKind,
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    pub omega: f64,
    pub radius: f64,
    /// Mass (g). For cover disks: the mass used in the contact damping (LAMMPS uses the per-disk
    /// mass, M_c / n_cover); the cover's dynamics uses the cover's total mass.
    pub mass: f64,
}

/// The cover: one translating body, free in y, its x driven (PHYSICS.md §2.6–2.7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cover {
    /// Reference position (cm); x is unwrapped (it grows with the drive).
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    /// Total mass M_c (g).
    pub mass: f64,
    /// Where the drive starts: the tether sits at x0 + X(t).
    pub x0: f64,
    /// Offsets of the cover disks from (x, y), in index order.
    pub offsets: Vec<(f64, f64)>,
    /// Grains' force on the cover at the last force evaluation (dyn).
    pub fx_grains: f64,
    pub fy_grains: f64,
    /// Force the drive applies in x at the last force evaluation (dyn).
    pub f_drive: f64,
}

/// All state that evolves.
///
/// Read through its accessors; the engine changes it through named operations. Invariant: every
/// per-disk array has [`World::len`] entries (checked once where a world enters the engine,
/// [`World::check`]), which the pair kernel's unchecked indexing relies on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct World {
    pub(crate) n_mobile: usize,
    pub(crate) n_cover: usize,
    pub(crate) n_bottom: usize,
    /// Periodic length in x (cm); positions are kept in [0, length).
    pub(crate) length: f64,
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) vx: Vec<f64>,
    pub(crate) vy: Vec<f64>,
    pub(crate) omega: Vec<f64>,
    pub(crate) fx: Vec<f64>,
    pub(crate) fy: Vec<f64>,
    pub(crate) torque: Vec<f64>,
    pub(crate) radius: Vec<f64>,
    pub(crate) mass: Vec<f64>,
    /// 1/m; 0 for bottom disks (infinite mass).
    pub(crate) inv_mass: Vec<f64>,
    pub(crate) cover: Option<Cover>,
}

/// Read accessors: positions (cm), velocities (cm/s), angular velocities (rad/s), the forces
/// (dyn) and torques (dyn cm) of the last force evaluation, radii (cm), masses (g), per disk in
/// index order (mobile, cover, bottom).
impl World {
    pub fn n_mobile(&self) -> usize {
        self.n_mobile
    }
    pub fn n_cover(&self) -> usize {
        self.n_cover
    }
    pub fn n_bottom(&self) -> usize {
        self.n_bottom
    }
    /// Periodic length in x (cm).
    pub fn length(&self) -> f64 {
        self.length
    }
    pub fn x(&self) -> &[f64] {
        &self.x
    }
    pub fn y(&self) -> &[f64] {
        &self.y
    }
    pub fn vx(&self) -> &[f64] {
        &self.vx
    }
    pub fn vy(&self) -> &[f64] {
        &self.vy
    }
    pub fn omega(&self) -> &[f64] {
        &self.omega
    }
    pub fn fx(&self) -> &[f64] {
        &self.fx
    }
    pub fn fy(&self) -> &[f64] {
        &self.fy
    }
    pub fn torque(&self) -> &[f64] {
        &self.torque
    }
    pub fn radius(&self) -> &[f64] {
        &self.radius
    }
    pub fn mass(&self) -> &[f64] {
        &self.mass
    }
    /// 1/m (1/g); 0 for bottom disks.
    pub fn inv_mass(&self) -> &[f64] {
        &self.inv_mass
    }
    pub fn cover(&self) -> Option<&Cover> {
        self.cover.as_ref()
    }

    /// Disk i as a builder would describe it.
    pub fn disk(&self, i: usize) -> Disk {
        Disk {
            kind: self.kind(i),
            x: self.x[i],
            y: self.y[i],
            vx: self.vx[i],
            vy: self.vy[i],
            omega: self.omega[i],
            radius: self.radius[i],
            mass: self.mass[i],
        }
    }

    /// True when [`World::check`] passes (a dozen length compares).
    #[inline]
    pub fn is_consistent(&self) -> bool {
        let n = self.x.len();
        [&self.y, &self.vx, &self.vy, &self.omega, &self.fx, &self.fy, &self.torque, &self.radius, &self.mass, &self.inv_mass]
            .iter()
            .all(|v| v.len() == n)
            && self.n_mobile + self.n_cover + self.n_bottom == n
            && self.cover.as_ref().map_or(0, |c| c.offsets.len()) == self.n_cover
    }

    /// The layout a world must have to be stepped (a world read from a file may not): every
    /// per-disk array of one length, the kinds' counts adding up to it, one cover offset per
    /// cover disk. The error says which part is wrong.
    pub fn check(&self) -> Result<(), String> {
        let n = self.x.len();
        let arrays = [
            ("y", self.y.len()),
            ("vx", self.vx.len()),
            ("vy", self.vy.len()),
            ("omega", self.omega.len()),
            ("fx", self.fx.len()),
            ("fy", self.fy.len()),
            ("torque", self.torque.len()),
            ("radius", self.radius.len()),
            ("mass", self.mass.len()),
            ("inv_mass", self.inv_mass.len()),
        ];
        if let Some((name, len)) = arrays.iter().find(|a| a.1 != n) {
            return Err(format!("world: `{name}` has {len} entries, `x` has {n}; every per-disk array must have one per disk"));
        }
        if self.n_mobile + self.n_cover + self.n_bottom != n {
            return Err(format!(
                "world: {} mobile + {} cover + {} bottom disks is not the {n} disks of its arrays",
                self.n_mobile, self.n_cover, self.n_bottom
            ));
        }
        let offsets = self.cover.as_ref().map_or(0, |c| c.offsets.len());
        if offsets != self.n_cover {
            return Err(format!("world: the cover has {offsets} disk offsets for {} cover disks", self.n_cover));
        }
        Ok(())
    }
}

/// What a test or a hand-rolled integrator may do to a grain (a mobile disk: cover disks move
/// with the cover, bottom disks are frozen). A world inside an [`crate::Engine`] is only changed
/// by the engine.
impl World {
    /// Move grain i to (x, y) (cm); x is brought into [0, length).
    pub fn move_grain(&mut self, i: usize, x: f64, y: f64) {
        assert!(i < self.n_mobile, "disk {i} is not a grain");
        self.x[i] = x.rem_euclid(self.length);
        self.y[i] = y;
    }

    /// Set grain i's velocity (cm/s) and angular velocity (rad/s).
    pub fn set_grain_velocity(&mut self, i: usize, vx: f64, vy: f64, omega: f64) {
        assert!(i < self.n_mobile, "disk {i} is not a grain");
        self.vx[i] = vx;
        self.vy[i] = vy;
        self.omega[i] = omega;
    }
}

impl World {
    /// Build a world from disks in any order; they are regrouped by kind (stable within a kind).
    /// The cover body, if any, is placed at the mean of its disks and given `cover_mass`.
    pub fn new(length: f64, disks: &[Disk], cover_mass: f64) -> World {
        let by_kind = |k: DiskKind| disks.iter().filter(move |d| d.kind == k);
        let ordered: Vec<Disk> = by_kind(DiskKind::Mobile)
            .chain(by_kind(DiskKind::Cover))
            .chain(by_kind(DiskKind::Bottom))
            .copied()
            .collect();
        let n_mobile = by_kind(DiskKind::Mobile).count();
        let n_cover = by_kind(DiskKind::Cover).count();
        let n_bottom = by_kind(DiskKind::Bottom).count();
        let n = ordered.len();
        let col = |f: fn(&Disk) -> f64| ordered.iter().map(f).collect::<Vec<f64>>();
        let mut w = World {
            n_mobile,
            n_cover,
            n_bottom,
            length,
            x: ordered.iter().map(|d| d.x.rem_euclid(length)).collect(),
            y: col(|d| d.y),
            vx: col(|d| d.vx),
            vy: col(|d| d.vy),
            omega: col(|d| if d.kind == DiskKind::Mobile { d.omega } else { 0.0 }),
            fx: vec![0.0; n],
            fy: vec![0.0; n],
            torque: vec![0.0; n],
            radius: col(|d| d.radius),
            mass: col(|d| d.mass),
            inv_mass: ordered
                .iter()
                .map(|d| if d.kind == DiskKind::Bottom { 0.0 } else { 1.0 / d.mass })
                .collect(),
            cover: None,
        };
        if n_cover > 0 {
            let cov: Vec<&Disk> = by_kind(DiskKind::Cover).collect();
            // Cover x may straddle the wrap: measure offsets from the first disk, unwrapped.
            let x_ref = cov[0].x;
            let unwrap = |x: f64| {
                let mut dx = x - x_ref;
                dx -= length * (dx / length).round();
                x_ref + dx
            };
            let cx = cov.iter().map(|d| unwrap(d.x)).sum::<f64>() / n_cover as f64;
            let cy = cov.iter().map(|d| d.y).sum::<f64>() / n_cover as f64;
            w.cover = Some(Cover {
                x: cx,
                y: cy,
                vx: cov[0].vx,
                vy: cov[0].vy,
                mass: cover_mass,
                x0: cx,
                offsets: cov.iter().map(|d| (unwrap(d.x) - cx, d.y - cy)).collect(),
                fx_grains: 0.0,
                fy_grains: 0.0,
                f_drive: 0.0,
            });
            w.place_cover_disks();
        }
        w
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    pub fn kind(&self, i: usize) -> DiskKind {
        if i < self.n_mobile {
            DiskKind::Mobile
        } else if i < self.n_mobile + self.n_cover {
            DiskKind::Cover
        } else {
            DiskKind::Bottom
        }
    }

    /// Index range of the cover disks.
    pub fn cover_range(&self) -> std::ops::Range<usize> {
        self.n_mobile..self.n_mobile + self.n_cover
    }

    /// 1/I per disk with I = m r²/2 (paper eq. 5; a disk), g⁻¹ cm⁻²; 0 for bottom disks.
    pub fn inverse_inertia(&self) -> Vec<f64> {
        (0..self.len()).map(|i| 2.0 * self.inv_mass[i] / (self.radius[i] * self.radius[i])).collect()
    }

    /// Put the cover disks where the cover body is, with its velocity.
    #[inline]
    pub(crate) fn place_cover_disks(&mut self) {
        let Some(c) = &self.cover else { return };
        let len = self.length;
        // The body's x is unwrapped: bring it into [0, L) once, then each disk needs one compare.
        let base = c.x.rem_euclid(len);
        for (k, &(ox, oy)) in c.offsets.iter().enumerate() {
            let i = self.n_mobile + k;
            let mut x = base + ox;
            if x >= len {
                x -= len;
            } else if x < 0.0 {
                x += len;
            }
            self.x[i] = x;
            self.y[i] = c.y + oy;
            self.vx[i] = c.vx;
            self.vy[i] = c.vy;
        }
    }

    /// Minimum-image x separation.
    #[inline(always)]
    pub fn wrap_dx(&self, dx: f64) -> f64 {
        wrap(dx, self.length)
    }

    /// Total linear momentum of the mobile disks and the cover (g cm/s).
    pub fn momentum(&self) -> (f64, f64) {
        let mut p = (0.0, 0.0);
        for i in 0..self.n_mobile {
            p.0 += self.mass[i] * self.vx[i];
            p.1 += self.mass[i] * self.vy[i];
        }
        if let Some(c) = &self.cover {
            p.0 += c.mass * c.vx;
            p.1 += c.mass * c.vy;
        }
        p
    }

    /// Kinetic energy, translational + rotational (erg), of mobile disks and cover.
    pub fn kinetic_energy(&self) -> f64 {
        let mut e = 0.0;
        for i in 0..self.n_mobile {
            let m = self.mass[i];
            let r = self.radius[i];
            e += 0.5 * m * (self.vx[i] * self.vx[i] + self.vy[i] * self.vy[i]);
            e += 0.5 * (0.5 * m * r * r) * self.omega[i] * self.omega[i];
        }
        if let Some(c) = &self.cover {
            e += 0.5 * c.mass * (c.vx * c.vx + c.vy * c.vy);
        }
        e
    }

    /// Every touching simulated pair (lower index mobile), by brute force (diagnostics and
    /// pictures, not the step): (i, j, x_j − x_i minimum image, y_j − y_i, overlap in cm).
    pub fn touching_pairs(&self) -> Vec<(usize, usize, f64, f64, f64)> {
        let mut out = Vec::new();
        for i in 0..self.n_mobile {
            for j in i + 1..self.len() {
                let dx = self.wrap_dx(self.x[j] - self.x[i]);
                let dy = self.y[j] - self.y[i];
                let rsum = self.radius[i] + self.radius[j];
                let r = (dx * dx + dy * dy).sqrt();
                if r < rsum {
                    out.push((i, j, dx, dy, rsum - r));
                }
            }
        }
        out
    }

    /// Largest and mean overlap over touching pairs, in units of the pair's mean diameter.
    pub fn overlap_stats(&self) -> (f64, f64) {
        let o: Vec<f64> = self.touching_pairs().iter().map(|&(i, j, _, _, d)| d / (self.radius[i] + self.radius[j])).collect();
        let max = o.iter().cloned().fold(0.0, f64::max);
        (max, if o.is_empty() { 0.0 } else { o.iter().sum::<f64>() / o.len() as f64 })
    }

    /// Highest top edge of the mobile disks (cm).
    pub fn top_of_grains(&self) -> f64 {
        (0..self.n_mobile).map(|i| self.y[i] + self.radius[i]).fold(f64::NEG_INFINITY, f64::max)
    }
}

#[inline(always)]
pub fn wrap(dx: f64, length: f64) -> f64 {
    let half = 0.5 * length;
    // Selects, not branches, so the pair kernel's gather can vectorise.
    let minus = if dx > half { length } else { 0.0 };
    let plus = if dx < -half { length } else { 0.0 };
    dx - minus + plus
}

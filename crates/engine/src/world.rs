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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct World {
    pub n_mobile: usize,
    pub n_cover: usize,
    pub n_bottom: usize,
    /// Periodic length in x (cm); positions are kept in [0, length).
    pub length: f64,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    pub omega: Vec<f64>,
    pub fx: Vec<f64>,
    pub fy: Vec<f64>,
    pub torque: Vec<f64>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    /// 1/m; 0 for bottom disks (infinite mass).
    pub inv_mass: Vec<f64>,
    pub cover: Option<Cover>,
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
    pub fn place_cover_disks(&mut self) {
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

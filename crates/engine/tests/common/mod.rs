//! Small scenes shared by the engine's physics tests and hard cases.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use slipmap_engine::law::{ConstantVelocity, Hooke, Model, Profile};
use slipmap_engine::{Disk, DiskKind, Scene};

pub const D: f64 = 0.02;
pub const R: f64 = 0.01;
pub const M: f64 = 2.76e-3;

pub fn anchor_hooke() -> Hooke {
    Hooke { kn: 585.6, kt: 167.31428571428572, gamma_n: 146.97132894451332, gamma_t: 73.48566447225666 }
}

pub fn disk(kind: DiskKind, x: f64, y: f64, vx: f64, vy: f64) -> Disk {
    Disk { kind, x, y, vx, vy, omega: 0.0, radius: R, mass: M }
}

pub fn still() -> ConstantVelocity {
    ConstantVelocity { profile: Profile { v: 0.0, ramp: 0.0 } }
}

pub fn model<L, F, C, R2, G, Dr>(law: L, friction: F, cohesion: C, rotation: R2, gravity: G, drive: Dr) -> Model<L, F, C, R2, G, Dr> {
    Model { law, friction, cohesion, rotation, gravity, drive }
}

pub fn gas(n: usize, seed: u64, speed: f64) -> (Vec<Disk>, f64) {
    let per_row = 20;
    let len = per_row as f64 * D * 1.6;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut disks = Vec::new();
    let rows = n.div_ceil(per_row);
    for k in 0..n {
        let (c, r) = (k % per_row, k / per_row);
        disks.push(disk(
            DiskKind::Mobile,
            (c as f64 + 0.5) * len / per_row as f64,
            (r as f64 + 1.2) * 1.3 * D,
            speed * rng.gen_range(-1.0..1.0),
            speed * rng.gen_range(-1.0..1.0),
        ));
    }
    let top = (rows as f64 + 1.2) * 1.3 * D;
    for c in 0..(len / D) as usize {
        disks.push(disk(DiskKind::Bottom, (c as f64 + 0.5) * D, 0.0, 0.0, 0.0));
        disks.push(disk(DiskKind::Bottom, (c as f64 + 0.5) * D, top, 0.0, 0.0));
    }
    (disks, len)
}

/// A compressed triangular crystal between frozen rows, periodic in x: every contact stays
/// closed, so the dynamics is smooth and Verlet's shadow energy is conserved.
pub fn vibrating_crystal(seed: u64, speed: f64) -> (Vec<Disk>, f64) {
    let a = 0.99 * D; // 1 % compression
    let per_row = 20;
    let rows = 10;
    let len = per_row as f64 * a;
    let h = a * 3f64.sqrt() / 2.0;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut disks = Vec::new();
    for r in 0..rows + 2 {
        let kind = if r == 0 || r == rows + 1 { DiskKind::Bottom } else { DiskKind::Mobile };
        for c in 0..per_row {
            let x = (c as f64 + 0.5 * (r % 2) as f64) * a;
            let (vx, vy) = if kind == DiskKind::Mobile {
                (speed * rng.gen_range(-1.0..1.0), speed * rng.gen_range(-1.0..1.0))
            } else {
                (0.0, 0.0)
            };
            disks.push(disk(kind, x, r as f64 * h, vx, vy));
        }
    }
    (disks, len)
}


/// A small, quick cell of the `paper` preset: 60 grains in rows of 10, short preparation and run,
/// with `key=value` overrides.
pub fn small<S: AsRef<str>>(sets: &[S]) -> Scene {
    let text = r#"
preset = "paper"
[cell]
mobile_disks = 60
disks_per_row = 10
[packing]
settle_s = 0.4
relax_s = 0.1
cover_settle_s = 0.2
[run]
duration_s = 0.3
"#;
    let sets: Vec<String> = sets.iter().map(|s| s.as_ref().to_string()).collect();
    Scene::from_toml_str(text, "small.toml").unwrap().with_overrides(&sets).unwrap()
}

//! What a person looks at: extended-XYZ trajectory frames (OVITO opens them) and a PNG of the
//! cell with its force chains.

use std::io::Write;


use slipmap_engine::{DiskKind, Engine, World};

/// Top of the frames' box (cm): 0.5 mm above the highest centre, room for the cover's motion.
fn box_top(w: &World) -> f64 {
    w.y().iter().cloned().fold(0.0, f64::max) + 0.05
}

/// Append one extended-XYZ frame: species (M mobile, C cover, B bottom), position (cm), velocity
/// (cm/s), radius (cm), angular velocity (rad/s), force (dyn: the contact forces at the frame's
/// positions, plus gravity on mobile disks; the drive acts on the cover as a whole, not per disk),
/// torque (dyn cm), the number of disks it touches and its id (index + 1, the `id1`/`id2` of
/// contacts.dump); the cell is periodic in x only. OVITO reads the columns by these names.
pub fn write_xyz_frame<W: Write>(out: &mut W, e: &Engine) -> std::io::Result<()> {
    let w = e.world();
    let ymax = box_top(w);
    let mut touching = vec![0u32; w.len()];
    for (i, j, ..) in w.touching_pairs() {
        touching[i] += 1;
        touching[j] += 1;
    }
    writeln!(out, "{}", w.len())?;
    writeln!(
        out,
        "Lattice=\"{} 0 0 0 {} 0 0 0 0.02\" Origin=\"0 -0.02 -0.01\" \
         Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:omega:R:1:force:R:3:torque:R:1:contacts:I:1:id:I:1 Time={} Step={} pbc=\"T F F\"",
        w.length(), ymax + 0.02, e.time(), e.step_number()
    )?;
    for i in 0..w.len() {
        let s = match w.kind(i) {
            DiskKind::Mobile => "M",
            DiskKind::Cover => "C",
            DiskKind::Bottom => "B",
        };
        writeln!(
            out,
            "{s} {} {} 0 {} {} 0 {} {} {} {} 0 {} {} {}",
            w.x()[i],
            w.y()[i],
            w.vx()[i],
            w.vy()[i],
            w.radius()[i],
            w.omega()[i],
            w.fx()[i],
            w.fy()[i],
            w.torque()[i],
            touching[i],
            i + 1
        )?;
    }
    Ok(())
}

/// Columns of a contacts.dump frame, after `ITEM: ENTRIES`.
pub const CONTACT_COLUMNS: &str = "id1 id2 touching f_normal f_tangential f_cohesion fx fy bx by";

/// Append one frame of the contact dump in the LAMMPS "dump local" text format (OVITO's Load
/// trajectory modifier reads it as bonds with properties; a script splits on spaces): the frame's
/// step, the number of pairs, the box (periodic in x), then one line per interacting pair from the
/// engine ([`slipmap_engine::Frame::contact_forces`]): ids (index + 1, as frames.xyz's `id`),
/// touching (1, or 0 for a cohesion bond stretched past contact), normal force (dyn, repulsive > 0),
/// tangential force along t = (−n_y, n_x) (dyn), the cohesion bond's pull (dyn, in f_normal), the
/// force on id1 by id2 (dyn; id2 feels its
/// opposite) and the branch vector from id2's centre to id1's (cm, the minimum image).
pub fn write_contact_frame<W: Write>(out: &mut W, e: &Engine, pairs: &[slipmap_engine::PairForce]) -> std::io::Result<()> {
    let w = e.world();
    let ymax = box_top(w);
    writeln!(out, "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ENTRIES\n{}", e.step_number(), pairs.len())?;
    writeln!(out, "ITEM: BOX BOUNDS pp ff pp\n0 {}\n-0.02 {}\n-0.01 0.01", w.length(), ymax)?;
    writeln!(out, "ITEM: ENTRIES {CONTACT_COLUMNS}")?;
    for p in pairs {
        writeln!(
            out,
            "{} {} {} {} {} {} {} {} {} {}",
            p.i + 1,
            p.j + 1,
            p.touching as u8,
            p.f_normal,
            p.f_tangential,
            p.f_cohesion,
            p.fx,
            p.fy,
            p.dx,
            p.dy
        )?;
    }
    Ok(())
}

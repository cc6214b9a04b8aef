//! `slipmap export-lammps`: the LAMMPS input of a scene (no blades, no cohesion).

use std::fs;
use std::path::PathBuf;

use anyhow::{anyhow, Context};
use clap::Args;
use slipmap_engine::scene::{LawKind, Protocol};
use slipmap_engine::{
    Stiffness, ENGINE_VERSION,
};

use crate::scene_args::SceneArgs;
use crate::{input_error, Failure};

#[derive(Args, Debug)]
pub struct ExportArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Where to write the LAMMPS input.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// The LAMMPS twin, kept in the repository; `export-lammps` sets its variables from a scene.
const SHEARCELL_IN: &str = include_str!("../../../../scripts/lammps/shearcell.in");

pub fn export_lammps(a: ExportArgs) -> Result<(), Failure> {
    let s = a.scene.scene()?;
    let bad = |what: &str| {
        input_error(anyhow!(
            "export-lammps: {what} has no counterpart in the LAMMPS twin; `--preset anchor` is the twin's cell \
             number for number (hooke law, no blades, no cohesion; add --kc, --rate, --duration)"
        ))
    };
    if s.cover.blades {
        return Err(bad("cover.blades = true"));
    }
    if s.cohesion.enabled {
        return Err(bad("cohesion.enabled = true"));
    }
    if s.contact.law != LawKind::Hooke {
        return Err(bad("contact.law = \"paper\" (its stiffness varies with distance; use law = \"hooke\")"));
    }
    let pf = slipmap_engine::preflight(&s, a.scene.steps);
    let d = s.cell.diameter_cm;
    let h = &s.contact.hooke;
    // The twin derives k_n from Y and gamma_n from a restitution; give it ours exactly.
    let meff = 0.5 * s.cell.disk_mass_g;
    let w0 = (h.kn_g_s2 / meff).sqrt();
    let zeta = h.gamma_n_per_s / (2.0 * w0);
    let e = (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
    let kc = match s.drive.kc_g_s2 {
        Stiffness::Infinite => 0.0,
        Stiffness::Finite(k) => k,
    };
    let vars: Vec<(&str, String)> = vec![
        ("Kc", format!("{kc}")),
        ("Vd", format!("{}", s.drive.rate_d_s)),
        ("tshear", format!("{}", s.run.duration_s)),
        ("dtfrac", format!("{}", s.numerics.dt_fraction)),
        ("gred", format!("{}", s.cell.gravity_cm_s2)),
        ("stiff", format!("{}", h.kn_g_s2 / (14640.0 * 2.0 * d))),
        ("mu", format!("{}", s.contact.friction)),
        ("muprep", format!("{}", if s.packing.protocol == Protocol::Dense { 0.0 } else { s.contact.friction })),
        ("e", format!("{e}")),
        ("skin", format!("{}", s.numerics.skin_d)),
        ("nave", format!("{}", pf.sample_every)),
        ("seed", format!("{}", s.packing.seed)),
        ("tsettle", format!("{}", s.packing.settle_s)),
        ("tcover", format!("{}", s.packing.cover_settle_s)),
        ("trelax", format!("{}", s.packing.relax_s)),
        ("visc", format!("{}", s.packing.viscous_g_s)),
    ];
    if s.cell.disks_per_row != 40 || s.cell.mobile_disks != 720 || s.drive.ramp_s > 0.0 {
        return Err(bad("a cell other than 720 disks in rows of 40, or a ramped start,"));
    }
    let mut out = format!(
        "# Written by `slipmap export-lammps` ({ENGINE_VERSION}) from a slipmap scene.\n\
         # Run: OMP_NUM_THREADS=1 lmp -in {} -log log.lammps\n\
         # Note: the LAMMPS twin uses k_t/k_n = 2/7 and gamma_t = gamma_n/2; this scene has k_t = {} g/s^2, gamma_t = {} 1/s.\n",
        a.out.display(),
        h.kt_g_s2,
        h.gamma_t_per_s
    );
    for line in SHEARCELL_IN.lines() {
        let set = vars.iter().find(|(name, _)| {
            line.strip_prefix("variable ").map(|r| r.split_whitespace().next() == Some(name)).unwrap_or(false)
                && line.contains(" index ")
        });
        match set {
            Some((name, v)) => out.push_str(&format!("variable {name:<7} index {v}\n")),
            None => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    fs::write(&a.out, out).with_context(|| format!("cannot write {}", a.out.display()))?;
    eprintln!("wrote {}", a.out.display());
    Ok(())
}


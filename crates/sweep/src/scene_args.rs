//! The scene flags shared by `run`, `preflight` and `export-lammps`: what the user typed, turned
//! into a validated scene (the flags are `--set` overrides, checked like scene-file keys).

use std::path::PathBuf;

use clap::Args;
use slipmap_engine::{Scene, Stiffness};

use crate::{input_error, Failure};

#[derive(Args, Debug, Clone)]
pub struct SceneArgs {
    /// Built-in preset: paper, paper-literal, anchor (default: paper).
    #[arg(long, conflicts_with = "scene")]
    pub preset: Option<String>,
    /// Scene file (TOML); may start with `preset = "NAME"` and override any key.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Cover spring K_c in g/s² (any positive number, e.g. 1e-3, 10, 1e9) or `inf` (constant velocity).
    #[arg(long, value_name = "K|inf")]
    pub kc: Option<String>,
    /// Drive rate V/d in disk diameters per second.
    #[arg(long, value_name = "D_PER_S", allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// Smooth start: V rises from 0 over S seconds.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub ramp: Option<f64>,
    /// Simulated shear time in s (the preparation is not counted).
    #[arg(long, value_name = "S", conflicts_with = "steps", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Shear steps; 0 prepares the packing and stops.
    #[arg(long, value_name = "N")]
    pub steps: Option<u64>,
    /// Packing protocol: dense (settle frictionless, then μ on) or loose (settle with μ).
    #[arg(long, value_name = "dense|loose")]
    pub packing: Option<String>,
    /// Hang blades under the cover.
    #[arg(long)]
    pub blades: bool,
    /// Switch the paper's cohesion on.
    #[arg(long)]
    pub cohesion: bool,
    /// Seed of the packing (integer).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Steps per signal row (default: 50, fewer to keep ≥ 10 rows per d/V).
    #[arg(long, value_name = "N")]
    pub sample_every: Option<u64>,
    /// Override any scene key: --set contact.friction=0.3 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

impl SceneArgs {
    /// Parse and validate the scene these flags describe.
    pub fn scene(&self) -> Result<Scene, Failure> {
        let base = match (&self.scene, &self.preset) {
            (Some(path), _) => Scene::from_file(path).map_err(input_error)?,
            (None, Some(name)) => Scene::preset(name).map_err(input_error)?,
            (None, None) => Scene::preset("paper").map_err(input_error)?,
        };
        let mut sets = Vec::new();
        if let Some(kc) = &self.kc {
            let k: Stiffness = kc.parse().map_err(|e: String| {
                input_error(anyhow::anyhow!("--kc {kc}: {e}; expected a number > 0 (g/s²) or `inf`"))
            })?;
            sets.push(match k {
                Stiffness::Infinite => "drive.kc_g_s2=\"inf\"".to_string(),
                Stiffness::Finite(v) => format!("drive.kc_g_s2={v:e}"),
            });
        }
        if let Some(r) = self.rate {
            sets.push(format!("drive.rate_d_s={}", toml_float(r)));
        }
        if let Some(r) = self.ramp {
            sets.push(format!("drive.ramp_s={}", toml_float(r)));
        }
        if let Some(d) = self.duration {
            sets.push(format!("run.duration_s={}", toml_float(d)));
        }
        if let Some(p) = &self.packing {
            sets.push(format!("packing.protocol=\"{p}\""));
        }
        if self.blades {
            sets.push("cover.blades=true".into());
        }
        if self.cohesion {
            sets.push("cohesion.enabled=true".into());
        }
        if let Some(s) = self.seed {
            sets.push(format!("packing.seed={s}"));
        }
        if let Some(n) = self.sample_every {
            sets.push(format!("numerics.sample_every_steps={n}"));
        }
        sets.extend(self.sets.iter().cloned());
        base.with_overrides(&sets).map_err(input_error)
    }
}

/// A float as TOML accepts it (TOML needs `nan`/`inf` spelled so, and a dot or exponent).
fn toml_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{v:e}")
    }
}

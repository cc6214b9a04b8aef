//! The scene flags shared by `run`, `preflight` and `export-lammps`: what the user typed, turned
//! into a validated scene (the flags are `--set` overrides, checked like scene-file keys).

use std::path::PathBuf;

use clap::Args;
use slipmap_engine::{Scene, SceneError, Stiffness};

use crate::{input_error, Failure};

// Defaults in the help are the `paper` preset's (crates/engine/presets/paper.toml); with another
// preset or a scene file, that one's values apply (`slipmap preset NAME` prints them).
#[derive(Args, Debug, Clone)]
pub struct SceneArgs {
    /// Built-in preset: paper, paper-literal, anchor, paper-bond (`slipmap preset NAME` prints one)
    /// [default: paper].
    #[arg(long, conflicts_with = "scene")]
    pub preset: Option<String>,
    /// Scene file (TOML); may start with `preset = "NAME"` and override any key.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Cover spring K_c in g/s² (any positive number, e.g. 1e-3, 10, 1e9) or `inf` (constant
    /// velocity) [default: the preset's; paper: 10].
    #[arg(long, value_name = "K|inf")]
    pub kc: Option<String>,
    /// Drive rate V/d in disk diameters per second, >= 0; 0 holds the spring's far end still (a
    /// relaxation run; sweeps need > 0) [default: the preset's; paper: 2].
    #[arg(long, value_name = "D_PER_S", allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// Smooth start: V rises from 0 over S seconds [default: the preset's; paper: 0, impulsive].
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub ramp: Option<f64>,
    /// Simulated shear time in s; the preparation is not counted [default: the preset's; paper: 20].
    #[arg(long, value_name = "S", conflicts_with = "steps", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Shear steps instead of --duration; 0 prepares the packing and stops.
    #[arg(long, value_name = "N")]
    pub steps: Option<u64>,
    /// Packing protocol: dense (settle frictionless, then μ on) or loose (settle with μ)
    /// [default: the preset's; paper: dense].
    #[arg(long, value_name = "dense|loose")]
    pub packing: Option<String>,
    /// Hang blades under the cover [default: the preset's; paper: no blades].
    #[arg(long)]
    pub blades: bool,
    /// Switch the paper's cohesion on [default: the preset's; paper: off].
    #[arg(long)]
    pub cohesion: bool,
    /// Seed of the packing (integer) [default: the preset's; paper: 12345].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Steps per signal row [default: auto, 50 or fewer to keep >= 10 rows per d/V].
    #[arg(long, value_name = "N")]
    pub sample_every: Option<u64>,
    /// Override any scene key: --set contact.friction=0.3 (repeatable; keys, units and defaults:
    /// `slipmap preset paper`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

impl SceneArgs {
    /// Parse and validate the scene these flags describe. Each flag is applied (and validated) on
    /// its own, so an error names the flag the user typed (`--rate -2`), not `--set`.
    pub fn scene(&self) -> Result<Scene, Failure> {
        let mut scene = match (&self.scene, &self.preset) {
            (Some(path), _) => Scene::from_file(path).map_err(input_error)?,
            (None, Some(name)) => Scene::preset(name).map_err(input_error)?,
            (None, None) => Scene::preset("paper").map_err(input_error)?,
        };
        let mut flags: Vec<(String, String)> = Vec::new();
        if let Some(kc) = &self.kc {
            let k = parse_kc(kc)?;
            let set = match k {
                Stiffness::Infinite => "drive.kc_g_s2=\"inf\"".to_string(),
                Stiffness::Finite(v) => format!("drive.kc_g_s2={v:e}"),
            };
            flags.push((format!("--kc {kc}"), set));
        }
        let mut num = |flag: &str, v: Option<f64>, key: &str| {
            if let Some(v) = v {
                flags.push((format!("{flag} {v}"), format!("{key}={}", toml_float(v))));
            }
        };
        num("--rate", self.rate, "drive.rate_d_s");
        num("--ramp", self.ramp, "drive.ramp_s");
        num("--duration", self.duration, "run.duration_s");
        if let Some(p) = &self.packing {
            flags.push((format!("--packing {p}"), format!("packing.protocol=\"{p}\"")));
        }
        if self.blades {
            flags.push(("--blades".into(), "cover.blades=true".into()));
        }
        if self.cohesion {
            flags.push(("--cohesion".into(), "cohesion.enabled=true".into()));
        }
        if let Some(s) = self.seed {
            flags.push((format!("--seed {s}"), format!("packing.seed={s}")));
        }
        if let Some(n) = self.sample_every {
            flags.push((format!("--sample-every {n}"), format!("numerics.sample_every_steps={n}")));
        }
        for (flag, set) in flags {
            scene = scene.with_overrides(&[set]).map_err(|e| input_error(relabel(e, &flag)))?;
        }
        scene.with_overrides(&self.sets).map_err(input_error)
    }
}

/// A `--kc` value (g/s², or `inf`), for `run` and the sweeps alike.
pub fn parse_kc(kc: &str) -> Result<Stiffness, Failure> {
    kc.parse().map_err(|e: String| input_error(anyhow::anyhow!("--kc {kc}: {e}; expected a number > 0 (g/s²) or `inf`")))
}

/// A scene error caused by one flag, told as that flag's.
fn relabel(e: SceneError, flag: &str) -> SceneError {
    let flag = flag.to_string();
    match e {
        SceneError::Invalid { field, value, accepted, .. } => SceneError::Invalid { file: flag, field, value, accepted },
        SceneError::Type { reason, .. } => SceneError::Type { file: flag, reason },
        SceneError::UnknownField { field, accepted, .. } => SceneError::UnknownField { file: flag, field, accepted },
        SceneError::Syntax { reason, .. } => SceneError::Syntax { file: flag, reason },
        SceneError::Read { reason, .. } => SceneError::Read { file: flag, reason },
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

//! Scenes: what a user writes (TOML), read over a built-in preset, then validated.
//!
//! A scene file is a TOML document. Its optional first key `preset = "NAME"` names the built-in
//! preset it starts from (`paper` when absent); every other key overrides one key of that preset.
//! The full list of keys, each with its unit and default, is `presets/paper.toml`.
//! Unknown keys, wrong types and out-of-range values are errors naming the file, the field, the
//! value and what is accepted.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

use crate::error::SceneError;

/// Built-in presets: name, TOML text. `paper` is complete; the others overlay it.
pub const PRESETS: &[(&str, &str)] = &[
    ("paper", include_str!("../presets/paper.toml")),
    ("paper-literal", include_str!("../presets/paper-literal.toml")),
    ("anchor", include_str!("../presets/anchor.toml")),
    ("paper-bond", include_str!("../presets/paper-bond.toml")),
];

/// A fully resolved scene: every field present, every unit CGS.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub cell: CellSpec,
    pub cover: CoverSpec,
    pub contact: ContactSpec,
    pub cohesion: CohesionSpec,
    pub drive: DriveSpec,
    pub packing: PackingSpec,
    pub numerics: NumericsSpec,
    pub run: RunSpec,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellSpec {
    /// Mobile disks (count).
    pub mobile_disks: usize,
    /// Disks per row; the cell length is `disks_per_row * diameter_cm` (periodic in x).
    pub disks_per_row: usize,
    /// Disk diameter d (cm).
    pub diameter_cm: f64,
    /// Mass of one mobile disk (g).
    pub disk_mass_g: f64,
    /// Gravity g (cm/s²), pointing down (−y).
    pub gravity_cm_s2: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoverSpec {
    /// Mass of the whole cover, blades included (g).
    pub mass_g: f64,
    /// Hang blade columns under the cover.
    pub blades: bool,
    /// Number of blade columns.
    pub blade_count: usize,
    /// Disks per blade column (the blade height in d).
    pub blade_disks: usize,
    /// Spacing between blade columns (d).
    pub blade_spacing_d: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LawKind {
    /// Paper eq. 1–2: k_n = Y r_eff, damping γ m_eff / r_eff.
    Paper,
    /// LAMMPS `gran/hooke/history`: constant k_n, k_t, damping m_eff γ v.
    Hooke,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    pub law: LawKind,
    /// Coulomb friction coefficient μ (dimensionless); 0 switches the tangential spring off.
    pub friction: f64,
    /// Mobile disks rotate (I = m r²/2).
    pub rotation: bool,
    /// LAMMPS `limit_damping`: a separating contact whose dashpot outweighs its spring carries
    /// no normal force instead of pulling (the bond of `cohesion` still pulls).
    pub limit_damping: bool,
    pub paper: PaperLawSpec,
    pub hooke: HookeLawSpec,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperLawSpec {
    /// Young modulus Y (g cm⁻¹ s⁻²).
    pub young_g_cm_s2: f64,
    /// Dissipation coefficient γ (cm/s).
    pub gamma_cm_s: f64,
    /// k_t / k_n at touching contact (dimensionless).
    pub kt_over_kn: f64,
    /// Tangential damping over normal damping (dimensionless).
    pub gamma_t_over_gamma_n: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HookeLawSpec {
    /// Normal stiffness k_n (g/s²).
    pub kn_g_s2: f64,
    /// Tangential stiffness k_t (g/s²).
    pub kt_g_s2: f64,
    /// Normal damping γ_n (1/s); force m_eff γ_n v_n.
    pub gamma_n_per_s: f64,
    /// Tangential damping γ_t (1/s); force m_eff γ_t v_t.
    pub gamma_t_per_s: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CohesionSpec {
    pub enabled: bool,
    /// Cohesion constant K (g cm⁻¹ s⁻²).
    pub k_g_cm_s2: f64,
    /// Bond range as a fraction of the smaller diameter (dimensionless).
    pub range_fraction: f64,
}

/// Cover spring stiffness: a positive number (g/s²) or infinite (constant velocity).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stiffness {
    Finite(f64),
    Infinite,
}

impl Stiffness {
    pub fn is_infinite(self) -> bool {
        matches!(self, Stiffness::Infinite)
    }
}

impl fmt::Display for Stiffness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Stiffness::Finite(k) => write!(f, "{k}"),
            Stiffness::Infinite => write!(f, "inf"),
        }
    }
}

impl std::str::FromStr for Stiffness {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("inf") || t.eq_ignore_ascii_case("infinity") || t == "∞" {
            return Ok(Stiffness::Infinite);
        }
        let k: f64 = t.parse().map_err(|_| format!("`{s}` is neither a number nor `inf`"))?;
        if k.is_infinite() && k > 0.0 {
            return Ok(Stiffness::Infinite);
        }
        Ok(Stiffness::Finite(k))
    }
}

impl Serialize for Stiffness {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Stiffness::Finite(k) => s.serialize_f64(*k),
            Stiffness::Infinite => s.serialize_str("inf"),
        }
    }
}

impl<'de> Deserialize<'de> for Stiffness {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Stiffness;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a positive number (g/s²) or the string \"inf\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Stiffness, E> {
                Ok(if v.is_infinite() && v > 0.0 { Stiffness::Infinite } else { Stiffness::Finite(v) })
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Stiffness, E> {
                Ok(Stiffness::Finite(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Stiffness, E> {
                Ok(Stiffness::Finite(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Stiffness, E> {
                v.parse().map_err(E::custom)
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveSpec {
    /// Cover spring K_c (g/s²) or "inf".
    pub kc_g_s2: Stiffness,
    /// Drive rate V/d (d/s).
    pub rate_d_s: f64,
    /// Smooth start: V rises from 0 over this time (s); 0 = impulsive.
    pub ramp_s: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Protocol {
    /// Settle frictionless, then switch μ on: near-hexagonal, stationary under shear.
    Dense,
    /// Settle with friction: looser, compacts under shear.
    Loose,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PackingSpec {
    pub protocol: Protocol,
    pub seed: u64,
    pub settle_s: f64,
    pub relax_s: f64,
    pub cover_settle_s: f64,
    pub viscous_g_s: f64,
    pub jitter_d: f64,
    pub initial_speed_cm_s: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NumericsSpec {
    /// dt = t_c / dt_fraction.
    pub dt_fraction: f64,
    /// dt ≤ 2π√(M_c/K_c) / spring_steps_per_period.
    pub spring_steps_per_period: f64,
    /// Verlet skin (d).
    pub skin_d: f64,
    /// Steps per signal row; 0 = auto.
    pub sample_every_steps: u64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Simulated shearing time (s).
    pub duration_s: f64,
}

/// Where a scene came from, for error messages.
#[derive(Clone, Debug)]
pub struct Origin(pub String);

impl Scene {
    /// The built-in preset `name`, resolved.
    pub fn preset(name: &str) -> Result<Scene, SceneError> {
        let value = preset_value(name, &Origin(format!("preset `{name}`")))?;
        from_value(value, &Origin(format!("preset `{name}`")))
    }

    /// Read a scene file (TOML) over its preset.
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::Read {
            file: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Scene::from_toml_str(&text, &path.display().to_string())
    }

    /// Parse scene text (TOML) over its preset; `origin` names it in errors.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scene, SceneError> {
        let origin = Origin(origin.to_string());
        let user: toml::Table = text.parse().map_err(|e: toml::de::Error| SceneError::Syntax {
            file: origin.0.clone(),
            reason: e.to_string(),
        })?;
        let value = overlay_on_preset(user, &origin)?;
        from_value(value, &origin)
    }

    /// Apply `key=value` overrides (`contact.friction=0.3`), each checked like a scene file key.
    pub fn with_overrides(&self, sets: &[String]) -> Result<Scene, SceneError> {
        if sets.is_empty() {
            return Ok(self.clone());
        }
        let origin = Origin("--set".into());
        let mut value = toml::Value::try_from(self).expect("a scene always serialises");
        let reference = preset_value("paper", &origin)?;
        for set in sets {
            let (key, raw) = set.split_once('=').ok_or_else(|| SceneError::Invalid {
                file: origin.0.clone(),
                field: set.clone(),
                value: set.clone(),
                accepted: "key=value, e.g. contact.friction=0.3".into(),
            })?;
            let key = key.trim();
            let parsed = parse_set_value(raw.trim());
            let path: Vec<&str> = key.split('.').collect();
            // Check the key exists in the reference preset: same rule as a scene file.
            let mut probe = &reference;
            for (n, part) in path.iter().enumerate() {
                probe = probe.get(part).ok_or_else(|| unknown_key(&origin, &path[..=n], probe))?;
            }
            let mut slot = &mut value;
            for part in &path {
                slot = slot.get_mut(part).expect("checked against the reference");
            }
            *slot = parsed;
        }
        from_value(value, &origin)
    }

    /// The TOML text of this resolved scene.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scene always serialises")
    }

    pub fn length_cm(&self) -> f64 {
        self.cell.disks_per_row as f64 * self.cell.diameter_cm
    }

    /// Drive velocity V (cm/s).
    pub fn velocity_cm_s(&self) -> f64 {
        self.drive.rate_d_s * self.cell.diameter_cm
    }

    /// Check every value's range; the first violation is the error.
    pub fn validate(&self, origin: &str) -> Result<(), SceneError> {
        let bad = |field: &str, value: String, accepted: &str| SceneError::Invalid {
            file: origin.to_string(),
            field: field.to_string(),
            value,
            accepted: accepted.to_string(),
        };
        let pos = |field: &str, v: f64| -> Result<(), SceneError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(field, v.to_string(), "a finite number > 0"))
            }
        };
        let nonneg = |field: &str, v: f64| -> Result<(), SceneError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(bad(field, v.to_string(), "a finite number >= 0"))
            }
        };
        let c = &self.cell;
        if c.disks_per_row < 3 {
            return Err(bad("cell.disks_per_row", c.disks_per_row.to_string(), "an integer >= 3"));
        }
        pos("cell.diameter_cm", c.diameter_cm)?;
        pos("cell.disk_mass_g", c.disk_mass_g)?;
        nonneg("cell.gravity_cm_s2", c.gravity_cm_s2)?;
        pos("cover.mass_g", self.cover.mass_g)?;
        if self.cover.blades {
            if self.cover.blade_count == 0 || self.cover.blade_disks == 0 {
                return Err(bad(
                    "cover.blade_count",
                    format!("{} columns of {} disks", self.cover.blade_count, self.cover.blade_disks),
                    "at least one column of at least one disk when cover.blades = true",
                ));
            }
            pos("cover.blade_spacing_d", self.cover.blade_spacing_d)?;
            let span = self.cover.blade_spacing_d * (self.cover.blade_count as f64 - 1.0);
            if span >= c.disks_per_row as f64 || self.cover.blade_spacing_d < 1.0 {
                return Err(bad(
                    "cover.blade_spacing_d",
                    self.cover.blade_spacing_d.to_string(),
                    "at least 1 d, with all columns inside the cell length",
                ));
            }
            if self.cover.blade_disks as f64 * c.disks_per_row as f64 >= c.mobile_disks as f64 {
                return Err(bad(
                    "cover.blade_disks",
                    self.cover.blade_disks.to_string(),
                    "fewer disks per column than there are rows of grains",
                ));
            }
        }
        let ct = &self.contact;
        nonneg("contact.friction", ct.friction)?;
        match ct.law {
            LawKind::Paper => {
                pos("contact.paper.young_g_cm_s2", ct.paper.young_g_cm_s2)?;
                nonneg("contact.paper.gamma_cm_s", ct.paper.gamma_cm_s)?;
                pos("contact.paper.kt_over_kn", ct.paper.kt_over_kn)?;
                nonneg("contact.paper.gamma_t_over_gamma_n", ct.paper.gamma_t_over_gamma_n)?;
            }
            LawKind::Hooke => {
                pos("contact.hooke.kn_g_s2", ct.hooke.kn_g_s2)?;
                pos("contact.hooke.kt_g_s2", ct.hooke.kt_g_s2)?;
                nonneg("contact.hooke.gamma_n_per_s", ct.hooke.gamma_n_per_s)?;
                nonneg("contact.hooke.gamma_t_per_s", ct.hooke.gamma_t_per_s)?;
            }
        }
        nonneg("cohesion.k_g_cm_s2", self.cohesion.k_g_cm_s2)?;
        let rf = self.cohesion.range_fraction;
        if !(rf.is_finite() && rf > 0.0 && rf < 0.5) {
            return Err(bad("cohesion.range_fraction", rf.to_string(), "a number in (0, 0.5)"));
        }
        if let Stiffness::Finite(k) = self.drive.kc_g_s2 {
            if !(k.is_finite() && k > 0.0) {
                return Err(bad(
                    "drive.kc_g_s2",
                    k.to_string(),
                    "a number > 0 (g/s²), or \"inf\" for constant velocity",
                ));
            }
        }
        nonneg("drive.rate_d_s", self.drive.rate_d_s)?;
        nonneg("drive.ramp_s", self.drive.ramp_s)?;
        let p = &self.packing;
        nonneg("packing.settle_s", p.settle_s)?;
        nonneg("packing.relax_s", p.relax_s)?;
        nonneg("packing.cover_settle_s", p.cover_settle_s)?;
        nonneg("packing.viscous_g_s", p.viscous_g_s)?;
        if !(p.jitter_d.is_finite() && (0.0..0.45).contains(&p.jitter_d)) {
            return Err(bad("packing.jitter_d", p.jitter_d.to_string(), "a number in [0, 0.45)"));
        }
        nonneg("packing.initial_speed_cm_s", p.initial_speed_cm_s)?;
        let n = &self.numerics;
        if !(n.dt_fraction.is_finite() && n.dt_fraction >= 5.0) {
            return Err(bad(
                "numerics.dt_fraction",
                n.dt_fraction.to_string(),
                "a number >= 5 (dt = t_c / dt_fraction; 50 is the default)",
            ));
        }
        if !(n.spring_steps_per_period.is_finite() && n.spring_steps_per_period >= 10.0) {
            return Err(bad(
                "numerics.spring_steps_per_period",
                n.spring_steps_per_period.to_string(),
                "a number >= 10",
            ));
        }
        if !(n.skin_d.is_finite() && n.skin_d > 0.0 && n.skin_d <= 2.0) {
            return Err(bad("numerics.skin_d", n.skin_d.to_string(), "a number in (0, 2] (d)"));
        }
        nonneg("run.duration_s", self.run.duration_s)?;
        Ok(())
    }
}

fn parse_set_value(raw: &str) -> toml::Value {
    // A TOML value if it parses as one (numbers, booleans, quoted strings), else a bare string.
    let doc = format!("v = {raw}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(raw.into())),
        Err(_) => match raw {
            "inf" | "+inf" => toml::Value::String("inf".into()),
            _ => toml::Value::String(raw.into()),
        },
    }
}

fn preset_value(name: &str, origin: &Origin) -> Result<toml::Value, SceneError> {
    let text = PRESETS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t).ok_or_else(|| {
        SceneError::Invalid {
            file: origin.0.clone(),
            field: "preset".into(),
            value: name.into(),
            accepted: format!("one of {}", preset_names().join(", ")),
        }
    })?;
    let table: toml::Table = text.parse().expect("built-in presets are valid TOML");
    if name == "paper" {
        return Ok(toml::Value::Table(table));
    }
    overlay_on_preset(table, origin)
}

pub fn preset_names() -> Vec<&'static str> {
    PRESETS.iter().map(|(n, _)| *n).collect()
}

fn overlay_on_preset(mut user: toml::Table, origin: &Origin) -> Result<toml::Value, SceneError> {
    let base_name = match user.remove("preset") {
        None => "paper".to_string(),
        Some(toml::Value::String(s)) => s,
        Some(other) => {
            return Err(SceneError::Invalid {
                file: origin.0.clone(),
                field: "preset".into(),
                value: other.to_string(),
                accepted: format!("a string, one of {}", preset_names().join(", ")),
            })
        }
    };
    let mut base = preset_value(&base_name, origin)?;
    merge(&mut base, toml::Value::Table(user), &mut Vec::new(), origin)?;
    Ok(base)
}

/// Deep-merge `over` into `base`; every key of `over` must exist in `base` (the complete preset).
fn merge(
    base: &mut toml::Value,
    over: toml::Value,
    path: &mut Vec<String>,
    origin: &Origin,
) -> Result<(), SceneError> {
    match over {
        toml::Value::Table(t) => {
            for (k, v) in t {
                path.push(k.clone());
                let Some(slot) = base.get_mut(&k) else {
                    let p: Vec<&str> = path.iter().map(String::as_str).collect();
                    return Err(unknown_key(origin, &p, base));
                };
                if slot.is_table() != v.is_table() {
                    return Err(SceneError::Invalid {
                        file: origin.0.clone(),
                        field: path.join("."),
                        value: v.to_string(),
                        accepted: if slot.is_table() {
                            "a table ([section])".into()
                        } else {
                            format!("a value like {slot}")
                        },
                    });
                }
                merge(slot, v, path, origin)?;
                path.pop();
            }
        }
        leaf => *base = leaf,
    }
    Ok(())
}

fn unknown_key(origin: &Origin, path: &[&str], parent: &toml::Value) -> SceneError {
    let accepted = match parent.as_table() {
        Some(t) => t.keys().cloned().collect::<Vec<_>>().join(", "),
        None => "no sub-keys (it is a value)".into(),
    };
    SceneError::UnknownField { file: origin.0.clone(), field: path.join("."), accepted }
}

fn from_value(value: toml::Value, origin: &Origin) -> Result<Scene, SceneError> {
    let scene: Scene = serde_path_to_error::deserialize(value).map_err(|e| {
        let field = e.path().to_string();
        SceneError::Type { file: origin.0.clone(), reason: format!("field `{field}`: {}", e.into_inner().message().trim()) }
    })?;
    scene.validate(&origin.0)?;
    Ok(scene)
}

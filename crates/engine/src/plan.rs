//! Validate → plan: the pre-flight numbers (PHYSICS.md §3–5) and the refusal of scenes that would
//! run into garbage, before any step is taken.

use serde::{Deserialize, Serialize};

use crate::error::Refusal;
use crate::law::{Hooke, LawChoice, ModelSpec, PaperCohesion, PaperLaw, Profile};
use crate::scene::{LawKind, Scene, Stiffness};

/// Particle-steps per second of one core, used only to estimate the cost of a run. Measured on the
/// reference machine kind (2-vCPU AMD EPYC VM) with `slipmap run --preset anchor`; see README.
pub const REFERENCE_THROUGHPUT: f64 = 2.0e7;

/// The most steps a plan may take (2⁵³, the largest count an f64 holds exactly): a plan beyond it
/// cannot even be counted in the step counter, and would take millions of years, so it is refused.
pub const MAX_STEPS: u64 = 1 << 53;

/// Everything the pre-flight computes, printed by `slipmap preflight`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Preflight {
    /// Normal stiffness at touching contact (g/s²).
    pub kn_g_s2: f64,
    /// Damping ratio of the lightest (grain–grain) pair (dimensionless); ≥ 1 is overdamped.
    pub damping_ratio: f64,
    /// Restitution of a head-on grain–grain impact (0 when overdamped).
    pub restitution: f64,
    /// Contact time t_c (s) of the stiffest, lightest pair; π/ω₀ when overdamped.
    pub contact_time_s: f64,
    /// Cover–spring period 2π√(M_c/K_c) (s); null for K_c = ∞.
    pub spring_period_s: Option<f64>,
    /// dt from the contact (t_c / dt_fraction) and from the spring (period / steps per period).
    pub dt_contact_s: f64,
    pub dt_spring_s: Option<f64>,
    /// The time step used (s): the smaller of the two.
    pub dt_s: f64,
    /// Load at the foot of one column: (rows · m + M_c / disks_per_row) · g (dyn).
    pub column_load_dyn: f64,
    /// Cohesion force at contact (dyn), added to the load on every contact.
    pub cohesion_at_contact_dyn: f64,
    /// Static overlap estimates (in d): a vertical column, load / k_n; a hexagonal packing, where the
    /// load splits over two contacts at 30°, load / (√3 k_n).
    pub overlap_column_d: f64,
    pub overlap_hexagonal_d: f64,
    /// The paper's bound (d).
    pub overlap_limit_d: f64,
    /// Steps of preparation (at dt_contact) and of shear (at dt).
    pub prepare_steps: u64,
    pub shear_steps: u64,
    /// Steps per signal row.
    pub sample_every: u64,
    /// Disks simulated (mobile + cover + bottom).
    pub disks: usize,
    /// Estimated wall time of the whole run on one core (s), at REFERENCE_THROUGHPUT.
    pub estimated_wall_s: f64,
    /// Why the scene is refused, if it is.
    pub refusal: Option<Refusal>,
}

/// A validated scene with its derived numbers: ready to prepare and run.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub scene: Scene,
    pub preflight: Preflight,
}

impl Plan {
    /// Compute the pre-flight; refuse a scene whose estimated static overlap exceeds d/4.
    /// `steps` overrides the scene's duration (shear steps).
    pub fn new(scene: &Scene, steps: Option<u64>) -> Result<Plan, Refusal> {
        let pf = preflight(scene, steps);
        if let Some(r) = &pf.refusal {
            return Err(r.clone());
        }
        Ok(Plan { scene: scene.clone(), preflight: pf })
    }

    /// The shearing model: the scene's effects and drive.
    pub fn shear_model(&self) -> ModelSpec {
        model_spec(&self.scene, self.scene.contact.friction > 0.0, Some(&self.scene))
    }

    /// Disks in the scene.
    pub fn disks(&self) -> usize {
        self.preflight.disks
    }
}

/// The effect set of `scene`, with friction on or off and the scene's drive (or the cover held
/// in x when `drive` is None).
pub fn model_spec(scene: &Scene, friction: bool, drive: Option<&Scene>) -> ModelSpec {
    let c = &scene.contact;
    let law = match c.law {
        LawKind::Paper => LawChoice::Paper(PaperLaw {
            young: c.paper.young_g_cm_s2,
            gamma: c.paper.gamma_cm_s,
            kt_over_kn: c.paper.kt_over_kn,
            gamma_t_over_gamma_n: c.paper.gamma_t_over_gamma_n,
        }),
        LawKind::Hooke => LawChoice::Hooke(Hooke {
            kn: c.hooke.kn_g_s2,
            kt: c.hooke.kt_g_s2,
            gamma_n: c.hooke.gamma_n_per_s,
            gamma_t: c.hooke.gamma_t_per_s,
        }),
    };
    let (kc, profile) = match drive {
        None => (None, Profile { v: 0.0, ramp: 0.0 }),
        Some(s) => (
            match s.drive.kc_g_s2 {
                Stiffness::Finite(k) => Some(k),
                Stiffness::Infinite => None,
            },
            Profile { v: s.velocity_cm_s(), ramp: s.drive.ramp_s },
        ),
    };
    ModelSpec {
        law,
        limit_damping: c.limit_damping,
        friction: if friction && c.friction > 0.0 { Some(c.friction) } else { None },
        cohesion: scene.cohesion.enabled.then_some(PaperCohesion {
            k: scene.cohesion.k_g_cm_s2,
            range_fraction: scene.cohesion.range_fraction,
        }),
        rotation: c.rotation,
        gravity: (scene.cell.gravity_cm_s2 > 0.0).then_some(scene.cell.gravity_cm_s2),
        kc,
        profile,
    }
}

/// Number of cover disks: the row plus the blades.
pub fn cover_disks(scene: &Scene) -> usize {
    scene.cell.disks_per_row
        + if scene.cover.blades { scene.cover.blade_count * scene.cover.blade_disks } else { 0 }
}

/// The pre-flight of a scene (never fails: a refusal is a field).
pub fn preflight(scene: &Scene, steps: Option<u64>) -> Preflight {
    let d = scene.cell.diameter_cm;
    let m = scene.cell.disk_mass_g;
    let g = scene.cell.gravity_cm_s2;
    let meff = 0.5 * m; // lightest pair: two grains
    let (kn, c_n) = match scene.contact.law {
        LawKind::Paper => {
            let reff = 2.0 * d; // eq. 2 at touching contact
            (scene.contact.paper.young_g_cm_s2 * reff, scene.contact.paper.gamma_cm_s * meff / reff)
        }
        LawKind::Hooke => (scene.contact.hooke.kn_g_s2, meff * scene.contact.hooke.gamma_n_per_s),
    };
    let w0 = (kn / meff).sqrt();
    let zeta = c_n / (2.0 * (kn * meff).sqrt());
    let (t_c, e) = if zeta < 1.0 {
        let wd = w0 * (1.0 - zeta * zeta).sqrt();
        (std::f64::consts::PI / wd, (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp())
    } else {
        (std::f64::consts::PI / w0, 0.0)
    };
    let mc = scene.cover.mass_g;
    let period = match scene.drive.kc_g_s2 {
        Stiffness::Finite(k) => Some(2.0 * std::f64::consts::PI * (mc / k).sqrt()),
        Stiffness::Infinite => None,
    };
    let dt_contact = t_c / scene.numerics.dt_fraction;
    let dt_spring = period.map(|p| p / scene.numerics.spring_steps_per_period);
    let dt = dt_spring.map_or(dt_contact, |s| s.min(dt_contact));

    let per_row = scene.cell.disks_per_row as f64;
    let rows = (scene.cell.mobile_disks as f64 / per_row).ceil();
    let column_load = (rows * m + mc / per_row) * g;
    let coh = if scene.cohesion.enabled { 2.0 * scene.cohesion.k_g_cm_s2 * d * d } else { 0.0 };
    let overlap_column = (column_load + coh) / kn / d;
    let overlap_hex = (column_load / 3f64.sqrt() + coh) / kn / d;
    let limit = crate::OVERLAP_LIMIT_D;

    let p = &scene.packing;
    // With blades, the lowering of the cover into the bed (about blade_disks + 1 d of descent)
    // and one more relaxation.
    let lowering_s = if scene.cover.blades { (scene.cover.blade_disks as f64 + 1.0) / crate::packing::LOWERING_D_S + p.relax_s } else { 0.0 };
    let prepare_time = p.settle_s + 2.0 * p.relax_s + lowering_s + p.cover_settle_s;
    // Counted in f64 first: a tiny dt (K_c = 1e300 gives a spring period of 1e-150 s) must not
    // wrap or saturate the u64 counters into a plausible-looking cost.
    let prepare_steps_f = (prepare_time / dt_contact).round();
    let shear_steps_f = steps.map_or_else(|| (scene.run.duration_s / dt).round(), |n| n as f64);
    let prepare_steps = prepare_steps_f.min(MAX_STEPS as f64) as u64;
    let shear_steps = steps.unwrap_or(shear_steps_f.min(MAX_STEPS as f64) as u64);
    let sample_every = sample_every(scene, dt);
    let disks = scene.cell.mobile_disks + cover_disks(scene) + scene.cell.disks_per_row;
    let estimated_wall_s = disks as f64 * (prepare_steps_f + shear_steps_f) / REFERENCE_THROUGHPUT;
    let too_many = (prepare_steps_f.max(shear_steps_f) > MAX_STEPS as f64).then(|| Refusal {
        reason: format!(
            "the plan needs {prepare_steps_f:.3e} preparation and {shear_steps_f:.3e} shear steps of dt = {dt:.3e} s, \
             more than 2^53 = {MAX_STEPS}; estimated cost {estimated_wall_s:.3e} s ({:.3e} years) on one core",
            estimated_wall_s / (365.25 * 86400.0)
        ),
        fix: "dt is the smaller of t_c / numerics.dt_fraction and the cover-spring period 2π√(M_c/K_c) / \
              numerics.spring_steps_per_period: lower drive.kc_g_s2 (or use \"inf\" for a rigid drive), or \
              shorten run.duration_s"
            .into(),
    });

    let refusal = too_many.or_else(|| (overlap_hex > limit).then(|| Refusal {
        reason: format!(
            "estimated static overlap {:.2} d (hexagonal packing; {:.2} d in a vertical column) exceeds \
             the paper's bound of d/4: column load {:.4} dyn at g = {} cm/s² on k_n = {:.1} g/s²{}; \
             the packing would collapse (PHYSICS.md §3)",
            overlap_hex,
            overlap_column,
            column_load,
            g,
            kn,
            if coh > 0.0 { format!(", plus cohesion {coh:.4} dyn per contact") } else { String::new() },
        ),
        fix: format!(
            "lower cell.gravity_cm_s2 to at most {:.3} (the `paper` preset uses 1), or raise the \
             stiffness (contact.paper.young_g_cm_s2 or contact.hooke.kn_g_s2) by a factor s = {:.0} or more; \
             that is the run at g/s with time rescaled by √s only if every stiffness scales by s \
             (k_t, drive.kc_g_s2 and cohesion.k_g_cm_s2 too) and every damping coefficient by √s \
             (contact.paper.gamma_cm_s, contact.hooke.gamma_n_per_s and gamma_t_per_s), with rates \
             ×√s and times ÷√s (PHYSICS.md §4); stiffness alone lowers the damping ratio by √s",
            g * limit / overlap_hex,
            (overlap_hex / limit).ceil(),
        ),
    }));
    Preflight {
        kn_g_s2: kn,
        damping_ratio: zeta,
        restitution: e,
        contact_time_s: t_c,
        spring_period_s: period,
        dt_contact_s: dt_contact,
        dt_spring_s: dt_spring,
        dt_s: dt,
        column_load_dyn: column_load,
        cohesion_at_contact_dyn: coh,
        overlap_column_d: overlap_column,
        overlap_hexagonal_d: overlap_hex,
        overlap_limit_d: limit,
        prepare_steps,
        shear_steps,
        sample_every,
        disks,
        estimated_wall_s,
        refusal,
    }
}

/// Steps per output row: the scene's value, or 50 (the LAMMPS twin's) reduced so that there are
/// at least 10 rows per d/V, the period of the sliding washboard (PHYSICS.md §5).
pub fn sample_every(scene: &Scene, dt: f64) -> u64 {
    if scene.numerics.sample_every_steps > 0 {
        return scene.numerics.sample_every_steps;
    }
    let v = scene.velocity_cm_s();
    if v <= 0.0 {
        return 50;
    }
    let per_row_s = scene.cell.diameter_cm / v / 10.0;
    ((per_row_s / dt).floor() as u64).clamp(1, 50)
}

impl Preflight {
    /// A human summary, one quantity a line.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let mut line = |k: &str, v: String| s.push_str(&format!("  {k:<34} {v}\n"));
        line("normal stiffness k_n", format!("{:.4} g/s²", self.kn_g_s2));
        line("damping ratio (grain-grain)", format!("{:.4}{}", self.damping_ratio, if self.damping_ratio >= 1.0 { " (overdamped)" } else { "" }));
        line("restitution (grain-grain)", format!("{:.4}", self.restitution));
        line("contact time t_c", format!("{:.4e} s", self.contact_time_s));
        if let Some(p) = self.spring_period_s {
            line("cover-spring period", format!("{p:.4} s"));
        }
        line("dt (contact: t_c/fraction)", format!("{:.4e} s", self.dt_contact_s));
        if let Some(d) = self.dt_spring_s {
            line("dt (spring: period/steps)", format!("{d:.4e} s"));
        }
        line("dt used", format!("{:.4e} s", self.dt_s));
        line("column load at the bottom", format!("{:.4e} dyn", self.column_load_dyn));
        if self.cohesion_at_contact_dyn > 0.0 {
            line("cohesion force at contact", format!("{:.4e} dyn", self.cohesion_at_contact_dyn));
        }
        line("static overlap, column", format!("{:.4} d", self.overlap_column_d));
        line("static overlap, hexagonal", format!("{:.4} d (limit {} d)", self.overlap_hexagonal_d, self.overlap_limit_d));
        let count = |n: u64| if n >= MAX_STEPS { format!("more than 2^53 = {MAX_STEPS}") } else { n.to_string() };
        line("preparation steps", count(self.prepare_steps));
        line("shear steps", count(self.shear_steps));
        line("steps per signal row", self.sample_every.to_string());
        line("disks", self.disks.to_string());
        let w = self.estimated_wall_s;
        let long = match w {
            w if w >= 365.25 * 86400.0 => format!(" ({:.3e} years)", w / (365.25 * 86400.0)),
            w if w >= 86400.0 => format!(" ({:.1} days)", w / 86400.0),
            w if w >= 3600.0 => format!(" ({:.1} h)", w / 3600.0),
            _ => String::new(),
        };
        let secs = if w >= 1e7 { format!("{w:.3e}") } else { format!("{w:.1}") };
        line("estimated wall time (1 core)", format!("{secs} s{long}"));
        match &self.refusal {
            Some(r) => s.push_str(&format!("REFUSED: {}\n  fix: {}\n", r.reason, r.fix)),
            None => s.push_str("  verdict                            accepted\n"),
        }
        s
    }
}

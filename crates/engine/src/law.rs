//! Contact laws and effects: small `Copy` types picked once per scene (PHYSICS.md §2).
//!
//! The step is generic over one type per effect. An effect that is off is a type whose `ON` is
//! `false`: the compiler removes its code from the monomorphised step, so it costs nothing.

/// Normal and tangential stiffness and damping of one pair.
pub trait ContactLaw: Copy + Send + Sync + 'static {
    /// Spring force magnitude (repulsive > 0) and normal damping coefficient c (force −c v_n),
    /// for centre distance `r`, sum of radii `rsum` (= d̄ of the paper) and reduced mass `meff`.
    fn normal(&self, r: f64, rsum: f64, meff: f64) -> (f64, f64);
    /// Tangential stiffness k_t and damping coefficient c_t (force −k_t s − c_t v_t).
    fn tangential(&self, r: f64, rsum: f64, meff: f64) -> (f64, f64);
    /// Elastic energy of the normal spring at distance r < rsum (for conservation tests).
    fn normal_energy(&self, r: f64, rsum: f64) -> f64;
    /// Normal stiffness at touching contact (pre-flight estimates).
    fn kn_at_contact(&self, rsum: f64) -> f64;
    /// LAMMPS `limit_damping`: a separating contact's dashpot never makes the contact pull.
    const LIMIT_DAMPING: bool = false;
    /// The contact's normal force (repulsive > 0) from spring and dashpot: f_spring − c v_n
    /// (eq. 1), floored at 0 under `limit_damping` (a NaN stays NaN for the guard to see).
    #[inline(always)]
    fn contact_force(f_spring: f64, c_n: f64, vn: f64) -> f64 {
        let f = f_spring - c_n * vn;
        if Self::LIMIT_DAMPING && f < 0.0 {
            0.0
        } else {
            f
        }
    }
}

/// Any contact law with LAMMPS' `limit_damping` (`contact.limit_damping = true`): when the
/// dashpot of a separating contact outweighs its spring, the contact's normal force is 0 instead
/// of a pull (LAMMPS `gran/*` keyword `limit_damping`: `if (ccel < 0) ccel = 0`). Cohesion is a
/// separate force and still pulls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitDamping<L>(pub L);

impl<L: ContactLaw> ContactLaw for LimitDamping<L> {
    const LIMIT_DAMPING: bool = true;
    #[inline(always)]
    fn normal(&self, r: f64, rsum: f64, meff: f64) -> (f64, f64) {
        self.0.normal(r, rsum, meff)
    }
    #[inline(always)]
    fn tangential(&self, r: f64, rsum: f64, meff: f64) -> (f64, f64) {
        self.0.tangential(r, rsum, meff)
    }
    fn normal_energy(&self, r: f64, rsum: f64) -> f64 {
        self.0.normal_energy(r, rsum)
    }
    fn kn_at_contact(&self, rsum: f64) -> f64 {
        self.0.kn_at_contact(rsum)
    }
}

/// LAMMPS `gran/hooke/history`: f_n = k_n δ − m_eff γ_n v_n, f_t = −k_t s − m_eff γ_t v_t.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hooke {
    pub kn: f64,
    pub kt: f64,
    pub gamma_n: f64,
    pub gamma_t: f64,
}

impl ContactLaw for Hooke {
    #[inline(always)]
    fn normal(&self, r: f64, rsum: f64, meff: f64) -> (f64, f64) {
        (self.kn * (rsum - r), meff * self.gamma_n)
    }
    #[inline(always)]
    fn tangential(&self, _r: f64, _rsum: f64, meff: f64) -> (f64, f64) {
        (self.kt, meff * self.gamma_t)
    }
    fn normal_energy(&self, r: f64, rsum: f64) -> f64 {
        0.5 * self.kn * (rsum - r) * (rsum - r)
    }
    fn kn_at_contact(&self, _rsum: f64) -> f64 {
        self.kn
    }
}

/// The paper's law, eqs. 1–2: k_n = Y r_eff with r_eff = |r|² / (d̄/2), damping γ m_eff / r_eff.
/// The tangential spring is k_t = `kt_over_kn` · Y · 2d̄ (k_n at touching contact, kept constant so
/// the Cundall–Strack spring does not change stiffness during a contact), damped with
/// `gamma_t_over_gamma_n` times the normal coefficient.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperLaw {
    pub young: f64,
    pub gamma: f64,
    pub kt_over_kn: f64,
    pub gamma_t_over_gamma_n: f64,
}

impl PaperLaw {
    /// Paper eq. 2: r_eff = |r_ij|² / ((d_i + d_j)/4); with rsum = (d_i + d_j)/2 that is r²/(rsum/2).
    #[inline(always)]
    fn r_eff(r: f64, rsum: f64) -> f64 {
        2.0 * r * r / rsum
    }
}

impl ContactLaw for PaperLaw {
    #[inline(always)]
    fn normal(&self, r: f64, rsum: f64, meff: f64) -> (f64, f64) {
        let reff = Self::r_eff(r, rsum);
        // Paper eq. 1: spring Y r_eff (d̄ − r), dashpot γ m_eff / r_eff.
        (self.young * reff * (rsum - r), self.gamma * meff / reff)
    }
    #[inline(always)]
    fn tangential(&self, r: f64, rsum: f64, meff: f64) -> (f64, f64) {
        let reff = Self::r_eff(r, rsum);
        (
            self.kt_over_kn * self.young * 2.0 * rsum,
            self.gamma_t_over_gamma_n * self.gamma * meff / reff,
        )
    }
    fn normal_energy(&self, r: f64, rsum: f64) -> f64 {
        // U(r) = ∫_r^rsum (2Y/rsum) s² (rsum − s) ds
        let prim = |s: f64| rsum * s * s * s / 3.0 - s * s * s * s / 4.0;
        2.0 * self.young / rsum * (prim(rsum) - prim(r))
    }
    fn kn_at_contact(&self, rsum: f64) -> f64 {
        self.young * 2.0 * rsum
    }
}

/// Tangential (Cundall–Strack) friction, paper eqs. 3–4.
pub trait Friction: Copy + Send + Sync + 'static {
    const ON: bool;
    fn mu(&self) -> f64;
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Frictionless;
impl Friction for Frictionless {
    const ON: bool = false;
    #[inline(always)]
    fn mu(&self) -> f64 {
        0.0
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coulomb {
    pub mu: f64,
}
impl Friction for Coulomb {
    const ON: bool = true;
    #[inline(always)]
    fn mu(&self) -> f64 {
        self.mu
    }
}

/// Cohesion between grains (paper eq. 6 and text; PHYSICS.md §2.5).
///
/// The exact law implemented by [`PaperCohesion`]: a grain–grain **bond** forms when two grains
/// touch (surface gap s = r − d̄ ≤ 0) and adds an attractive central force
///
/// ```text
///   F_coh(r) = K r_eff d̄ · w(s),   r_eff = r² / (d̄/2)   (so K r_eff d̄ = 2 K r²),
///   w(s) = 1                 for s ≤ 0          (in contact),
///   w(s) = 1 − s / s_c       for 0 < s < s_c    (stretched: the constant shrinks with the gap),
///   w(s) = 0 and the bond breaks for s ≥ s_c,   s_c = range_fraction · min(d_i, d_j).
/// ```
///
/// A broken bond re-forms only at the next touch (a capillary bridge: hysteretic). The force is
/// continuous in r, so breaking a bond never injects energy; each form/break cycle dissipates the
/// area under the tail. Bottom and cover disks take no cohesion (the paper names grains only).
pub trait Cohesion: Copy + Send + Sync + 'static {
    const ON: bool;
    /// Attractive force magnitude of a bonded pair at distance r.
    fn force(&self, r: f64, rsum: f64, range: f64) -> f64;
    /// Bond range s_c for a pair of radii.
    fn range(&self, ri: f64, rj: f64) -> f64;
    /// Bond energy (≤ 0) of a bonded pair at distance r (for conservation tests).
    fn energy(&self, r: f64, rsum: f64, range: f64) -> f64;
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoCohesion;
impl Cohesion for NoCohesion {
    const ON: bool = false;
    #[inline(always)]
    fn force(&self, _: f64, _: f64, _: f64) -> f64 {
        0.0
    }
    #[inline(always)]
    fn range(&self, _: f64, _: f64) -> f64 {
        0.0
    }
    fn energy(&self, _: f64, _: f64, _: f64) -> f64 {
        0.0
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperCohesion {
    /// K (g cm⁻¹ s⁻²).
    pub k: f64,
    /// s_c as a fraction of the smaller diameter.
    pub range_fraction: f64,
}

impl Cohesion for PaperCohesion {
    const ON: bool = true;
    #[inline(always)]
    fn force(&self, r: f64, rsum: f64, range: f64) -> f64 {
        let s = r - rsum;
        let w = if s <= 0.0 { 1.0 } else { (1.0 - s / range).max(0.0) };
        2.0 * self.k * r * r * w
    }
    #[inline(always)]
    fn range(&self, ri: f64, rj: f64) -> f64 {
        self.range_fraction * 2.0 * ri.min(rj)
    }
    fn energy(&self, r: f64, rsum: f64, range: f64) -> f64 {
        // U(r) = −∫_r^{rsum+range} F(s) ds, closed form of the piecewise polynomial above.
        let rc = rsum + range;
        let k2 = 2.0 * self.k;
        // tail: ∫ s²(1 − (s − rsum)/range) ds = ∫ s² (rc − s)/range ds
        let tail = |s: f64| (rc * s * s * s / 3.0 - s * s * s * s / 4.0) / range;
        if r >= rc {
            0.0
        } else if r >= rsum {
            -k2 * (tail(rc) - tail(r))
        } else {
            -k2 * ((tail(rc) - tail(rsum)) + (rsum * rsum * rsum - r * r * r) / 3.0)
        }
    }
}

/// Rotation of the mobile disks (paper eq. 5; I = m r²/2).
pub trait Rotation: Copy + Send + Sync + 'static {
    const ON: bool;
}
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Spin;
impl Rotation for Spin {
    const ON: bool = true;
}
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoSpin;
impl Rotation for NoSpin {
    const ON: bool = false;
}

/// Gravity along −y.
pub trait Gravity: Copy + Send + Sync + 'static {
    const ON: bool;
    fn g(&self) -> f64;
}
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoGravity;
impl Gravity for NoGravity {
    const ON: bool = false;
    #[inline(always)]
    fn g(&self) -> f64 {
        0.0
    }
}
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weight {
    pub g: f64,
}
impl Gravity for Weight {
    const ON: bool = true;
    #[inline(always)]
    fn g(&self) -> f64 {
        self.g
    }
}

/// Velocity profile of the drive: V(t) with an optional smooth start over `ramp` seconds,
/// V(t) = V (1 − cos(π t / ramp)) / 2 for t < ramp. Its position is integrated in closed form, so
/// the tether (or the constant-velocity cover) has no accumulated drift.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Profile {
    /// V (cm/s).
    pub v: f64,
    /// Ramp time (s); 0 = impulsive.
    pub ramp: f64,
}

impl Profile {
    /// (displacement since t = 0, velocity) at time t ≥ 0.
    #[inline]
    pub fn at(&self, t: f64) -> (f64, f64) {
        if self.ramp > 0.0 && t < self.ramp {
            let w = std::f64::consts::PI / self.ramp;
            (self.v * (0.5 * t - (w * t).sin() / (2.0 * w)), self.v * 0.5 * (1.0 - (w * t).cos()))
        } else {
            (self.v * (t - 0.5 * self.ramp), self.v)
        }
    }
}

/// How the cover's x is driven (PHYSICS.md §2.7). y is always free under the cover's weight.
pub trait Drive: Copy + Send + Sync + 'static {
    /// true: M_c ẍ = F_x + K_c (x₀ + X(t) − x); false: x = x₀ + X(t) exactly.
    const SPRING: bool;
    fn profile(&self) -> Profile;
    fn kc(&self) -> f64;
}

/// K_c = ∞: the cover's x follows x₀ + X(t) exactly (X(t) = V t after the ramp).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantVelocity {
    pub profile: Profile,
}
impl Drive for ConstantVelocity {
    const SPRING: bool = false;
    #[inline(always)]
    fn profile(&self) -> Profile {
        self.profile
    }
    #[inline(always)]
    fn kc(&self) -> f64 {
        f64::INFINITY
    }
}

/// A spring K_c whose far end moves as x₀ + X(t).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpringDrive {
    pub kc: f64,
    pub profile: Profile,
}
impl Drive for SpringDrive {
    const SPRING: bool = true;
    #[inline(always)]
    fn profile(&self) -> Profile {
        self.profile
    }
    #[inline(always)]
    fn kc(&self) -> f64 {
        self.kc
    }
}

/// One monomorphised choice of every effect.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model<L, F, C, R, G, D> {
    pub law: L,
    pub friction: F,
    pub cohesion: C,
    pub rotation: R,
    pub gravity: G,
    pub drive: D,
}

/// The runtime description of a model, turned into types by [`dispatch`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelSpec {
    pub law: LawChoice,
    /// LAMMPS `limit_damping` on the contact law ([`LimitDamping`]).
    pub limit_damping: bool,
    /// μ; `None` = frictionless (no tangential spring at all).
    pub friction: Option<f64>,
    pub cohesion: Option<PaperCohesion>,
    pub rotation: bool,
    /// g (cm/s²); `None` = no gravity.
    pub gravity: Option<f64>,
    /// K_c (g/s²); `None` = constant velocity.
    pub kc: Option<f64>,
    pub profile: Profile,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LawChoice {
    Paper(PaperLaw),
    Hooke(Hooke),
}

/// Code generic over the model: `dispatch` calls `visit` with the concrete types once. Crate-private:
/// its one implementation is the entry point [`crate::Engine::run_scene`] (`crate::program`).
pub(crate) trait ModelVisitor {
    type Out;
    fn visit<L: ContactLaw, F: Friction, C: Cohesion, R: Rotation, G: Gravity, D: Drive>(
        self,
        model: Model<L, F, C, R, G, D>,
    ) -> Self::Out;
}

/// Pick the concrete types for `spec` (the only runtime branch on effects) and call the visitor.
pub(crate) fn dispatch<V: ModelVisitor>(spec: &ModelSpec, v: V) -> V::Out {
    match (spec.law, spec.limit_damping) {
        (LawChoice::Paper(l), false) => with_friction(spec, l, v),
        (LawChoice::Paper(l), true) => with_friction(spec, LimitDamping(l), v),
        (LawChoice::Hooke(l), false) => with_friction(spec, l, v),
        (LawChoice::Hooke(l), true) => with_friction(spec, LimitDamping(l), v),
    }
}

fn with_friction<V: ModelVisitor, L: ContactLaw>(spec: &ModelSpec, l: L, v: V) -> V::Out {
    match spec.friction {
        Some(mu) => with_cohesion(spec, l, Coulomb { mu }, v),
        None => with_cohesion(spec, l, Frictionless, v),
    }
}

fn with_cohesion<V: ModelVisitor, L: ContactLaw, F: Friction>(
    spec: &ModelSpec,
    l: L,
    f: F,
    v: V,
) -> V::Out {
    match spec.cohesion {
        Some(c) => with_rotation(spec, l, f, c, v),
        None => with_rotation(spec, l, f, NoCohesion, v),
    }
}

fn with_rotation<V: ModelVisitor, L: ContactLaw, F: Friction, C: Cohesion>(
    spec: &ModelSpec,
    l: L,
    f: F,
    c: C,
    v: V,
) -> V::Out {
    if spec.rotation {
        with_gravity(spec, l, f, c, Spin, v)
    } else {
        with_gravity(spec, l, f, c, NoSpin, v)
    }
}

fn with_gravity<V: ModelVisitor, L: ContactLaw, F: Friction, C: Cohesion, R: Rotation>(
    spec: &ModelSpec,
    l: L,
    f: F,
    c: C,
    r: R,
    v: V,
) -> V::Out {
    match spec.gravity {
        Some(g) => with_drive(spec, l, f, c, r, Weight { g }, v),
        None => with_drive(spec, l, f, c, r, NoGravity, v),
    }
}

fn with_drive<V: ModelVisitor, L: ContactLaw, F: Friction, C: Cohesion, R: Rotation, G: Gravity>(
    spec: &ModelSpec,
    law: L,
    friction: F,
    cohesion: C,
    rotation: R,
    gravity: G,
    v: V,
) -> V::Out {
    let profile = spec.profile;
    match spec.kc {
        Some(kc) => v.visit(Model {
            law,
            friction,
            cohesion,
            rotation,
            gravity,
            drive: SpringDrive { kc, profile },
        }),
        None => v.visit(Model {
            law,
            friction,
            cohesion,
            rotation,
            gravity,
            drive: ConstantVelocity { profile },
        }),
    }
}

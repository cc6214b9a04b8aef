//! Which build of the step runs: the widest x86-64 vector extension the CPU has.
//!
//! The step is generic and inlined into one wrapper per instruction set; the wrapper carries
//! `#[target_feature]`, so the whole step — kicks, drift, the pair kernel's branch-free pass —
//! is compiled for that width. The arithmetic is the same IEEE operations in the same order in
//! every build (no fused multiply-add is ever formed), so all builds give the same bytes: the
//! choice changes speed only (tested in `tests/physics.rs`).

/// An instruction set the step can be compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Isa {
    /// The target's baseline (SSE2 on x86-64): runs everywhere.
    Baseline,
    /// AVX2 (4 doubles per vector).
    Avx2,
    /// AVX-512F (8 doubles per vector).
    Avx512,
}

impl Isa {
    /// The widest set this CPU supports (`SLIPMAP_ISA=baseline|avx2|avx512` narrows it).
    pub fn detect() -> Isa {
        let best = Isa::best_supported();
        match std::env::var("SLIPMAP_ISA").ok().as_deref() {
            Some("baseline") => Isa::Baseline,
            Some("avx2") if best != Isa::Baseline => Isa::Avx2,
            _ => best,
        }
    }

    fn best_supported() -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Baseline
    }

    /// True when this CPU can run code built for `self`.
    pub fn supported(self) -> bool {
        match self {
            Isa::Baseline => true,
            Isa::Avx2 => Isa::best_supported() != Isa::Baseline,
            Isa::Avx512 => Isa::best_supported() == Isa::Avx512,
        }
    }

    /// Run `f` compiled for this instruction set (`f` and everything it inlines).
    #[inline(always)]
    pub(crate) fn run<T>(self, f: impl FnOnce() -> T) -> T {
        match self {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: an `Isa` other than Baseline comes from `detect`, which checked the CPU,
            // or from `Engine::set_isa`, which checked `supported()`.
            Isa::Avx512 => unsafe { with_avx512(f) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            Isa::Avx2 => unsafe { with_avx2(f) },
            _ => f(),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn with_avx2<T>(f: impl FnOnce() -> T) -> T {
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn with_avx512<T>(f: impl FnOnce() -> T) -> T {
    f()
}

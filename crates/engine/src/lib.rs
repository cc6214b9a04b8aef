//! # slipmap-engine
//!
//! The sheared two-dimensional disk cell of Pozo & Olivi-Tran: 720 mobile disks between a frozen
//! bottom row and a cover that moves as one translating body (optionally with blades), driven at
//! constant velocity or through a spring K_c. This crate's one job is to simulate that cell right
//! and reproducibly; it never prints.
//!
//! The flow is parse → validate → plan → prepare → run:
//!
//! - [`Scene`]: a TOML scene over a built-in preset (`paper`, `paper-literal`, `anchor`), every
//!   field with its unit; unknown or out-of-range fields are [`SceneError`]s.
//! - [`Plan`]: the pre-flight ([`Preflight`]: overlap estimates, contact time, dt, steps, cost);
//!   a scene whose static overlap would exceed d/4 is a [`Refusal`].
//! - [`prepare`] makes the [`Packing`] (deterministic from the seed; reusable across drives,
//!   keyed by [`packing_key`]).
//! - [`shear`] runs the drive and pushes [`Sample`] rows into a [`Sink`].
//!
//! Contact laws and effects ([`law`]) are small types chosen once per scene by `law::dispatch`;
//! the Verlet step ([`Engine::step_once`]) is monomorphised over them, so an effect that is off is
//! not in the compiled step. Every run of a scene's model — the preparation's stages, the shear,
//! the benchmarks — goes through one entry point, [`Engine::run_scene`], with a [`Run`] saying
//! how many steps, in what chunks, what looks at the state between them, and whether the
//! step's named stages are timed ([`profile`]). One large cell can spread its pair kernel over
//! threads ([`Engine::set_threads`]); each disk's forces are summed in the one-thread order, so
//! the bytes are the same whatever the thread count.
//!
//! ```
//! use slipmap_engine::{prepare, shear, Plan, Scene, SignalBuffer};
//!
//! // A tiny, quick scene: 40 grains, half a second of preparation, 0.05 s of shear.
//! let scene = Scene::from_toml_str(r#"
//!     preset = "anchor"
//!     [cell]
//!     mobile_disks = 40
//!     disks_per_row = 10
//!     [packing]
//!     settle_s = 0.2
//!     relax_s = 0.05
//!     cover_settle_s = 0.1
//!     [drive]
//!     kc_g_s2 = "inf"
//!     rate_d_s = 2.0
//!     [run]
//!     duration_s = 0.05
//! "#, "example").unwrap();
//! let plan = Plan::new(&scene, None).unwrap();
//! let packing = prepare(&plan).unwrap();
//! let mut signal = SignalBuffer::default();
//! let outcome = shear(&plan, &packing, &mut signal).unwrap();
//! assert_eq!(outcome.steps, plan.preflight.shear_steps);
//! assert!(signal.rows.iter().all(|s| s.f_res_dyn.is_finite()));
//! ```

pub mod contact;
pub mod error;
pub mod integrator;
pub mod isa;
pub mod law;
pub mod neighbor;
pub mod packing;
pub mod plan;
pub mod profile;
pub mod program;
pub mod scene;
pub mod sink;
pub mod world;

pub use error::{EngineError, Overload, PairKind, Refusal, RunError, SceneError};
pub use integrator::{Engine, EnergyTerms};
pub use contact::PairForce;
pub use isa::Isa;
pub use neighbor::{NeighborList, PairHistory};
pub use profile::{Stage, StageTimer, StageTimes};
pub use program::{Frame, Run};
pub use packing::{engine_from_packing, packing_key, prepare, Packing};

pub use plan::{preflight, Plan, Preflight};
pub use scene::{Scene, Stiffness};
pub use sink::{CsvSink, Flow, NullSink, Sample, SignalBuffer, Sink, Tee, SIGNAL_HEADER};
pub use world::{Disk, DiskKind, World};

use serde::{Deserialize, Serialize};

/// The largest overlap of two disks a run accepts, in diameters: d/4. Beyond it the contact law
/// (eq. 1) is far outside its small-overlap validity, so the pre-flight refuses a scene whose static
/// overlap would exceed it ([`Refusal`]) and the guard stops a run that reaches it
/// ([`RunError::Overlap`]).
pub const OVERLAP_LIMIT_D: f64 = 0.25;

/// Engine version: part of every packing key and cell hash, so a new engine never reuses old results.
/// The `+nN` suffix is bumped whenever a change alters the numbers a run produces.
pub const ENGINE_VERSION: &str = concat!("slipmap-engine ", env!("CARGO_PKG_VERSION"), "+n5");

/// What a shear run did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Shear steps taken.
    pub steps: u64,
    /// Simulated shear time (s).
    pub sim_time_s: f64,
    /// True when the sink stopped the run before the planned steps.
    pub stopped_early: bool,
    /// Largest overlap seen during the shear (d).
    pub max_overlap_d: f64,
    /// Neighbour-list rebuilds during the shear.
    pub neighbor_builds: u64,
}

/// Shear `packing` as `plan` says, pushing rows into `sink`.
///
/// The sink is a trait object: it is called once per output row, not per pair, and the step's
/// every model × instruction-set build is then compiled once, in this crate, not again for
/// each sink type of each caller.
pub fn shear(plan: &Plan, packing: &Packing, sink: &mut dyn Sink) -> Result<Outcome, RunError> {
    let mut engine = engine_from_packing(plan, packing)?;
    shear_engine(plan, &mut engine, sink)
}

/// Shear an engine already at the start of the drive (see [`engine_from_packing`]).
pub fn shear_engine(plan: &Plan, engine: &mut Engine, sink: &mut dyn Sink) -> Result<Outcome, RunError> {
    shear_observed(plan, engine, sink, 0, &mut |_| {}, None)
}

/// [`shear_engine`], also showing the state to `observer` at the start and every `frame_every`
/// steps (rounded up to whole output intervals; 0 = never), e.g. to write trajectory frames, and
/// adding each stage's seconds to `profile` when given.
pub fn shear_observed(
    plan: &Plan,
    engine: &mut Engine,
    sink: &mut dyn Sink,
    frame_every: u64,
    observer: &mut dyn FnMut(&Frame<'_>),
    profile: Option<&mut StageTimer>,
) -> Result<Outcome, RunError> {
    let pf = &plan.preflight;
    let io = |e: std::io::Error| RunError::Sink { reason: e.to_string() };
    sink.begin(pf.dt_s, pf.sample_every, pf.shear_steps).map_err(io)?;
    engine.reset_max_overlap();
    let builds0 = engine.neighbors().builds();
    let mut show = |f: &Frame<'_>| {
        observer(f);
        Flow::Continue
    };
    // Chunks of whole output intervals give the same trajectory and rows as one chunk.
    let run = Run {
        steps: pf.shear_steps,
        sample_every: pf.sample_every,
        chunk: frame_every.div_ceil(pf.sample_every.max(1)) * pf.sample_every,
        between: if frame_every == 0 { None } else { Some(&mut show) },
        profile,
    };
    let steps = engine.run_scene(&plan.shear_model(), run, sink)?;
    sink.finish().map_err(io)?;
    Ok(Outcome {
        steps,
        sim_time_s: steps as f64 * pf.dt_s,
        stopped_early: steps < pf.shear_steps,
        max_overlap_d: engine.max_overlap(),
        neighbor_builds: engine.neighbors().builds() - builds0,
    })
}

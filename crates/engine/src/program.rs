//! The one entry point that runs a scene's model: [`Engine::run_scene`].
//!
//! A [`ModelSpec`] becomes concrete effect types once (`law::dispatch`), and the step
//! is monomorphised over them; what the run does around the steps — how many, in what chunks,
//! what looks at the state between chunks, whether the stages are timed — is the [`Run`], plain
//! data and closures. The sink stays a trait object (`&mut dyn Sink`): it is called once per
//! output row, not per pair, so each model is compiled once, not once per sink type.

use crate::contact::PairForce;
use crate::error::RunError;
use crate::integrator::Engine;
use crate::law::{dispatch, Cohesion, ContactLaw, Drive, Friction, Gravity, Model, ModelSpec, ModelVisitor, Rotation};
use crate::profile::{NoTimer, StageTimer, Timer};
use crate::sink::{Flow, Sink};

/// The state between two chunks of a run, as [`Run::between`] sees it.
pub struct Frame<'a> {
    /// The engine after `steps` steps of this run.
    pub engine: &'a Engine,
    /// Steps taken so far in this run.
    pub steps: u64,
    contact_forces: &'a dyn Fn() -> Result<Vec<PairForce>, RunError>,
}

impl Frame<'_> {
    /// Every interacting pair's force now, under the run's own model ([`Engine::contact_forces`]).
    pub fn contact_forces(&self) -> Result<Vec<PairForce>, RunError> {
        (self.contact_forces)()
    }
}

/// What a run does around its steps.
pub struct Run<'a> {
    /// Steps to take (fewer if the sink or `between` stops the run).
    pub steps: u64,
    /// A row to the sink every this many steps (`u64::MAX`: never).
    pub sample_every: u64,
    /// The run goes in chunks of this many steps (0: one chunk); `between` sees the state at the
    /// start and after every chunk, and stops the run by returning [`Flow::Stop`]. A chunk that is
    /// a whole number of output intervals leaves the rows as one chunk would.
    pub chunk: u64,
    pub between: Option<&'a mut dyn FnMut(&Frame<'_>) -> Flow>,
    /// Seconds per stage are added here when given (`slipmap run --profile`); without it the
    /// step has no timer calls.
    pub profile: Option<&'a mut StageTimer>,
}

impl<'a> Run<'a> {
    /// `steps` steps without output, one chunk, untimed.
    pub fn steps(steps: u64) -> Run<'a> {
        Run { steps, sample_every: u64::MAX, chunk: 0, between: None, profile: None }
    }
}

impl Engine {
    /// Run the model `spec` describes as `run` says, pushing rows into `sink`; returns the steps
    /// taken.
    ///
    /// Each call is a new stage of the engine's history: the neighbour list is rebuilt and the
    /// forces evaluated under `spec` before the first step (the model may differ from the last
    /// call's), and then the run continues from step to step across its chunks.
    pub fn run_scene(&mut self, spec: &ModelSpec, run: Run<'_>, sink: &mut dyn Sink) -> Result<u64, RunError> {
        self.mark_forces_stale();
        dispatch(spec, Pass { engine: self, job: Job::Run(run, sink) })
    }

    /// Every force at the current positions under `spec`, without a step (the list rebuilt only
    /// if a disk moved more than skin/2, as within a step): the contact-kernel benchmark's unit.
    pub fn evaluate_forces_of(&mut self, spec: &ModelSpec) -> Result<(), RunError> {
        dispatch(spec, Pass { engine: self, job: Job::Forces }).map(|_| ())
    }
}

/// What a pass does with the engine once the model is concrete.
enum Job<'r, 's> {
    Run(Run<'r>, &'s mut dyn Sink),
    Forces,
}

/// The only model visitor: one pass of `job` over the engine.
struct Pass<'a, 'r, 's> {
    engine: &'a mut Engine,
    job: Job<'r, 's>,
}

impl ModelVisitor for Pass<'_, '_, '_> {
    type Out = Result<u64, RunError>;
    fn visit<L: ContactLaw, F: Friction, C: Cohesion, R: Rotation, G: Gravity, D: Drive>(
        self,
        m: Model<L, F, C, R, G, D>,
    ) -> Self::Out {
        let engine = self.engine;
        match self.job {
            Job::Forces => engine.evaluate_forces(&m).map(|_| 0),
            Job::Run(run, sink) => match run.profile {
                Some(timer) => chunks(engine, &m, run.steps, run.sample_every, run.chunk, run.between, sink, timer),
                None => chunks(engine, &m, run.steps, run.sample_every, run.chunk, run.between, sink, &mut NoTimer),
            },
        }
    }
}

/// The run's chunks; an unwatched run makes at least one call of the step loop (so a stage of
/// 0 steps still evaluates the forces, as every stage of the preparation always has).
#[allow(clippy::too_many_arguments)]
fn chunks<L, F, C, R, G, D, T>(
    engine: &mut Engine,
    m: &Model<L, F, C, R, G, D>,
    steps: u64,
    sample_every: u64,
    chunk: u64,
    mut between: Option<&mut dyn FnMut(&Frame<'_>) -> Flow>,
    sink: &mut dyn Sink,
    timer: &mut T,
) -> Result<u64, RunError>
where
    L: ContactLaw,
    F: Friction,
    C: Cohesion,
    R: Rotation,
    G: Gravity,
    D: Drive,
    T: Timer,
{
    let watched = between.is_some();
    let mut show = |engine: &Engine, steps: u64| -> Flow {
        match between.as_mut() {
            Some(f) => {
                let forces = || engine.contact_forces(m);
                f(&Frame { engine, steps, contact_forces: &forces })
            }
            None => Flow::Continue,
        }
    };
    let chunk = if chunk == 0 { steps } else { chunk };
    // A watched run of 0 steps is only looked at, not evaluated (a shear's first frame under
    // `--steps 0`, a lowering with no room to go).
    if show(engine, 0) == Flow::Stop || (watched && steps == 0) {
        return Ok(0);
    }
    let mut done = 0;
    loop {
        let n = chunk.min(steps - done);
        let taken = engine.run_timed(m, n, sample_every, sink, timer)?;
        done += taken;
        if show(engine, done) == Flow::Stop || taken < n || done >= steps {
            return Ok(done);
        }
    }
}

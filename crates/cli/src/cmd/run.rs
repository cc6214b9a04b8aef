//! `slipmap run`: prepare a packing and shear it; DIR/signal.csv and DIR/run.json.

use std::fs;
use std::io::{BufWriter, IsTerminal};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::anyhow;
use clap::Args;
use indicatif::{ProgressBar, ProgressState, ProgressStyle};
use serde::Serialize;
use slipmap_engine::{
    engine_from_packing, packing_key, prepare, shear_observed, CsvSink, Flow, Frame, Packing, Plan, Sample, Scene, Sink, Stage, StageTimer,
    StageTimes, Tee, ENGINE_VERSION,
};

use crate::scene_args::SceneArgs;
use crate::{input_error, Failure};

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output folder: signal.csv and run.json are written there (created if missing). The files a
    /// previous run left there (signal.csv, run.json, frames.xyz, snapshot.png, a .partial
    /// signal) are removed first, so none can be mistaken for this run's.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Reuse prepared packings from this folder (keyed by the scene without its drive).
    #[arg(long, value_name = "DIR")]
    pub packing_cache: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Write DIR/frames.xyz (extended XYZ, opens in OVITO) every N steps: each disk's position,
    /// velocity, radius, angular velocity, force (dyn), torque (dyn cm) and contact count.
    #[arg(long, value_name = "N")]
    pub dump_every: Option<u64>,
    /// With --dump-every: also write DIR/contacts.dump (LAMMPS "dump local" text, one frame per
    /// frames.xyz frame): every interacting pair's ids, normal and tangential force (dyn), force
    /// on the first disk (dyn) and branch vector (cm), for force chains in OVITO or a script.
    #[arg(long)]
    pub dump_contacts: bool,

    /// Write DIR/snapshot.png: the cell at the end of the run with its force chains.
    #[arg(long)]
    pub snapshot: bool,
    /// Time the shear's stages (half kick, drift, neighbour rebuild, clearing forces, contacts,
    /// walls and body forces, cover and drive, output) and write them as `stages` in run.json:
    /// seconds per stage, their total, and ns per disk-step. The signal is the same, to the byte.
    #[arg(long)]
    pub profile: bool,
    /// Threads inside this run's pair kernel (count, >= 1). The signal is the same, to the byte,
    /// whatever N; more than one pays only on cells of thousands of disks (README, "Threads
    /// inside one cell"). The preparation runs on one.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub threads: usize,
}

/// A plan estimated above this (s on one core) is run, but with a warning naming its cost.
pub const COST_WARNING_S: f64 = 86400.0;

/// Warn (on stderr) when a plan's estimated cost is above a day.
pub fn warn_cost(what: &str, estimated_wall_s: f64) {
    if estimated_wall_s > COST_WARNING_S {
        eprintln!(
            "warning: {what} is estimated at {:.0} s ({:.1} days) on one core, more than a day",
            estimated_wall_s,
            estimated_wall_s / 86400.0
        );
    }
}

/// What `run` writes into its folder; a rerun removes them all first.
const RUN_PRODUCTS: [&str; 6] = ["signal.csv", "signal.csv.partial", "run.json", "frames.xyz", "contacts.dump", "snapshot.png"];

/// How a run's shear ended, as run.json says it.
#[derive(Clone, Copy, Serialize)]
#[serde(rename_all = "lowercase")]
enum ShearStatus {
    /// The planned steps all ran.
    Complete,
    /// The guard stopped it (`error` says why); the signal so far is left as signal.csv.partial.
    Failed,
}

/// `run.json`: everything needed to know what made `signal.csv`.
#[derive(Serialize)]
struct RunRecord<'a> {
    status: ShearStatus,
    /// Who made this and how (as LAMMPS' log): command line, start time, version, commit, CPU.
    provenance: &'a crate::provenance::Provenance,
    error: Option<String>,
    engine_version: &'a str,
    seed: u64,
    scene: &'a Scene,
    preflight: &'a slipmap_engine::Preflight,
    packing_key: String,
    packing_from_cache: bool,
    prepare_wall_s: f64,
    shear_steps: u64,
    shear_sim_time_s: f64,
    shear_wall_s: f64,
    steps_per_s: f64,
    particle_steps_per_s: f64,
    neighbor_builds: u64,
    /// Threads of the shear's pair kernel (`--threads`).
    threads: usize,
    max_overlap_prepare_d: f64,
    max_overlap_shear_d: f64,
    /// With --profile: where the shear's time went.
    #[serde(skip_serializing_if = "Option::is_none")]
    stages: Option<StageProfile>,
}

/// Seconds per stage of the shear (`--profile`), their total (s) and the cost per disk-step (ns).
#[derive(Serialize)]
struct StageProfile {
    #[serde(flatten)]
    seconds: StageTimes,
    total_s: f64,
    ns_per_disk_step: f64,
}

impl StageProfile {
    fn new(seconds: StageTimes, steps: u64, disks: usize) -> StageProfile {
        let total_s = seconds.total();
        StageProfile { seconds, total_s, ns_per_disk_step: total_s * 1e9 / (steps as f64 * disks as f64).max(1.0) }
    }
}

pub fn run(a: RunArgs) -> Result<(), Failure> {
    let provenance = crate::provenance::Provenance::now();
    let scene = a.scene.scene()?;
    let plan = Plan::new(&scene, a.scene.steps).map_err(input_error)?;
    if a.dump_every == Some(0) {
        return Err(input_error(anyhow!("--dump-every 0: expected a number of steps >= 1")));
    }
    if a.threads == 0 {
        return Err(input_error(anyhow!("--threads 0: expected a number of threads >= 1")));
    }
    if a.dump_contacts && a.dump_every.is_none() {
        return Err(input_error(anyhow!("--dump-contacts: the contacts are dumped with the frames; add --dump-every N (steps)")));
    }
    // Where the output goes is checked before anything runs: a bad place is bad input (exit 2).
    let place = |e: std::io::Error, what: &Path| input_error(anyhow!("--out {}: cannot write {}: {e}", a.out.display(), what.display()));
    let _lock = crate::lock_folder(&a.out)?;
    let signal_path = a.out.join("signal.csv");
    let partial = a.out.join("signal.csv.partial");
    let run_json = a.out.join("run.json");
    // A previous run's files must not be mistaken for this one's.
    let mut removed = Vec::new();
    for name in RUN_PRODUCTS {
        let p = a.out.join(name);
        if p.exists() {
            fs::remove_file(&p).map_err(|e| place(e, &p))?;
            removed.push(name);
        }
    }
    if !removed.is_empty() && !a.quiet {
        eprintln!("{}: removed the previous run's {}", a.out.display(), removed.join(", "));
    }
    let file = fs::File::create(&partial).map_err(|e| place(e, &partial))?;
    warn_cost("this run", plan.preflight.estimated_wall_s);
    let show = !a.quiet && std::io::stderr().is_terminal();

    let t0 = Instant::now();
    let preparing = Progress::preparing(show, &plan);
    let (packing, from_cache) = packing_for(&plan, a.packing_cache.as_deref())?;
    preparing.finish_and_clear();
    let prepare_wall = t0.elapsed().as_secs_f64();

    let mut csv = CsvSink::new(BufWriter::new(file));
    let mut progress = Progress::new(show, plan.preflight.shear_steps, plan.preflight.dt_s);
    let mut engine = engine_from_packing(&plan, &packing)?;
    engine.set_threads(a.threads)?;
    let create = |name: &str| -> Result<BufWriter<fs::File>, Failure> {
        let p = a.out.join(name);
        Ok(BufWriter::new(fs::File::create(&p).map_err(|e| place(e, &p))?))
    };
    let mut frames = a.dump_every.map(|_| create("frames.xyz")).transpose()?;
    let mut contacts = if a.dump_contacts { Some(create("contacts.dump")?) } else { None };
    let (mut frame_error, mut contact_error) = (None, None);
    let mut observer = |frame: &Frame<'_>| {
        let e = frame.engine;
        if let Some(f) = frames.as_mut() {
            if let Err(err) = crate::frames::write_xyz_frame(f, e) {
                frame_error.get_or_insert(err);
            }
        }
        if let Some(f) = contacts.as_mut() {
            // The engine's own pair kernel reports the forces (no force law here).
            let written = frame
                .contact_forces()
                .map_err(std::io::Error::other)
                .and_then(|pairs| crate::frames::write_contact_frame(f, e, &pairs));
            if let Err(err) = written {
                contact_error.get_or_insert(err);
            }
        }
    };
    let mut timer = a.profile.then(StageTimer::default);
    let t1 = Instant::now();
    let result = shear_observed(
        &plan,
        &mut engine,
        &mut Tee(&mut csv, &mut progress),
        a.dump_every.unwrap_or(0),
        &mut observer,
        timer.as_mut(),
    );
    if let Some(err) = frame_error {
        return Err(anyhow!(err).context("cannot write frames.xyz").into());
    }
    if let Some(err) = contact_error {
        return Err(anyhow!(err).context("cannot write contacts.dump").into());
    }
    drop(frames);
    drop(contacts);
    if a.snapshot {
        let origin = match (&a.scene.scene, &a.scene.preset) {
            (Some(f), _) => format!("scene {}", f.display()),
            (None, p) => format!("preset {}", p.as_deref().unwrap_or("paper")),
        };
        let title = format!(
            "t = {:.3} s of shear, K_c = {} g/s², V = {} d/s, {origin}",
            engine.time(),
            scene.drive.kc_g_s2,
            scene.drive.rate_d_s
        );
        slipmap_plot::snapshot::snapshot_png(&a.out.join("snapshot.png"), engine.world(), plan.preflight.kn_g_s2, &title)?;
    }
    let shear_wall = t1.elapsed().as_secs_f64();
    progress.bar.finish_and_clear();
    drop(csv);

    let (steps, builds, ov, status, error) = match &result {
        Ok(o) => (o.steps, o.neighbor_builds, o.max_overlap_d, ShearStatus::Complete, None),
        Err(e) => (engine.step_number(), 0, engine.max_overlap(), ShearStatus::Failed, Some(e.to_string())),
    };
    let record = RunRecord {
        status,
        provenance: &provenance,
        error,
        engine_version: ENGINE_VERSION,
        seed: scene.packing.seed,
        scene: &scene,
        preflight: &plan.preflight,
        packing_key: packing_key(&scene),
        packing_from_cache: from_cache,
        prepare_wall_s: prepare_wall,
        shear_steps: steps,
        shear_sim_time_s: steps as f64 * plan.preflight.dt_s,
        shear_wall_s: shear_wall,
        steps_per_s: steps as f64 / shear_wall.max(1e-9),
        particle_steps_per_s: (steps as f64 * plan.disks() as f64) / shear_wall.max(1e-9),
        neighbor_builds: builds,
        threads: a.threads,
        max_overlap_prepare_d: packing.max_overlap_d,
        max_overlap_shear_d: ov,
        stages: timer.map(|t| StageProfile::new(t.times, steps, plan.disks())),
    };
    match result {
        Ok(_) => {
            fs::rename(&partial, &signal_path)?;
            slipmap_sweep::atomic::write_atomic(&run_json, &serde_json::to_vec_pretty(&record)?)?;
            if !a.quiet {
                eprintln!(
                    "{}: {} steps ({:.3} s simulated) in {:.2} s, {:.3e} particle-steps/s",
                    signal_path.display(),
                    steps,
                    record.shear_sim_time_s,
                    shear_wall,
                    record.particle_steps_per_s
                );
                if let Some(p) = &record.stages {
                    let share = |s: Stage| 100.0 * p.seconds.get(s) / p.total_s.max(1e-12);
                    let parts: Vec<String> = Stage::ALL.iter().map(|&s| format!("{s:?} {:.1} %", share(s))).collect();
                    eprintln!("stages: {:.1} ns per disk-step; {}", p.ns_per_disk_step, parts.join(", "));
                }
            }
            Ok(())
        }
        Err(e) => {
            // The partial signal stays under its .partial name; run.json says the run failed.
            slipmap_sweep::atomic::write_atomic(&run_json, &serde_json::to_vec_pretty(&record)?)?;
            Err(anyhow!(e).context(format!("run stopped; partial signal left in {}", partial.display())).into())
        }
    }
}

/// The packing of `plan`: from the cache when it holds it, else prepared (and cached).
fn packing_for(plan: &Plan, cache: Option<&Path>) -> Result<(Packing, bool), Failure> {
    let key = packing_key(&plan.scene);
    if let Some(dir) = cache {
        let path = dir.join(format!("packing-{key}.json"));
        if let Ok(bytes) = fs::read(&path) {
            match serde_json::from_slice::<Packing>(&bytes) {
                Ok(p) if p.key == key => return Ok((p, true)),
                _ => eprintln!("warning: {} is unreadable or stale; preparing again", path.display()),
            }
        }
        let p = prepare(plan)?;
        fs::create_dir_all(dir)?;
        slipmap_sweep::atomic::write_atomic(&path, &serde_json::to_vec(&p)?)?;
        return Ok((p, false));
    }
    Ok((prepare(plan)?, false))
}

/// Progress bar on stderr: simulated time, steps, steps/s, ETA.
struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// A spinner while the packing is prepared (the engine reports nothing until it is done): the
    /// preparation's steps, its estimated cost and the time spent so far.
    fn preparing(show: bool, plan: &Plan) -> ProgressBar {
        if !show {
            return ProgressBar::hidden();
        }
        let pf = &plan.preflight;
        let est = pf.disks as f64 * pf.prepare_steps as f64 / slipmap_engine::plan::REFERENCE_THROUGHPUT;
        let bar = ProgressBar::new_spinner();
        bar.set_style(ProgressStyle::with_template("{spinner} {msg}, {elapsed} so far").expect("valid template"));
        bar.set_message(format!("preparing the packing: {} steps, est. {est:.1} s", pf.prepare_steps));
        bar.enable_steady_tick(std::time::Duration::from_millis(200));
        bar
    }

    /// The shear's bar, made when the shear starts so that its rate and ETA count shear steps only.
    fn new(show: bool, steps: u64, dt: f64) -> Progress {
        let bar = if show { ProgressBar::new(steps) } else { ProgressBar::hidden() };
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {msg} | {human_pos}/{human_len} steps | {rate} | ETA {eta}")
                .expect("valid template")
                .with_key("rate", |s: &ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{:.0} steps/s", s.per_sec());
                })
                .progress_chars("=> "),
        );
        bar.set_message(format!("t = 0 / {:.2} s", steps as f64 * dt));
        Progress { bar }
    }
}
impl Sink for Progress {
    fn record(&mut self, s: &Sample) -> std::io::Result<Flow> {
        if s.step % 2000 < 50 {
            self.bar.set_position(s.step);
            let total = self.bar.length().unwrap_or(0) as f64 * (s.t_s / s.step.max(1) as f64);
            self.bar.set_message(format!("t = {:.2} / {:.2} s", s.t_s, total));
        }
        Ok(Flow::Continue)
    }
}


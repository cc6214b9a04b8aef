//! `slipmap run`, `preflight`, `preset`, `export-lammps`.

use std::fs;
use std::io::{BufWriter, IsTerminal};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, Context};
use clap::Args;
use indicatif::{ProgressBar, ProgressState, ProgressStyle};
use serde::Serialize;
use slipmap_engine::scene::{LawKind, Protocol, PRESETS};
use slipmap_engine::{
    engine_from_packing, packing_key, prepare, shear_observed, CsvSink, Flow, Packing, Plan, Sample, Scene, Sink,
    Stiffness, Tee, ENGINE_VERSION,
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
}

#[derive(Args, Debug)]
pub struct PreflightArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct PresetArgs {
    /// paper, paper-literal or anchor.
    pub name: String,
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

#[derive(Args, Debug)]
pub struct ExportArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Where to write the LAMMPS input.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// `run.json`: everything needed to know what made `signal.csv`.
#[derive(Serialize)]
struct RunRecord<'a> {
    status: &'a str,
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
    max_overlap_prepare_d: f64,
    max_overlap_shear_d: f64,
}

pub fn run(a: RunArgs) -> Result<(), Failure> {
    let provenance = crate::provenance::Provenance::now();
    let scene = a.scene.scene()?;
    let plan = Plan::new(&scene, a.scene.steps).map_err(input_error)?;
    if a.dump_every == Some(0) {
        return Err(input_error(anyhow!("--dump-every 0: expected a number of steps >= 1")));
    }
    if a.dump_contacts && a.dump_every.is_none() {
        return Err(input_error(anyhow!("--dump-contacts: the contacts are dumped with the frames; add --dump-every N (steps)")));
    }
    // Where the output goes is checked before anything runs: a bad place is bad input (exit 2).
    let place = |e: std::io::Error, what: &Path| input_error(anyhow!("--out {}: cannot write {}: {e}", a.out.display(), what.display()));
    let _lock = crate::lock::lock_folder(&a.out)?;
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
    let create = |name: &str| -> Result<BufWriter<fs::File>, Failure> {
        let p = a.out.join(name);
        Ok(BufWriter::new(fs::File::create(&p).map_err(|e| place(e, &p))?))
    };
    let mut frames = a.dump_every.map(|_| create("frames.xyz")).transpose()?;
    let mut contacts = if a.dump_contacts { Some(create("contacts.dump")?) } else { None };
    let (mut frame_error, mut contact_error) = (None, None);
    let mut observer = |e: &slipmap_engine::Engine| {
        if let Some(f) = frames.as_mut() {
            if let Err(err) = crate::frames::write_xyz_frame(f, e) {
                frame_error.get_or_insert(err);
            }
        }
        if let Some(f) = contacts.as_mut() {
            // The engine's own pair kernel reports the forces (no force law here).
            let written = slipmap_engine::contact_forces(&plan, e)
                .map_err(std::io::Error::other)
                .and_then(|pairs| crate::frames::write_contact_frame(f, e, &pairs));
            if let Err(err) = written {
                contact_error.get_or_insert(err);
            }
        }
    };
    let t1 = Instant::now();
    let result = shear_observed(
        &plan,
        &mut engine,
        &mut Tee(&mut csv, &mut progress),
        a.dump_every.unwrap_or(0),
        &mut observer,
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
        crate::frames::snapshot_png(&a.out.join("snapshot.png"), &engine.world, plan.preflight.kn_g_s2, &title)?;
    }
    let shear_wall = t1.elapsed().as_secs_f64();
    progress.bar.finish_and_clear();
    drop(csv);

    let (steps, builds, ov, status, error) = match &result {
        Ok(o) => (o.steps, o.neighbor_builds, o.max_overlap_d, "complete", None),
        Err(e) => (engine.step, 0, engine.max_overlap, "failed", Some(e.to_string())),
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
        max_overlap_prepare_d: packing.max_overlap_d,
        max_overlap_shear_d: ov,
    };
    match result {
        Ok(_) => {
            fs::rename(&partial, &signal_path)?;
            crate::atomic::write_atomic(&run_json, &serde_json::to_vec_pretty(&record)?)?;
            if !a.quiet {
                eprintln!(
                    "{}: {} steps ({:.3} s simulated) in {:.2} s, {:.3e} particle-steps/s",
                    signal_path.display(),
                    steps,
                    record.shear_sim_time_s,
                    shear_wall,
                    record.particle_steps_per_s
                );
            }
            Ok(())
        }
        Err(e) => {
            // The partial signal stays under its .partial name; run.json says the run failed.
            crate::atomic::write_atomic(&run_json, &serde_json::to_vec_pretty(&record)?)?;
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
        crate::atomic::write_atomic(&path, &serde_json::to_vec(&p)?)?;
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

pub fn preflight(a: PreflightArgs) -> Result<(), Failure> {
    let scene = a.scene.scene()?;
    let pf = slipmap_engine::preflight(&scene, a.scene.steps);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&pf)?);
    } else {
        print!("{}", pf.to_text());
    }
    match pf.refusal {
        Some(r) => Err(input_error(r)),
        None => {
            warn_cost("this plan", pf.estimated_wall_s);
            Ok(())
        }
    }
}

pub fn preset(a: PresetArgs) -> Result<(), Failure> {
    let scene = Scene::preset(&a.name).map_err(input_error)?;
    print!("{}", commented_preset(&a.name, &scene));
    Ok(())
}

/// The reference scene file (`presets/paper.toml`: every key with its unit and meaning) with the
/// values of preset `name`; a key where it differs from `paper` says so. Complete: it parses back
/// to the same scene.
fn commented_preset(name: &str, scene: &Scene) -> String {
    let text = |n: &str| PRESETS.iter().find(|(p, _)| *p == n).map(|(_, t)| *t).unwrap_or("");
    let resolved = toml::Value::try_from(scene).expect("a scene always serialises");
    let mut out = format!(
        "# slipmap scene: the `{name}` preset, every key resolved (`slipmap preset {name}`).\n\
         # Save it, edit it and run it with `slipmap run --scene FILE`.\n"
    );
    if name != "paper" {
        out += "#\n";
        for line in text(name).lines().take_while(|l| l.starts_with('#')) {
            out += line;
            out += "\n";
        }
    }
    out += "#\n";
    let mut section: Vec<String> = Vec::new();
    for line in text("paper").lines() {
        let body = line.split('#').next().unwrap_or("").trim();
        if let Some(head) = body.strip_prefix('[').and_then(|b| b.strip_suffix(']')) {
            section = head.split('.').map(String::from).collect();
        } else if let Some((key, value)) = body.split_once('=') {
            let key = key.trim();
            let here = section.iter().chain(std::iter::once(&key.to_string())).try_fold(&resolved, |v, k| v.get(k.as_str()));
            let reference: Option<toml::Value> =
                format!("x = {}", value.trim()).parse::<toml::Table>().ok().and_then(|mut t| t.remove("x"));
            if let (Some(here), Some(reference)) = (here, reference) {
                let num = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
                let same = match (num(here), num(&reference)) {
                    (Some(a), Some(b)) => a == b,
                    _ => *here == reference,
                };
                if !same {
                    // Keep the comment in its column: pad the new value to the old value's width.
                    let (before, comment) = line.split_once('#').unwrap_or((line, ""));
                    let width = before.len().saturating_sub(key.len() + 3);
                    let v = here.to_string();
                    out += &format!("{key} = {v:<width$}#{comment} [`{name}`; paper: {}]\n", value.trim());
                    continue;
                }
            }
        }
        out += line;
        out += "\n";
    }
    out
}

/// The LAMMPS twin, kept in the repository; `export-lammps` sets its variables from a scene.
const SHEARCELL_IN: &str = include_str!("../../../scripts/lammps/shearcell.in");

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_prints_as_a_commented_file_that_reads_back_to_itself() {
        for (name, _) in PRESETS {
            let scene = Scene::preset(name).unwrap();
            let text = commented_preset(name, &scene);
            let back = Scene::from_toml_str(&text, "printed preset").unwrap();
            assert_eq!(back, scene, "{name}:\n{text}");
            // Units and meanings travel with it: the reference file's comments are all there.
            assert!(text.contains("# g/s^2; cover spring stiffness K_c"), "{name}");
            assert!(text.lines().filter(|l| l.contains('=') && !l.starts_with('#')).all(|l| l.contains('#')), "{name}:\n{text}");
        }
        let anchor = commented_preset("anchor", &Scene::preset("anchor").unwrap());
        assert!(anchor.contains("law = \"hooke\""), "{anchor}");
        assert!(anchor.contains("[`anchor`; paper: \"paper\"]"), "{anchor}");
    }
}

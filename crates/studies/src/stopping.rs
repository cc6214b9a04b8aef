//! The stopping study (`slipmap stopping`): how long must a run be before its label stops changing?
//!
//! Cells of the built-in sweeps that showed each region in the quick diagrams are run long
//! (`--cycles` expected stick-slip cycles, within `--min-duration`…`--max-duration` s) for many
//! seeds, through the sweep runner (so the study resumes when killed). Each signal is replayed
//! through the streaming classifier exactly as a sweep feeds it. Per run: the label after the
//! whole long run (the reference), and how many cycles it took before the streaming label stopped
//! changing. Then a stopping rule ([`HoldRule`]: stop once a sure label has held for S_r cycles)
//! is calibrated per region on the odd seeds and scored on the even seeds against fixed-length
//! runs and the earlier rule (three agreeing evaluations after a third of the plan).
//! Writes `OUT/stopping.{json,md,png}` and the long runs' cells under `OUT/<sweep>/`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use slipmap_classify::{Region, Streaming, Thresholds};
use slipmap_engine::Stiffness;

use slipmap_sweep::cell::read_cell_rows;
use slipmap_sweep::runner::{run_cells, Progress};
use slipmap_sweep::sweep_plan::run_length;
use slipmap_sweep::{Cell, Fidelity, GridOverride, HoldRule, Labeller, Store, SweepFile, SweepPlan, BUILTIN};

use crate::StudyError;

/// What the study runs.
#[derive(Clone, Debug)]
pub struct StoppingOptions {
    /// Output folder (the long runs' cells are kept there, so a rerun resumes).
    pub out: PathBuf,
    /// Seeds per cell (odd seeds calibrate the rule, even seeds score it).
    pub seeds: u64,
    /// Expected stick-slip cycles of the long reference runs.
    pub cycles: f64,
    /// Lower bound on the long runs' simulated shear time (s).
    pub min_duration: f64,
    /// Upper bound on the long runs' simulated shear time (s).
    pub max_duration: f64,
    /// Cells run in parallel.
    pub jobs: usize,
}

/// (sweep, K_c g/s² or ∞, rate d/s): cells whose label in the quick diagrams of the earlier rule
/// (cells/1) was each of I–V somewhere; the comment gives that label.
const LONG_RUN_CELLS: [(&str, Option<f64>, f64); 10] = [
    ("fig1", Some(10.0), 2.0),  // II
    ("fig1", Some(1.0), 5.0),   // II
    ("fig1", Some(10.0), 0.2),  // III
    ("fig1", None, 20.0),       // III
    ("fig1", None, 0.5),        // IV
    ("fig1", None, 50.0),       // I
    ("fig2", None, 5.0),        // I
    ("fig2", Some(1.0), 20.0),  // V
    ("fig2", Some(10.0), 5.0),  // V
    ("fig4", None, 0.5),        // III
];

/// Holds tried per region (expected cycles).
const CANDIDATES: [f64; 9] = [0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0];
/// A hold is accepted for a region when at most this fraction of the calibration stops it makes
/// disagree with the long run's label, over at least `MIN_STOPS` stops.
const MAX_WRONG: f64 = 0.1;
const MIN_STOPS: usize = 3;

/// One long run: its signal and the plan numbers a sweep would use for it.
struct Run {
    sweep: String,
    kc: Stiffness,
    rate: f64,
    seed: u64,
    cycle_s: f64,
    row_dt_s: f64,
    t: Vec<f64>,
    f: Vec<f64>,
    /// (discard, end) of the long run, of a quick cell and of a full cell (s).
    long: (f64, f64),
    quick: (f64, f64),
    full: (f64, f64),
}

/// The (discard, end) of a run's window (s).
type Window = fn(&Run) -> (f64, f64);

/// Where a replay stopped and with which label.
#[derive(Clone, Copy, Debug)]
struct Replay {
    region: Region,
    end_s: f64,
    /// The rule stopped it (rather than the window's end).
    stopped: bool,
}

enum Rule<'a> {
    Fixed,
    /// The earlier sweeps' rule: settled (three sure, agreeing evaluations) after a third of the plan.
    Settled,
    Hold(&'a HoldRule),
}

/// Feed the samples with from < t ≤ to into a streaming classifier as the runner does, stopping
/// where `rule` says; returns the label there and the evaluations (t, region, confidence).
fn replay(run: &Run, (from, to): (f64, f64), rule: &Rule) -> (Replay, Vec<(f64, Region, f64)>) {
    let mut st = Streaming::new(Thresholds::default());
    let mut times = Vec::new();
    let min_t = from + (to - from) / 3.0;
    let mut stopped = false;
    for (&t, &f) in run.t.iter().zip(&run.f) {
        if t <= from {
            continue;
        }
        if t > to + 1e-9 {
            break;
        }
        times.push(t);
        if !st.push(t, f) {
            continue;
        }
        let stop = match rule {
            Rule::Fixed => false,
            Rule::Settled => t >= min_t && st.settled().is_some(),
            Rule::Hold(h) => h.stops(st.held(), run.row_dt_s, run.cycle_s),
        };
        if stop {
            stopped = true;
            break;
        }
    }
    let evals = st.history().iter().map(|&(n, r, c)| (times[n - 1], r, c)).collect();
    let end_s = times.last().copied().unwrap_or(from);
    (Replay { region: st.report().region, end_s, stopped }, evals)
}

#[derive(Serialize, Deserialize)]
pub struct RunSummary {
    pub sweep: String,
    pub kc: String,
    pub rate_d_s: f64,
    pub seed: u64,
    pub cycle_s: f64,
    pub long_s: f64,
    /// The long run's label: the reference.
    pub region: Region,
    /// Expected cycles after the discarded start at which the streaming label last changed to
    /// the reference (None: only the whole run gives it).
    pub cycles_to_stable: Option<f64>,
    /// (cycles, region, confidence) at each streaming evaluation of the long run.
    pub evaluations: Vec<(f64, Region, f64)>,
}

#[derive(Serialize, Clone)]
struct Score {
    rule: String,
    window: String,
    runs: usize,
    agree: usize,
    sim_s: f64,
    fixed_sim_s: f64,
}

/// The long runs of a finished study, from `OUT/stopping.json` (to redraw its plot).
pub fn read_runs(out: &Path) -> Result<Vec<RunSummary>, StudyError> {
    let path = out.join("stopping.json");
    let v = crate::read_json(&path)?;
    serde_json::from_value(v["runs"].clone()).map_err(|e| StudyError::Invalid(format!("{}: `runs`: {e}", path.display())))
}

/// The study's results: the long runs (for the plot) and its report (also in `OUT/stopping.md`).
pub struct StoppingStudy {
    pub runs: Vec<RunSummary>,
    pub markdown: String,
}

/// Check the options (before anything is locked or run).
pub fn validate(a: &StoppingOptions) -> Result<(), StudyError> {
    let ok = a.seeds >= 2
        && a.cycles.is_finite()
        && a.cycles > 0.0
        && a.min_duration > 0.0
        && a.max_duration.is_finite()
        && a.max_duration >= a.min_duration;
    if !ok {
        return Err(StudyError::Invalid(format!(
            "expected --seeds ≥ 2, --cycles > 0, 0 < --min-duration ≤ --max-duration (s); got {} seeds, {} cycles, {}…{} s",
            a.seeds, a.cycles, a.min_duration, a.max_duration
        )));
    }
    Ok(())
}

/// Run (or resume) the study and write `OUT/stopping.{json,md}`; `tell` hears what it is doing,
/// `progress` the long runs' cells.
pub fn run(a: &StoppingOptions, tell: &dyn Fn(&str), progress: &dyn Progress) -> Result<StoppingStudy, StudyError> {
    validate(a)?;
    let runs = long_runs(a, tell, progress)?;
    // The reference label and the cycles to stability, per run.
    let summaries: Vec<RunSummary> = runs
        .iter()
        .map(|r| {
            let (out, evals) = replay(r, r.long, &Rule::Fixed);
            let cyc = |t: f64| (t - r.long.0) / r.cycle_s;
            let trailing = evals.iter().rev().take_while(|e| e.1 == out.region).count();
            RunSummary {
                sweep: r.sweep.clone(),
                kc: r.kc.to_string(),
                rate_d_s: r.rate,
                seed: r.seed,
                cycle_s: r.cycle_s,
                long_s: r.long.1,
                region: out.region,
                cycles_to_stable: (trailing > 0).then(|| cyc(evals[evals.len() - trailing].0)),
                evaluations: evals.iter().map(|&(t, g, c)| (cyc(t), g, c)).collect(),
            }
        })
        .collect();
    let truth: Vec<Region> = summaries.iter().map(|s| s.region).collect();
    let calib: Vec<usize> = (0..runs.len()).filter(|&i| runs[i].seed % 2 == 1).collect();
    let score_set: Vec<usize> = (0..runs.len()).filter(|&i| runs[i].seed % 2 == 0).collect();

    // Calibration, region by region: the first stop each hold would make in the long window.
    let mut table = Vec::new();
    let mut rule = HoldRule { cycles: [None; 5] };
    for (k, region) in Region::ALL.iter().enumerate() {
        for &s in &CANDIDATES {
            let mut only = HoldRule { cycles: [None; 5] };
            only.cycles[k] = Some(s);
            let (mut stops, mut wrong, mut at) = (0, 0, Vec::new());
            for &i in &calib {
                let (o, _) = replay(&runs[i], runs[i].long, &Rule::Hold(&only));
                if o.stopped {
                    stops += 1;
                    wrong += usize::from(truth[i] != *region);
                    at.push((o.end_s - runs[i].long.0) / runs[i].cycle_s);
                }
            }
            let accepted = stops >= MIN_STOPS && (wrong as f64) <= MAX_WRONG * stops as f64;
            if accepted && rule.cycles[k].is_none() {
                rule.cycles[k] = Some(s);
            }
            table.push(serde_json::json!({
                "region": region, "hold_cycles": s, "stops": stops, "wrong": wrong,
                "median_stop_cycles": if at.is_empty() { None } else { Some(slipmap_classify::features::median(&mut at)) },
                "accepted": accepted,
            }));
        }
    }

    // Scores on the held-out seeds, against the long runs' labels.
    let mut scores = Vec::new();
    let windows: [(&str, Window); 2] = [("quick", |r| r.quick), ("full", |r| r.full)];
    for (wname, window) in windows {
        let usable: Vec<usize> = score_set.iter().copied().filter(|&i| window(&runs[i]).1 <= runs[i].long.1 + 1e-9).collect();
        let fixed_sim: f64 = usable.iter().map(|&i| window(&runs[i]).1).sum();
        for (name, r) in [("fixed length", Rule::Fixed), ("settled after 1/3 (earlier rule)", Rule::Settled), ("hold (calibrated)", Rule::Hold(&rule))] {
            let mut sc = Score { rule: name.into(), window: wname.into(), runs: usable.len(), agree: 0, sim_s: 0.0, fixed_sim_s: fixed_sim };
            for &i in &usable {
                let (o, _) = replay(&runs[i], window(&runs[i]), &r);
                sc.agree += usize::from(o.region == truth[i]);
                sc.sim_s += o.end_s;
            }
            scores.push(sc);
        }
    }
    let json = serde_json::json!({
        "schema": "slipmap-stopping/1",
        "engine_version": slipmap_engine::ENGINE_VERSION,
        "seeds": a.seeds, "cycles": a.cycles, "min_duration_s": a.min_duration, "max_duration_s": a.max_duration,
        "max_wrong": MAX_WRONG, "min_stops": MIN_STOPS,
        "rule": rule, "calibration": table, "scores": scores, "runs": summaries,
    });
    slipmap_sweep::atomic::write_json(&a.out.join("stopping.json"), &json, "stopping.json")?;
    let markdown = markdown(a, &rule, &table, &scores, &summaries);
    slipmap_sweep::atomic::write_atomic(&a.out.join("stopping.md"), markdown.as_bytes())?;
    Ok(StoppingStudy { runs: summaries, markdown })
}

/// Run (or reuse) the long cells through the sweep runner and read their signals.
fn long_runs(a: &StoppingOptions, tell: &dyn Fn(&str), progress: &dyn Progress) -> Result<Vec<Run>, StudyError> {
    let mut runs = Vec::new();
    let mut by_sweep: BTreeMap<&str, Vec<(Option<f64>, f64)>> = BTreeMap::new();
    for (s, k, r) in LONG_RUN_CELLS {
        by_sweep.entry(s).or_default().push((k, r));
    }
    for (name, pairs) in by_sweep {
        let text = BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t).ok_or_else(|| StudyError::Run(format!("no built-in sweep {name}")))?;
        let mut file = SweepFile::from_str(text, name).map_err(slipmap_sweep::Error::from)?;
        let quick = file.fidelity.get("quick").cloned().ok_or_else(|| StudyError::Run(format!("{name}: no quick fidelity")))?;
        let full = file.fidelity.get("full").cloned().ok_or_else(|| StudyError::Run(format!("{name}: no full fidelity")))?;
        let study = Fidelity {
            cycles: a.cycles,
            min_duration_s: a.min_duration,
            max_duration_s: a.max_duration,
            seeds: a.seeds,
            early_stop: false,
            ..quick.clone()
        };
        file.fidelity.insert("stopping-study".into(), study);
        let kc = |k: Option<f64>| k.map_or(Stiffness::Infinite, Stiffness::Finite);
        let ov = GridOverride {
            kc: Some(pairs.iter().map(|p| kc(p.0)).collect()),
            rates: Some(pairs.iter().map(|p| p.1).collect()),
            seeds: Some(a.seeds),
            ..GridOverride::default()
        };
        let plan = SweepPlan::new(file, name, "stopping-study", &ov).map_err(slipmap_sweep::Error::from)?;
        let cells: Vec<&Cell> = plan.cells.iter().filter(|c| pairs.iter().any(|p| kc(p.0) == c.kc && p.1 == c.rate)).collect();
        let store = Store::new(a.out.join(name));
        tell(&format!("{name}: {} long runs", cells.len()));
        run_cells(&plan, &cells, &store, a.jobs, &Labeller::default(), progress)?;
        for c in cells {
            let csv = store.cell_csv(&c.hash);
            let rows = read_cell_rows(&csv).map_err(|source| slipmap_sweep::Error::Read { path: csv.clone(), source })?;
            let (t, f): (Vec<f64>, Vec<f64>) = rows.iter().map(|v| (v[0], v[1])).unzip();
            let bounds = |fid: &Fidelity| {
                let (duration, _, discard, _) = run_length(&c.scene, c.kc, c.rate, fid);
                (discard, duration)
            };
            let row_dt_s = if t.len() > 1 { (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64 } else { 1.0 };
            runs.push(Run {
                sweep: name.into(),
                kc: c.kc,
                rate: c.rate,
                seed: c.seed,
                cycle_s: c.cycle_s,
                row_dt_s,
                long: (c.discard_s, t.last().copied().unwrap_or(0.0)),
                quick: bounds(&quick),
                full: bounds(&full),
                t,
                f,
            });
        }
    }
    Ok(runs)
}

fn markdown(a: &StoppingOptions, rule: &HoldRule, table: &[serde_json::Value], scores: &[Score], runs: &[RunSummary]) -> String {
    let mut s = format!(
        "# How long must a run be (`slipmap stopping --seeds {} --cycles {} --min-duration {} --max-duration {}`)\n\n\
         {} long runs ({} cells × {} seeds). Reference: the label of the whole long run.\n\n\
         ## Cycles before the label stops changing, per region (all seeds)\n\n\
         | region (long run) | runs | median | 90th pct. | max | only the whole run gives it |\n|---|---|---|---|---|---|\n",
        a.seeds, a.cycles, a.min_duration, a.max_duration, runs.len(), LONG_RUN_CELLS.len(), a.seeds
    );
    let mut regions: Vec<Region> = Region::OUTCOMES.to_vec();
    regions.push(Region::Undetermined);
    for r in regions {
        let of: Vec<&RunSummary> = runs.iter().filter(|x| x.region == r).collect();
        if of.is_empty() {
            continue;
        }
        let mut c: Vec<f64> = of.iter().filter_map(|x| x.cycles_to_stable).collect();
        c.sort_by(f64::total_cmp);
        let q = |p: f64| if c.is_empty() { "–".to_string() } else { format!("{:.1}", c[((c.len() - 1) as f64 * p).round() as usize]) };
        s += &format!("| {} | {} | {} | {} | {} | {} |\n", r.name(), of.len(), q(0.5), q(0.9), q(1.0), of.len() - c.len());
    }
    s += &format!(
        "\n## The rule, calibrated on odd seeds\n\nA hold S is accepted for a region when at most {:.0} % of the \
         stops it makes (at least {MIN_STOPS}) disagree with the long run; the smallest accepted S is the rule \
         (– : never stop early on that label).\n\n| region | hold (cycles) |\n|---|---|\n",
        100.0 * MAX_WRONG
    );
    for (k, r) in Region::ALL.iter().enumerate() {
        s += &format!("| {} | {} |\n", r.name(), rule.cycles[k].map_or("–".into(), |c| format!("{c}")));
    }
    s += "\n| region | hold | stops | wrong | median stop (cycles) |\n|---|---|---|---|---|\n";
    for t in table {
        s += &format!(
            "| {} | {} | {} | {} | {} |\n",
            t["region"].as_str().unwrap_or(""),
            t["hold_cycles"],
            t["stops"],
            t["wrong"],
            t["median_stop_cycles"].as_f64().map_or("–".into(), |v| format!("{v:.1}"))
        );
    }
    s += "\n## Scored on even seeds\n\nWindow: the length a quick (or full) cell is planned for; simulated time includes the discarded start.\n\n\
          | window | rule | runs | label = long run's | simulated s | saved vs fixed |\n|---|---|---|---|---|---|\n";
    for sc in scores.iter().filter(|sc| sc.runs > 0) {
        s += &format!(
            "| {} | {} | {} | {} ({:.0} %) | {:.0} | {:.0} % |\n",
            sc.window,
            sc.rule,
            sc.runs,
            sc.agree,
            100.0 * sc.agree as f64 / sc.runs.max(1) as f64,
            sc.sim_s,
            100.0 * (1.0 - sc.sim_s / sc.fixed_sim_s.max(1e-12))
        );
    }
    s
}

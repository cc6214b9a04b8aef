//! `slipmap stopping`: how long must a run be before its label stops changing?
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
use std::path::PathBuf;

use anyhow::anyhow;
use clap::Args;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use slipmap_classify::{Region, Streaming, Thresholds};
use slipmap_engine::Stiffness;

use crate::plan::{run_length, Cell, Fidelity, GridOverride, SweepFile, SweepPlan, BUILTIN};
use crate::runner::{read_cell_rows, run_cells, HoldRule, Layout};
use crate::Failure;

#[derive(Args)]
pub struct StoppingArgs {
    /// Output folder (the long runs' cells are kept there, so a rerun resumes).
    #[arg(long, value_name = "DIR", default_value = "results/stopping")]
    pub out: PathBuf,
    /// Seeds per cell (odd seeds calibrate the rule, even seeds score it).
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    /// Expected stick-slip cycles of the long reference runs.
    #[arg(long, default_value_t = 30.0)]
    pub cycles: f64,
    /// Lower bound on the long runs' simulated shear time (s).
    #[arg(long, value_name = "S", default_value_t = 24.0)]
    pub min_duration: f64,
    /// Upper bound on the long runs' simulated shear time (s).
    #[arg(long, value_name = "S", default_value_t = 72.0)]
    pub max_duration: f64,
    /// Cells run in parallel.
    #[arg(long, default_value_t = 2, value_parser = crate::at_least_one)]
    pub jobs: usize,
    /// Only redraw OUT/stopping.png from OUT/stopping.json (no run).
    #[arg(long)]
    pub replot: bool,
}

/// (sweep, K_c g/s² or ∞, rate d/s): cells whose label in the quick diagrams of the earlier rule
/// (cells/1) was each of I–V somewhere; the comment gives that label.
const CELLS: [(&str, Option<f64>, f64); 10] = [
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
struct Outcome {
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
fn replay(run: &Run, (from, to): (f64, f64), rule: &Rule) -> (Outcome, Vec<(f64, Region, f64)>) {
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
    (Outcome { region: st.report().region, end_s, stopped }, evals)
}

#[derive(Serialize, Deserialize)]
struct RunSummary {
    sweep: String,
    kc: String,
    rate_d_s: f64,
    seed: u64,
    cycle_s: f64,
    long_s: f64,
    /// The long run's label: the reference.
    region: Region,
    /// Expected cycles after the discarded start at which the streaming label last changed to
    /// the reference (None: only the whole run gives it).
    cycles_to_stable: Option<f64>,
    /// (cycles, region, confidence) at each streaming evaluation of the long run.
    evaluations: Vec<(f64, Region, f64)>,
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

pub fn run(a: StoppingArgs) -> Result<(), Failure> {
    let ok = a.seeds >= 2
        && a.cycles.is_finite()
        && a.cycles > 0.0
        && a.min_duration > 0.0
        && a.max_duration.is_finite()
        && a.max_duration >= a.min_duration;
    if !ok {
        return Err(crate::input_error(anyhow!(
            "expected --seeds ≥ 2, --cycles > 0, 0 < --min-duration ≤ --max-duration (s); got {} seeds, {} cycles, {}…{} s",
            a.seeds,
            a.cycles,
            a.min_duration,
            a.max_duration
        )));
    }
    let _lock = crate::lock::lock_folder(&a.out)?;
    if a.replot {
        let path = a.out.join("stopping.json");
        let text = std::fs::read_to_string(&path).map_err(|e| crate::input_error(anyhow!("{}: cannot read: {e}", path.display())))?;
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| crate::input_error(anyhow!("{}: {e}", path.display())))?;
        let runs: Vec<RunSummary> =
            serde_json::from_value(v["runs"].clone()).map_err(|e| crate::input_error(anyhow!("{}: `runs`: {e}", path.display())))?;
        plot(&runs, &a.out.join("stopping.png"))?;
        eprintln!("redrew {}", a.out.join("stopping.png").display());
        return Ok(());
    }
    let runs = long_runs(&a)?;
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
    crate::atomic::write_atomic(&a.out.join("stopping.json"), serde_json::to_string_pretty(&json)?.as_bytes())?;
    let md = markdown(&a, &rule, &table, &scores, &summaries);
    crate::atomic::write_atomic(&a.out.join("stopping.md"), md.as_bytes())?;
    plot(&summaries, &a.out.join("stopping.png"))?;
    println!("{md}");
    Ok(())
}

/// Run (or reuse) the long cells through the sweep runner and read their signals.
fn long_runs(a: &StoppingArgs) -> anyhow::Result<Vec<Run>> {
    let mut runs = Vec::new();
    let mut by_sweep: BTreeMap<&str, Vec<(Option<f64>, f64)>> = BTreeMap::new();
    for (s, k, r) in CELLS {
        by_sweep.entry(s).or_default().push((k, r));
    }
    for (name, pairs) in by_sweep {
        let text = BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t).ok_or_else(|| anyhow!("no built-in sweep {name}"))?;
        let mut file = SweepFile::from_str(text, name).map_err(|e| anyhow!(e.to_string()))?;
        let quick = file.fidelity.get("quick").cloned().ok_or_else(|| anyhow!("{name}: no quick fidelity"))?;
        let full = file.fidelity.get("full").cloned().ok_or_else(|| anyhow!("{name}: no full fidelity"))?;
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
            signal: None,
        };
        let plan = SweepPlan::new(file, name, "stopping-study", &ov).map_err(|e| anyhow!(e.to_string()))?;
        let cells: Vec<&Cell> = plan.cells.iter().filter(|c| pairs.iter().any(|p| kc(p.0) == c.kc && p.1 == c.rate)).collect();
        let layout = Layout { dir: a.out.join(name) };
        eprintln!("{name}: {} long runs", cells.len());
        run_cells(&plan, &cells, &layout, a.jobs, false)?;
        for c in cells {
            let rows = read_cell_rows(&layout.cell_csv(&c.hash))?;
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

fn markdown(a: &StoppingArgs, rule: &HoldRule, table: &[serde_json::Value], scores: &[Score], runs: &[RunSummary]) -> String {
    let mut s = format!(
        "# How long must a run be (`slipmap stopping --seeds {} --cycles {} --min-duration {} --max-duration {}`)\n\n\
         {} long runs ({} cells × {} seeds). Reference: the label of the whole long run.\n\n\
         ## Cycles before the label stops changing, per region (all seeds)\n\n\
         | region (long run) | runs | median | 90th pct. | max | only the whole run gives it |\n|---|---|---|---|---|---|\n",
        a.seeds, a.cycles, a.min_duration, a.max_duration, runs.len(), CELLS.len(), a.seeds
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

/// Left: each long run's streaming label over time (bars in the region's colour, pale while the
/// confidence is below 0.8, a dot for the long run's final label); right: the fraction of runs
/// whose label has stopped changing, per final region. Both keys sit in a strip below the
/// charts, never on the data; cycles are expected slip cycles, d/V each.
fn plot(runs: &[RunSummary], path: &std::path::Path) -> anyhow::Result<()> {
    use crate::axes::{draw_legend, linear_tick_label, log_ticks, tick_label, Mark};
    use crate::plot::drawing_error as e;
    use plotters::coord::combinators::BindKeyPoints;
    crate::cli_classify::font();
    let root = BitMapBackend::new(path, (1500, 960)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let (charts, keys) = root.split_vertically(800);
    let (left, right) = charts.split_horizontally(900);
    let (left_key, right_key) = keys.split_horizontally(900);
    let xmax = runs.iter().flat_map(|r| r.evaluations.last().map(|e| e.0)).fold(1.0f64, f64::max) * 1.2;
    let n_runs = runs.len().max(1) as f64;
    let mut chart = ChartBuilder::on(&left)
        .caption("streaming label of each long run (row), final label at the right", ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(38)
        .y_label_area_size(40)
        .build_cartesian_2d((0.1f64..xmax).log_scale().with_key_points(log_ticks(0.1, xmax)), 0.0..n_runs)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("expected cycles (d/V) after the discarded start")
        .y_desc("run (row)")
        .x_label_formatter(&tick_label)
        .y_label_formatter(&linear_tick_label(0.0, n_runs))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(e)?;
    for (i, r) in runs.iter().enumerate() {
        let y = i as f64;
        for w in r.evaluations.windows(2) {
            let c = crate::plot::colour(w[0].1).mix(if w[0].2 >= 0.8 { 1.0 } else { 0.35 });
            chart.draw_series(std::iter::once(Rectangle::new([(w[0].0.max(0.1), y + 0.1), (w[1].0.max(0.1), y + 0.9)], c.filled()))).map_err(e)?;
        }
        if let Some(last) = r.evaluations.last() {
            let at = (last.0.max(0.1), y + 0.5);
            chart.draw_series(std::iter::once(Circle::new(at, 4, crate::plot::colour(r.region).filled()))).map_err(e)?;
        }
    }
    let mut cdf = ChartBuilder::on(&right)
        .caption("cycles until the label stops changing", ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(38)
        .y_label_area_size(45)
        .build_cartesian_2d((0.1f64..xmax).log_scale().with_key_points(log_ticks(0.1, xmax)), 0.0..1.0f64)
        .map_err(e)?;
    cdf.configure_mesh()
        .x_desc("expected cycles (d/V)")
        .y_desc("fraction of runs stable")
        .x_label_formatter(&tick_label)
        .y_label_formatter(&linear_tick_label(0.0, 1.0))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(e)?;
    let mut region_key = Vec::new();
    for region in Region::OUTCOMES.iter().chain(std::iter::once(&Region::Undetermined)) {
        let of: Vec<&RunSummary> = runs.iter().filter(|x| x.region == *region).collect();
        if of.is_empty() {
            continue;
        }
        let mut c: Vec<f64> = of.iter().filter_map(|x| x.cycles_to_stable).collect();
        c.sort_by(f64::total_cmp);
        let n = of.len() as f64;
        let pts: Vec<(f64, f64)> = c.iter().enumerate().flat_map(|(k, &x)| [(x.max(0.1), k as f64 / n), (x.max(0.1), (k + 1) as f64 / n)]).collect();
        let col = crate::plot::colour(*region);
        cdf.draw_series(LineSeries::new(pts, col.stroke_width(2))).map_err(e)?;
        region_key.push((format!("final label {} ({} runs)", region.name(), of.len()), Mark::Line(col, 2)));
    }
    let grey = RGBColor(120, 120, 120);
    let bars = [
        ("bar: streaming label, colour of its region (key at the right)".to_string(), Mark::Line(grey, 8)),
        ("pale bar: that label's confidence below 0.8".to_string(), Mark::Line(RGBColor(215, 215, 215), 8)),
        ("dot: the long run's final label (the reference)".to_string(), Mark::Dot(grey)),
    ];
    draw_legend(&left_key, &bars, 20)?;
    // Six regions at most: two columns of three rows.
    let (k1, k2) = right_key.split_horizontally(300);
    let half = region_key.len().div_ceil(2);
    draw_legend(&k1, &region_key[..half], 20)?;
    draw_legend(&k2, &region_key[half..], 20)?;
    root.present().map_err(e)?;
    Ok(())
}

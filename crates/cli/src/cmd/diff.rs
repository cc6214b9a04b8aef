//! `slipmap diff`: compare two ensemble diagrams of the same grid: the share of cells whose
//! majorities agree, and the cells whose majority differs (exit code 3 when any does).

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

use anyhow::anyhow;
use clap::Args;
use slipmap_sweep::diagram::read_diagram;
use slipmap_classify::Region;
use slipmap_sweep::{CellRegion, Diagram, DiagramCell, RunStatus};

use crate::{input_error, Failure};

#[derive(Args, Debug)]
pub struct DiffArgs {
    /// The older sweep output (or diagram.json).
    pub old: PathBuf,
    /// The newer one.
    pub new: PathBuf,
    /// Write the report here (report.md and report.json); default: the newer folder.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// A point's identity: K_c and rate as written (exact: both diagrams come from grids of numbers).
fn point(c: &DiagramCell) -> (String, String) {
    (c.kc.to_string(), format!("{}", c.rate))
}

/// The grid's points (refined ones left out: each run refines where its own boundaries are).
fn grid(d: &Diagram) -> BTreeSet<(String, String)> {
    d.cells.iter().filter(|c| !c.refined).map(point).collect()
}

/// The seeds a diagram's cells ran.
fn seeds(d: &Diagram) -> BTreeSet<u64> {
    d.cells.iter().flat_map(|c| c.seeds.iter().map(|s| s.seed)).collect()
}

/// Each signal's majority of a cell (the diagram's own signal is one of them).
fn by_signal(c: &DiagramCell) -> [(&'static str, CellRegion); 3] {
    [("grains", c.region_grains), ("grains-lowpass", c.region_lowpass), ("spring", c.region_spring)]
}

/// Whether a majority says something: a region other than `undetermined` (not mixed).
fn decisive(r: CellRegion) -> bool {
    r.region().is_some_and(|r| r != Region::Undetermined)
}

/// Seeds of a cell the overlap guard stopped (their labels are undetermined; the plot draws a cell
/// whose seeds were all stopped as ×, not as an undetermined dot).
fn stopped(c: &DiagramCell) -> usize {
    c.seeds.iter().filter(|s| s.status != RunStatus::Ok).count()
}

fn show(set: &BTreeSet<(String, String)>) -> String {
    set.iter().map(|(k, r)| format!("K_c {k} / {r} d/s")).collect::<Vec<_>>().join(", ")
}

/// The share of cells whose majorities agree, and the cells that differ; exit code 3 when any does.
pub fn diff(a: DiffArgs) -> Result<(), Failure> {
    let old = read_diagram(&a.old).map_err(input_error)?;
    let new = read_diagram(&a.new).map_err(input_error)?;
    let (g_old, g_new) = (grid(&old), grid(&new));
    if g_old != g_new {
        let only_old: BTreeSet<_> = g_old.difference(&g_new).cloned().collect();
        let only_new: BTreeSet<_> = g_new.difference(&g_old).cloned().collect();
        return Err(input_error(anyhow!(
            "{} and {} are diagrams of different grids (only in the first: {}; only in the second: {}): compare runs of the same sweep, K_c and rates",
            a.old.display(),
            a.new.display(),
            if only_old.is_empty() { "none".into() } else { show(&only_old) },
            if only_new.is_empty() { "none".into() } else { show(&only_new) },
        )));
    }
    if old.signal != new.signal {
        return Err(input_error(anyhow!(
            "{} classifies the {:?} force and {} the {:?} force: compare diagrams of the same signal",
            a.old.display(),
            old.signal,
            a.new.display(),
            new.signal
        )));
    }
    let olds: BTreeMap<(String, String), &DiagramCell> = old.cells.iter().map(|c| (point(c), c)).collect();
    let mut changed = Vec::new();
    let (mut compared, mut agree, mut agree_mixed, mut only_new) = (0usize, 0usize, 0usize, 0usize);
    // Per signal: cells whose majorities agree, and the same among the cells where at least one of
    // the two says something (a region other than undetermined): two undetermined majorities agree
    // without either run having decided anything, so the first share flatters short records.
    let mut signals: BTreeMap<&str, [usize; 3]> = BTreeMap::new();
    for c in &new.cells {
        let Some(o) = olds.get(&point(c)) else {
            only_new += 1;
            continue;
        };
        compared += 1;
        for ((name, r_old), (_, r_new)) in by_signal(o).into_iter().zip(by_signal(c)) {
            let t = signals.entry(name).or_default();
            t[0] += usize::from(r_old == r_new);
            if decisive(r_old) || decisive(r_new) {
                t[1] += 1;
                t[2] += usize::from(r_old == r_new);
            }
        }
        if o.region == c.region {
            agree += 1;
            agree_mixed += usize::from(c.region == slipmap_sweep::CellRegion::Mixed);
        } else {
            changed.push(serde_json::json!({
                "kc": c.kc.to_string(), "rate": c.rate, "refined": c.refined,
                "old": o.region, "new": c.region,
                "old_agreement": o.agreement, "new_agreement": c.agreement,
                "old_seeds": o.seeds_run, "new_seeds": c.seeds_run,
                "old_stopped": stopped(o), "new_stopped": stopped(c),
            }));
        }
    }
    let only_old = old.cells.len() - compared;
    let share = if compared > 0 { agree as f64 / compared as f64 } else { 0.0 };
    let (s_old, s_new) = (seeds(&old), seeds(&new));
    let disjoint = s_old.is_disjoint(&s_new);
    let range = |s: &BTreeSet<u64>| match (s.first(), s.last()) {
        (Some(a), Some(b)) => format!("{a}…{b}"),
        _ => "none".into(),
    };
    let out = a.out.clone().unwrap_or_else(|| if a.new.is_dir() { a.new.clone() } else { a.new.parent().map(Path::to_path_buf).unwrap_or_default() });
    fs::create_dir_all(&out)?;
    let mut md = format!(
        "# slipmap diff\n\nold: `{}` ({} cells, seeds {})\nnew: `{}` ({} cells, seeds {})\nseed sets {}\n\n\
         majorities agree in {agree} of {compared} cells ({:.0} %; {agree_mixed} of them mixed in both); \
         {} cell(s) changed region; {only_old} refined cell(s) only in the old diagram, {only_new} only in the new.\n\n",
        a.old.display(),
        old.cells.len(),
        range(&s_old),
        a.new.display(),
        new.cells.len(),
        range(&s_new),
        if disjoint { "disjoint" } else { "overlapping" },
        100.0 * share,
        changed.len(),
    );
    md += "| signal | majorities agree | among cells where either says a region (not undetermined) |\n|---|---|---|\n";
    for (name, [same, said, said_same]) in &signals {
        let pct = |a: usize, b: usize| if b > 0 { format!("{:.0} %", 100.0 * a as f64 / b as f64) } else { "–".into() };
        md += &format!("| {name} | {same} of {compared} ({}) | {said_same} of {said} ({}) |\n", pct(*same, compared), pct(*said_same, *said));
    }
    md += "\n";
    if !changed.is_empty() {
        md += "| K_c (g/s²) | rate (d/s) | old (agreement, seeds) | new (agreement, seeds) |\n|---|---|---|---|\n";
        let by_guard = |n: &serde_json::Value| match n.as_u64().unwrap_or(0) {
            0 => String::new(),
            n => format!(", {n} stopped by the guard"),
        };
        for c in &changed {
            md += &format!(
                "| {} | {}{} | {} ({:.0} %, {}{}) | {} ({:.0} %, {}{}) |\n",
                c["kc"].as_str().unwrap_or(""),
                c["rate"],
                if c["refined"] == true { " (refined)" } else { "" },
                c["old"].as_str().unwrap_or(""),
                100.0 * c["old_agreement"].as_f64().unwrap_or(0.0),
                c["old_seeds"],
                by_guard(&c["old_stopped"]),
                c["new"].as_str().unwrap_or(""),
                100.0 * c["new_agreement"].as_f64().unwrap_or(0.0),
                c["new_seeds"],
                by_guard(&c["new_stopped"]),
            );
        }
    }
    fs::write(out.join("report.md"), &md)?;
    let report = serde_json::json!({
        "compared": compared, "agree": agree, "agree_share": share, "agree_mixed": agree_mixed,
        "changed": changed, "only_in_old": only_old, "only_in_new": only_new, "seeds_disjoint": disjoint,
        "by_signal": signals.iter().map(|(name, [same, said, said_same])| (name.to_string(), serde_json::json!({
            "agree": same, "either_decisive": said, "agree_either_decisive": said_same,
        }))).collect::<serde_json::Map<_, _>>(),
    });
    fs::write(out.join("report.json"), serde_json::to_string_pretty(&report)?)?;
    print!("{md}");
    if changed.is_empty() {
        Ok(())
    } else {
        Err(Failure { code: 3, error: anyhow!("{} cell(s) changed region (see {})", changed.len(), out.join("report.md").display()) })
    }
}

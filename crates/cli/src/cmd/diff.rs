//! `slipmap diff`: cells whose region changed between two diagrams (exit code 3 when any did).

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::anyhow;
use clap::Args;
use slipmap_sweep::diagram::read_diagram;
use slipmap_sweep::DiagramCell;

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

/// Cells whose region changed; exit code 3 when any did.
pub fn diff(a: DiffArgs) -> Result<(), Failure> {
    let old = read_diagram(&a.old).map_err(input_error)?;
    let new = read_diagram(&a.new).map_err(input_error)?;
    let key = |c: &DiagramCell| format!("{}|{}|{}", c.kc, c.rate, c.seed);
    let olds: std::collections::BTreeMap<String, &DiagramCell> = old.cells.iter().map(|c| (key(c), c)).collect();
    let mut changed = Vec::new();
    let mut added = 0;
    for c in &new.cells {
        match olds.get(&key(c)) {
            Some(o) if o.region != c.region => changed.push(serde_json::json!({
                "kc": c.kc.to_string(), "rate": c.rate, "seed": c.seed,
                "old": o.region, "new": c.region, "old_confidence": o.confidence, "new_confidence": c.confidence,
            })),
            Some(_) => {}
            None => added += 1,
        }
    }
    let out = a.out.clone().unwrap_or_else(|| if a.new.is_dir() { a.new.clone() } else { a.new.parent().map(Path::to_path_buf).unwrap_or_default() });
    fs::create_dir_all(&out)?;
    let mut md = format!(
        "# slipmap diff\n\nold: `{}` ({} cells)\nnew: `{}` ({} cells)\n\n{} cell(s) changed region; {} cell(s) only in the new diagram.\n\n",
        a.old.display(), old.cells.len(), a.new.display(), new.cells.len(), changed.len(), added
    );
    if !changed.is_empty() {
        md += "| K_c (g/s²) | rate (d/s) | seed | old | new | confidence old → new |\n|---|---|---|---|---|---|\n";
        for c in &changed {
            md += &format!("| {} | {} | {} | {} | {} | {:.2} → {:.2} |\n", c["kc"].as_str().unwrap_or(""), c["rate"], c["seed"], c["old"].as_str().unwrap_or(""), c["new"].as_str().unwrap_or(""), c["old_confidence"].as_f64().unwrap_or(0.0), c["new_confidence"].as_f64().unwrap_or(0.0));
        }
    }
    fs::write(out.join("report.md"), &md)?;
    fs::write(out.join("report.json"), serde_json::to_string_pretty(&serde_json::json!({ "changed": changed, "only_in_new": added }))?)?;
    print!("{md}");
    if changed.is_empty() {
        Ok(())
    } else {
        Err(Failure { code: 3, error: anyhow!("{} cell(s) changed region (see {})", changed.len(), out.join("report.md").display()) })
    }
}


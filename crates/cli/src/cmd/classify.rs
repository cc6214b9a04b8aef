//! `slipmap classify FILE`: the region of one saved signal, with the reasons.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;

use std::io::Write;

use slipmap_classify::{classify, read_signal, Column, Loaded, ReadOptions, Report, Thresholds};

use crate::{input_error, Failure};

/// Standard output that its reader may stop reading (`slipmap classify *.csv --table t.csv | head`):
/// once the pipe is closed the rest of the words are dropped, and what was asked for in files (the
/// table, the plot) is still written in full. Any other write error is an error.
#[derive(Default)]
struct Words {
    closed: bool,
}

impl Words {
    fn say(&mut self, text: std::fmt::Arguments<'_>) -> anyhow::Result<()> {
        if self.closed {
            return Ok(());
        }
        match std::io::stdout().lock().write_fmt(text) {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                self.closed = true;
                Ok(())
            }
            r => r.map_err(|e| anyhow::anyhow!("standard output: cannot write: {e}")),
        }
    }
}

/// `println!` to [`Words`].
macro_rules! say {
    ($words:expr, $($arg:tt)*) => {
        $words.say(format_args!("{}\n", format_args!($($arg)*)))
    };
}

#[derive(Args, Debug)]
pub struct ClassifyArgs {
    /// Signal files: CSV (`,` or `;`, decimal commas with `;`), TSV or whitespace text (header
    /// optional, `#` comments, a pandas index column recognised) or JSON {"t": [...], "f": [...]};
    /// `-` reads standard input. Several files: one summary line each.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Time column: header name or 1-based index (default: `t_s` in slipmap's signal.csv, else the
    /// first numeric column).
    #[arg(long, value_name = "NAME|N")]
    pub time_col: Option<String>,
    /// Force column: header name or 1-based index (default: `f_res_dyn` in slipmap's signal.csv,
    /// else the second numeric column). E.g. `f_spring_dyn` for the spring force.
    #[arg(long, value_name = "NAME|N")]
    pub force_col: Option<String>,
    /// Print the full report as JSON (schema `slipmap-classify/2`, see README); with several files,
    /// JSON Lines: one compact report per line, in the order given (a file that cannot be read is
    /// a line {"input": {...}, "error": "..."}).
    #[arg(long)]
    pub json: bool,
    /// Force values written as NaN are missing values: interpolate over them (and say how many).
    #[arg(long)]
    pub interpolate_nan: bool,
    /// Draw the signal, its main slips and secondary drops, stage fits and autocorrelation into this
    /// PNG (one file only; missing folders are created).
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
    /// Also write one CSV row per file here: file, region, confidence, judgements, counts, the
    /// columns read, and the error of a file that could not be read.
    #[arg(long, value_name = "OUT.csv")]
    pub table: Option<PathBuf>,
}

/// Classify every file; the exit code is the worst of them (2 if any could not be read).
pub fn run(a: ClassifyArgs) -> Result<(), Failure> {
    let col = |s: &Option<String>, what: &str| -> Result<Option<Column>, Failure> {
        s.as_ref()
            .map(|v| v.parse::<Column>().map_err(|e| input_error(anyhow::anyhow!("--{what} {v}: {e}"))))
            .transpose()
    };
    let opts = ReadOptions {
        time_col: col(&a.time_col, "time-col")?,
        force_col: col(&a.force_col, "force-col")?,
        interpolate_nan: a.interpolate_nan,
    };
    if a.plot.is_some() && a.files.len() > 1 {
        return Err(input_error(anyhow::anyhow!("--plot draws one signal; {} files given (classify them one at a time to draw each)", a.files.len())));
    }
    if a.files.iter().filter(|f| f.as_os_str() == "-").count() > 1 {
        return Err(input_error(anyhow::anyhow!("`-` (standard input) given more than once")));
    }
    let mut table = match &a.table {
        Some(p) => {
            let mut f = create_output(p, "--table")?;
            writeln!(f, "file,region,confidence,time,shape,curvature,events,cycles,samples,time_column,force_column,error")
                .map_err(|e| input_error(anyhow::anyhow!("--table {}: cannot write: {e}", p.display())))?;
            Some((p, f))
        }
        None => None,
    };
    let batch = a.files.len() > 1;
    let mut words = Words::default();
    let mut worst: Option<Failure> = None;
    for file in &a.files {
        let shown = if file.as_os_str() == "-" { "standard input".to_string() } else { file.display().to_string() };
        let outcome = classify_one(file, &shown, &opts, &a, batch, &mut words);
        let row = match &outcome {
            Ok((report, loaded)) => {
                let v = serde_json::to_value(report)?;
                let name = |c: &slipmap_classify::UsedColumn| c.name.clone().unwrap_or_else(|| c.index.to_string());
                let cols = loaded.format.as_ref().map_or(("t".to_string(), "f".to_string()), |f| (name(&f.time), name(&f.force)));
                let field = |k: &str| v[k].as_str().map_or_else(|| v[k].to_string(), String::from);
                vec![shown.clone(), field("region"), format!("{:.3}", report.confidence), field("time"), field("shape"), field("curvature"),
                     report.events.to_string(), report.cycles.to_string(), report.samples.to_string(), cols.0, cols.1, String::new()]
            }
            Err(f) => {
                let mut r = vec![shown.clone()];
                r.extend(std::iter::repeat(String::new()).take(10));
                r.push(format!("{:#}", f.error));
                r
            }
        };
        if let Some((p, t)) = table.as_mut() {
            writeln!(t, "{}", row.iter().map(|c| csv_field(c)).collect::<Vec<_>>().join(","))
                .map_err(|e| input_error(anyhow::anyhow!("--table {}: cannot write: {e}", p.display())))?;
        }
        if let Err(f) = outcome {
            if batch {
                // Reported here and the batch goes on; the exit code remembers the worst.
                if a.json {
                    say!(words, "{}", serde_json::json!({ "input": { "file": shown }, "error": format!("{:#}", f.error) }))?;
                }
                eprintln!("error: {:#}", f.error);
                if worst.as_ref().map_or(true, |w| f.code > w.code) {
                    worst = Some(f);
                }
            } else {
                return Err(f);
            }
        }
    }
    if let Some((p, t)) = table.as_mut() {
        t.flush().map_err(|e| input_error(anyhow::anyhow!("--table {}: cannot write: {e}", p.display())))?;
    }
    match worst {
        Some(f) => Err(Failure { code: f.code, error: anyhow::anyhow!("some files could not be classified (see above)") }),
        None => Ok(()),
    }
}

/// Create an output file, with its missing parent folders, before any analysis: a bad place is bad
/// input (exit 2) naming the path and the OS's reason.
fn create_output(p: &Path, flag: &str) -> Result<std::io::BufWriter<std::fs::File>, Failure> {
    let bad = |e: std::io::Error| input_error(anyhow::anyhow!("{flag} {}: cannot write: {e}", p.display()));
    if let Some(parent) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(bad)?;
    }
    Ok(std::io::BufWriter::new(std::fs::File::create(p).map_err(bad)?))
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Read, classify and report one file (its summary, or its JSON), and draw it if asked.
fn classify_one(file: &Path, shown: &str, opts: &ReadOptions, a: &ClassifyArgs, batch: bool, words: &mut Words) -> Result<(Report, Loaded), Failure> {
    let loaded = read_signal(file, opts).map_err(input_error)?;
    // The plot's place is checked before the analysis, which can take seconds.
    let plot_file = a.plot.as_ref().map(|p| create_output(p, "--plot").map(|f| (p, f))).transpose()?;
    let signal = &loaded.signal;
    let report = classify(signal, &Thresholds::default());
    let mut input = serde_json::json!({
        "file": shown,
        "rows": loaded.rows,
        "missing_filled": loaded.missing_filled,
        "resampled": loaded.resampled,
    });
    match &loaded.format {
        Some(f) => {
            input["columns"] = serde_json::json!({ "time": f.time, "force": f.force });
            input["separator"] = serde_json::json!(f.separator);
            input["decimal_comma"] = serde_json::json!(f.decimal_comma);
            input["index_column_skipped"] = serde_json::json!(f.index_column_skipped);
        }
        None => input["columns"] = serde_json::json!({ "time": { "index": null, "name": "t" }, "force": { "index": null, "name": "f" } }),
    }
    let read_as = match &loaded.format {
        Some(f) => format!(
            "time {}, force {}; {}-separated{}{}",
            f.time,
            f.force,
            f.separator,
            if f.decimal_comma { ", decimal commas" } else { "" },
            if f.index_column_skipped { ", column 1 (an unnamed integer index, as pandas writes) left out" } else { "" }
        ),
        None => "JSON lists `t` (time) and `f` (force)".to_string(),
    };
    if a.json {
        let mut v = serde_json::to_value(&report)?;
        v["input"] = input;
        if batch {
            say!(words, "{}", serde_json::to_string(&v)?)?;
        } else {
            say!(words, "{}", serde_json::to_string_pretty(&v)?)?;
        }
    } else if batch {
        say!(words, "{shown}: region {} (confidence {:.2}): {}", report.region, report.confidence, report.reason)?;
    } else {
        let time_name = loaded.format.as_ref().map_or_else(|| "t".to_string(), |f| f.time.name.clone().unwrap_or_else(|| format!("column {}", f.time.index)));
        words.say(format_args!("{}", summary(Path::new(shown), &report, &slipmap_plot::signal::time_unit_words(&time_name))))?;
        say!(words, "  read:      {read_as}")?;
        if loaded.missing_filled > 0 {
            say!(words, "  note: {} missing (NaN) force value(s) interpolated", loaded.missing_filled)?;
        }
        if loaded.resampled {
            say!(words, "  note: {} uneven or too many rows resampled onto {} uniform samples", loaded.rows, signal.len())?;
        }
    }
    if a.json || batch {
        eprintln!("{shown}: read {read_as}");
    }
    if let Some((p, f)) = plot_file {
        drop(f);
        let names = match &loaded.format {
            Some(f) => [&f.time, &f.force].map(|c| c.name.clone().unwrap_or_else(|| format!("column {}", c.index))),
            None => ["t".to_string(), "f".to_string()],
        };
        slipmap_plot::signal::plot_classified(p, signal, &report, (&names[0], &names[1])).with_context(|| format!("cannot draw {}", p.display()))?;
    }
    Ok((report, loaded))
}

/// The summary `slipmap classify FILE` prints; `time_unit` is the period's unit as the time
/// column names it ("s" for `t_s`).
fn summary(file: &Path, r: &Report, time_unit: &str) -> String {
    let j = |c: &slipmap_classify::Compared| match c.value {
        Some(v) => format!("{v:.3} ({} {} {:.3})", if c.passes { "passes," } else { "fails," }, c.passes_when, c.threshold),
        None => "not computed".to_string(),
    };
    let mut s = format!("{}: region {} (confidence {:.2})\n", file.display(), r.region, r.confidence);
    s += &format!("  because: {}\n", r.reason);
    if let Some(m) = r.more_signal_needed {
        s += &format!("  needs a signal about {m:.1}× longer for a judgement\n");
    }
    if let Some(m) = r.finer_sampling_needed {
        s += &format!("  needs sampling about {m:.1}× finer for a judgement\n");
    }
    let period = match (r.period, r.period_method) {
        (Some(p), Some(how)) => format!("period {p:.4} {time_unit} by {how}"),
        _ => "no period".to_string(),
    };
    s += &format!("  time:      {:?}; {period}; autocorrelation {}; interval CV {}\n", r.time, j(&r.autocorrelation), j(&r.interval_cv));
    s += &format!("  shape:     {:?}; spread {}{}\n", r.shape, j(&r.shape_spread), r.shape_method.map_or(String::new(), |m| format!(", {m}")));
    s += &format!("  curvature: {:?}; curved stick stages {}; bend consistency {}\n", r.curvature, j(&r.curved_fraction), j(&r.bend_consistency));
    s += &format!("  steady:    fluctuation {}; main drop / noise {}\n", j(&r.fluctuation), j(&r.slip_to_noise));
    s += &format!(
        "  {} samples, {} main slips, {} secondary drops, {} cycles, {} stages fitted, {} samples per cycle, filter half width {}, noise floor {:.3e}\n",
        r.samples,
        r.events,
        r.secondary_events,
        r.cycles,
        r.stages_tested,
        r.samples_per_cycle.map_or("–".into(), |v| format!("{v:.1}")),
        r.filter_half_width,
        r.noise_floor
    );
    s
}

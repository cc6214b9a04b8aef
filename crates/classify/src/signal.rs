//! Reading a signal from what a user brings: CSV, `;`-separated (decimal commas allowed), TSV or
//! whitespace-separated text (header line optional, `#` comments; a pandas `to_csv()` index
//! column recognised), or JSON `{"t": [...], "f": [...]}`, from a file or standard input (`-`);
//! then resampling onto a uniform grid.
//!
//! Text is read in two streaming passes (time range and count, then bin averages onto the grid),
//! so a 10⁷-row file needs memory only for the grid, at most [`MAX_GRID`] samples. Standard
//! input is read into memory first (it cannot be read twice).

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

use serde::Deserialize;

use crate::error::SignalError;

/// Largest uniform grid a signal is resampled onto (samples). Longer records are bin-averaged.
pub const MAX_GRID: usize = 1 << 21;

/// A force signal on a uniform time grid; units are the caller's (features are scale-free).
#[derive(Clone, Debug, PartialEq)]
pub struct ShearSignal {
    /// Time of the first sample.
    pub t0: f64,
    /// Sample spacing (> 0).
    pub dt: f64,
    pub values: Vec<f64>,
}

impl ShearSignal {
    pub fn len(&self) -> usize {
        self.values.len()
    }
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
    pub fn duration(&self) -> f64 {
        self.dt * self.values.len() as f64
    }

    /// Build from (t, f) pairs: checked (finite, time strictly increasing) and resampled onto a
    /// uniform grid when the spacing is uneven (linear interpolation).
    pub fn from_pairs(t: &[f64], f: &[f64], origin: &str) -> Result<ShearSignal, SignalError> {
        let mut acc = Accumulator::new(origin);
        for (k, (&a, &b)) in t.iter().zip(f).enumerate() {
            acc.check(a, b, k + 1)?;
        }
        acc.finish_scan()?;
        let (t0, dt, n) = acc.grid();
        let mut out = Vec::with_capacity(n);
        if acc.uniform {
            out.extend_from_slice(f);
        } else {
            let mut j = 0;
            for i in 0..n {
                let ti = t0 + i as f64 * dt;
                while j + 2 < t.len() && t[j + 1] < ti {
                    j += 1;
                }
                let w = ((ti - t[j]) / (t[j + 1] - t[j])).clamp(0.0, 1.0);
                out.push(f[j] + w * (f[j + 1] - f[j]));
            }
        }
        Ok(ShearSignal { t0, dt, values: out })
    }
}

/// Which column to read: by header name or by 1-based index.
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    Name(String),
    Index(usize),
}

impl std::str::FromStr for Column {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.parse::<usize>() {
            Ok(0) => Err("column indices start at 1".into()),
            Ok(i) => Ok(Column::Index(i)),
            Err(_) => Ok(Column::Name(s.to_string())),
        }
    }
}

/// How to read a file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadOptions {
    pub time_col: Option<Column>,
    pub force_col: Option<Column>,
    /// Treat force values written as NaN as missing and interpolate over them (the count is
    /// reported in [`Loaded`]); by default a NaN is an error.
    pub interpolate_nan: bool,
}

/// A column the reader used: 1-based index and header name (when there is a header).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct UsedColumn {
    pub index: usize,
    pub name: Option<String>,
}

impl std::fmt::Display for UsedColumn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.name {
            Some(n) => write!(f, "`{n}` (column {})", self.index),
            None => write!(f, "column {}", self.index),
        }
    }
}

/// How a text file was read: what the reader decided, so it can be printed and recorded.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TextFormat {
    pub time: UsedColumn,
    pub force: UsedColumn,
    /// "comma", "semicolon", "tab" or "whitespace".
    pub separator: &'static str,
    /// Numbers written with a decimal comma (`0,25`), read as `0.25`.
    pub decimal_comma: bool,
    /// A leading unnamed integer column (pandas' `DataFrame.to_csv()` index) left out.
    pub index_column_skipped: bool,
}

/// A signal as read, with what the reader had to do to it.
#[derive(Clone, Debug, PartialEq)]
pub struct Loaded {
    pub signal: ShearSignal,
    /// For text input, the columns and conventions used; `None` for JSON (`t` and `f`).
    pub format: Option<TextFormat>,
    /// Data rows read.
    pub rows: usize,
    /// Force values given as NaN and interpolated over (only with `interpolate_nan`).
    pub missing_filled: usize,
    /// True when the rows were unevenly spaced or more than MAX_GRID, and were resampled.
    pub resampled: bool,
}

/// Where the text comes from: a file (read twice, streaming) or text already in memory (stdin).
#[derive(Clone, Copy)]
enum Source<'a> {
    File(&'a Path),
    Text(&'a str),
}

/// Read a signal file (text or JSON) with the given column choice; `-` reads standard input.
pub fn read_signal(path: &Path, opts: &ReadOptions) -> Result<Loaded, SignalError> {
    if path.as_os_str() == "-" {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut std::io::stdin(), &mut text)
            .map_err(|e| SignalError::Read { file: "standard input".into(), reason: e.to_string() })?;
        return read_signal_text(&text, "standard input", opts);
    }
    let name = path.display().to_string();
    let mut probe = String::new();
    {
        let f = File::open(path).map_err(|e| SignalError::Read { file: name.clone(), reason: e.to_string() })?;
        let mut r = BufReader::new(f);
        // The first non-blank character tells JSON from text.
        loop {
            probe.clear();
            let n = r.read_line(&mut probe).map_err(|e| SignalError::Read { file: name.clone(), reason: e.to_string() })?;
            if n == 0 || !probe.trim().is_empty() {
                break;
            }
        }
    }
    if probe.trim_start().starts_with('{') {
        let f = File::open(path).map_err(|e| SignalError::Read { file: name.clone(), reason: e.to_string() })?;
        read_json(BufReader::new(f), &name)
    } else {
        read_text(Source::File(path), &name, opts)
    }
}

/// Read a signal from text in memory (what `read_signal` does with standard input); `name` names
/// it in errors.
pub fn read_signal_text(text: &str, name: &str, opts: &ReadOptions) -> Result<Loaded, SignalError> {
    if text.trim_start().starts_with('{') {
        read_json(text.as_bytes(), name)
    } else {
        read_text(Source::Text(text), name, opts)
    }
}

fn read_json<R: std::io::Read>(reader: R, name: &str) -> Result<Loaded, SignalError> {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct J {
        t: Vec<f64>,
        f: Vec<f64>,
    }
    let j: J = serde_json::from_reader(reader).map_err(|e| SignalError::Format {
        file: name.into(),
        reason: format!("{e}; expected {{\"t\": [numbers], \"f\": [numbers]}}"),
    })?;
    if j.t.len() != j.f.len() {
        return Err(SignalError::Format {
            file: name.into(),
            reason: format!("\"t\" has {} values but \"f\" has {}", j.t.len(), j.f.len()),
        });
    }
    let signal = ShearSignal::from_pairs(&j.t, &j.f, name)?;
    let resampled = signal.len() != j.t.len() || !is_uniform(&j.t);
    Ok(Loaded { signal, format: None, rows: j.t.len(), missing_filled: 0, resampled })
}

fn is_uniform(t: &[f64]) -> bool {
    let steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let (lo, hi) = steps.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &s| (a.min(s), b.max(s)));
    hi <= lo * 1.01
}

/// The columns of a text file, decided from its first data line and optional header.
struct Layout {
    time: usize,
    force: usize,
    sep: Sep,
    decimal_comma: bool,
    format: TextFormat,
}

#[derive(Clone, Copy, PartialEq)]
enum Sep {
    Comma,
    Semicolon,
    Tab,
    Space,
}

fn split(line: &str, sep: Sep) -> Vec<&str> {
    match sep {
        Sep::Comma => line.split(',').map(str::trim).collect(),
        Sep::Semicolon => line.split(';').map(str::trim).collect(),
        Sep::Tab => line.split('\t').map(str::trim).collect(),
        Sep::Space => line.split_whitespace().collect(),
    }
}

/// A number, with a decimal comma (`-0,25e3`) read as a point when the file writes them so.
fn number(s: &str, decimal_comma: bool) -> Option<f64> {
    if decimal_comma && s.matches(',').count() == 1 && !s.contains('.') {
        return s.replace(',', ".").parse().ok();
    }
    s.parse().ok()
}

/// Whether a field is written with a decimal comma: digits, one comma, digits (and an exponent).
fn has_decimal_comma(s: &str) -> bool {
    let Some((a, b)) = s.split_once(',') else { return false };
    let a = a.strip_prefix(['-', '+']).unwrap_or(a);
    !a.is_empty() && a.chars().all(|c| c.is_ascii_digit()) && !b.is_empty() && format!("0.{b}").parse::<f64>().is_ok()
}

type Lines<'a> = Box<dyn Iterator<Item = (usize, Result<String, SignalError>)> + 'a>;

fn lines<'a>(src: Source<'a>, name: &str) -> Result<Lines<'a>, SignalError> {
    match src {
        Source::File(path) => {
            let f = File::open(path).map_err(|e| SignalError::Read { file: name.into(), reason: e.to_string() })?;
            let name = name.to_string();
            Ok(Box::new(BufReader::new(f).lines().enumerate().map(move |(k, l)| {
                (k + 1, l.map_err(|e| SignalError::Read { file: name.clone(), reason: format!("line {}: {e}", k + 1) }))
            })))
        }
        Source::Text(t) => Ok(Box::new(t.lines().enumerate().map(|(k, l)| (k + 1, Ok(l.to_string()))))),
    }
}

fn layout(src: Source, name: &str, opts: &ReadOptions) -> Result<Layout, SignalError> {
    let mut header: Option<Vec<String>> = None;
    for (no, line) in lines(src, name)? {
        let line = line?;
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        // `;` first: a `;`-separated file may hold decimal commas.
        let sep = if l.contains(';') {
            Sep::Semicolon
        } else if l.contains(',') {
            Sep::Comma
        } else if l.contains('\t') {
            Sep::Tab
        } else {
            Sep::Space
        };
        let fields = split(l, sep);
        // Any separator but the comma leaves the comma free to be a decimal mark (`0,25`); whether
        // the file uses it is recorded as rows are read.
        let decimal_comma = sep != Sep::Comma;
        let numeric: Vec<bool> = fields.iter().map(|s| number(s, decimal_comma).is_some()).collect();
        if !numeric.iter().any(|&b| b) {
            // The header (the first text line); later text-only lines are rulers like "-----".
            if header.is_none() {
                header = Some(fields.iter().map(|s| s.to_string()).collect());
            }
            continue;
        }
        if header.is_none() && numeric.iter().any(|&b| !b) && !numeric.iter().all(|&b| b) {
            // A header with numbers in it ("t 1 2") is unusual; treat a partly numeric first line
            // as a header only when at least one field is non-numeric text.
            header = Some(fields.iter().map(|s| s.to_string()).collect());
            continue;
        }
        let ncol = fields.len();
        let pick = |c: &Option<Column>, default: Option<usize>, what: &str| -> Result<usize, SignalError> {
            match c {
                Some(Column::Index(i)) => {
                    if *i <= ncol {
                        Ok(i - 1)
                    } else {
                        Err(SignalError::Column {
                            file: name.into(),
                            column: i.to_string(),
                            available: format!("indices 1..={ncol}"),
                        })
                    }
                }
                Some(Column::Name(n)) => {
                    let h = header.as_ref().ok_or_else(|| SignalError::Column {
                        file: name.into(),
                        column: n.clone(),
                        available: format!("no header line; use a 1-based index 1..={ncol}"),
                    })?;
                    h.iter().position(|x| x == n).ok_or_else(|| SignalError::Column {
                        file: name.into(),
                        column: n.clone(),
                        available: h.join(", "),
                    })
                }
                None => default.ok_or_else(|| SignalError::Format {
                    file: name.into(),
                    reason: format!("line {no}: cannot find a {what} column among {ncol} column(s)"),
                }),
            }
        };
        // Defaults: our own signal.csv reads t_s and f_res_dyn; anything else the first two
        // numeric columns, leaving out a pandas index (a first column with an empty or
        // `Unnamed: 0` header holding an integer).
        let ours = header.as_ref().map(|h| (h.iter().position(|x| x == "t_s"), h.iter().position(|x| x == "f_res_dyn")));
        let index_column = header.as_ref().is_some_and(|h| {
            h.len() == ncol && (h[0].is_empty() || h[0] == "Unnamed: 0") && fields[0].parse::<i64>().is_ok()
        });
        let numeric_cols: Vec<usize> = (usize::from(index_column)..ncol).filter(|&k| numeric[k]).collect();
        let (dt_default, df_default) = match ours {
            Some((Some(a), Some(b))) => (Some(a), Some(b)),
            _ => (numeric_cols.first().copied(), numeric_cols.get(1).copied()),
        };
        let time = pick(&opts.time_col, dt_default, "time")?;
        let force = pick(&opts.force_col, df_default, "force (a single column is not a signal: it needs time and force)")?;
        let used = |k: usize| UsedColumn {
            index: k + 1,
            name: header.as_ref().and_then(|h| h.get(k)).filter(|n| !n.is_empty()).cloned(),
        };
        let format = TextFormat {
            time: used(time),
            force: used(force),
            separator: match sep {
                Sep::Comma => "comma",
                Sep::Semicolon => "semicolon",
                Sep::Tab => "tab",
                Sep::Space => "whitespace",
            },
            decimal_comma: false,
            index_column_skipped: index_column && time != 0 && force != 0,
        };
        return Ok(Layout { time, force, sep, decimal_comma, format });
    }
    Err(SignalError::Empty {
        file: name.into(),
        reason: "no numeric rows (read: numbers separated by commas, semicolons, tabs or spaces, a decimal point \
                 or, with semicolons, tabs or spaces, a decimal comma; `#` starts a comment)"
            .into(),
    })
}

fn read_text(src: Source, name: &str, opts: &ReadOptions) -> Result<Loaded, SignalError> {
    let mut lay = layout(src, name, opts)?;
    let saw_decimal_comma = std::cell::Cell::new(false);
    let parse_row = |no: usize, line: &str| -> Result<Option<(f64, f64)>, SignalError> {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            return Ok(None);
        }
        let fields = split(l, lay.sep);
        let get = |k: usize| -> Result<Option<f64>, SignalError> {
            match fields.get(k) {
                None => Err(SignalError::Format {
                    file: name.into(),
                    reason: format!("line {no}: {} field(s), column {} missing", fields.len(), k + 1),
                }),
                Some(s) => {
                    if lay.decimal_comma && has_decimal_comma(s) {
                        saw_decimal_comma.set(true);
                    }
                    Ok(number(s, lay.decimal_comma))
                }
            }
        };
        match (get(lay.time)?, get(lay.force)?) {
            (Some(t), Some(f)) => Ok(Some((t, f))),
            // A non-numeric line (the header) is skipped; a NaN text parses as NaN and is caught.
            _ if fields.iter().all(|s| number(s, lay.decimal_comma).is_none()) => Ok(None),
            _ => Err(SignalError::Format { file: name.into(), reason: format!("line {no}: not a number: {l}") }),
        }
    };
    // Pass 1: check every row, find the time range and spacing.
    let mut acc = Accumulator::new(name);
    let mut missing = 0;
    for (no, line) in lines(src, name)? {
        if let Some((t, f)) = parse_row(no, &line?)? {
            if opts.interpolate_nan && f.is_nan() && t.is_finite() {
                missing += 1;
                acc.check(t, 0.0, no)?;
            } else {
                acc.check(t, f, no)?;
            }
        }
    }
    if missing > 0 && missing + 2 > acc.n {
        return Err(SignalError::Empty { file: name.into(), reason: "every force value is NaN".into() });
    }
    acc.finish_scan()?;
    let (t0, dt, n) = acc.grid();
    // Pass 2: onto the grid. Uniform input with n ≤ MAX_GRID is copied; otherwise each grid cell
    // averages the samples inside it, and empty cells are filled by linear interpolation.
    let mut sum = vec![0.0; n];
    let mut cnt = vec![0u32; n];
    for (no, line) in lines(src, name)? {
        if let Some((t, f)) = parse_row(no, &line?)? {
            if f.is_nan() {
                continue; // missing: interpolated below (pass 1 refused it unless asked)
            }
            let k = (((t - t0) / dt).round() as usize).min(n - 1);
            sum[k] += f;
            cnt[k] += 1;
        }
    }
    let mut values: Vec<f64> = sum.iter().zip(&cnt).map(|(s, &c)| if c > 0 { s / c as f64 } else { f64::NAN }).collect();
    // Leading or trailing missing values take the nearest present value.
    if let Some(first) = values.iter().position(|v| !v.is_nan()) {
        let v0 = values[first];
        values[..first].iter_mut().for_each(|v| *v = v0);
    }
    if let Some(last) = values.iter().rposition(|v| !v.is_nan()) {
        let v1 = values[last];
        values[last + 1..].iter_mut().for_each(|v| *v = v1);
    }
    fill_gaps(&mut values);
    lay.format.decimal_comma = saw_decimal_comma.get();
    Ok(Loaded {
        signal: ShearSignal { t0, dt, values },
        format: Some(lay.format),
        rows: acc.n,
        missing_filled: missing,
        resampled: !acc.uniform,
    })
}

fn fill_gaps(v: &mut [f64]) {
    let mut last: Option<usize> = None;
    for i in 0..v.len() {
        if v[i].is_nan() {
            continue;
        }
        if let Some(a) = last {
            if i > a + 1 {
                for k in a + 1..i {
                    let w = (k - a) as f64 / (i - a) as f64;
                    v[k] = v[a] + w * (v[i] - v[a]);
                }
            }
        }
        last = Some(i);
    }
}

/// Streaming checks and grid choice.
struct Accumulator {
    origin: String,
    n: usize,
    t_first: f64,
    t_last: f64,
    min_step: f64,
    max_step: f64,
    uniform: bool,
}

impl Accumulator {
    fn new(origin: &str) -> Self {
        Accumulator {
            origin: origin.into(),
            n: 0,
            t_first: f64::NAN,
            t_last: f64::NAN,
            min_step: f64::INFINITY,
            max_step: 0.0,
            uniform: true,
        }
    }
    fn check(&mut self, t: f64, f: f64, row: usize) -> Result<(), SignalError> {
        if !t.is_finite() || !f.is_finite() {
            return Err(SignalError::NonFinite {
                file: self.origin.clone(),
                row,
                value: if t.is_finite() { f } else { t },
            });
        }
        if self.n > 0 {
            let step = t - self.t_last;
            if step <= 0.0 {
                return Err(SignalError::Time {
                    file: self.origin.clone(),
                    row,
                    reason: if step == 0.0 {
                        format!("time {t} is duplicated")
                    } else {
                        format!("time {t} is earlier than the previous {}", self.t_last)
                    },
                });
            }
            self.min_step = self.min_step.min(step);
            self.max_step = self.max_step.max(step);
        } else {
            self.t_first = t;
        }
        self.t_last = t;
        self.n += 1;
        Ok(())
    }
    fn finish_scan(&mut self) -> Result<(), SignalError> {
        if self.n == 0 {
            return Err(SignalError::Empty { file: self.origin.clone(), reason: "no numeric rows".into() });
        }
        if self.n < crate::MIN_SAMPLES {
            return Err(SignalError::TooShort { file: self.origin.clone(), samples: self.n, needed: crate::MIN_SAMPLES });
        }
        // Uneven: steps differing by more than 1 % (rounding in printed times is allowed).
        self.uniform = self.max_step <= self.min_step * 1.01 && self.n <= MAX_GRID;
        Ok(())
    }
    /// (t0, dt, n) of the uniform grid.
    fn grid(&self) -> (f64, f64, usize) {
        let span = self.t_last - self.t_first;
        let n = self.n.min(MAX_GRID);
        (self.t_first, span / (n - 1) as f64, n)
    }
}

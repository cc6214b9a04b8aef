//! Signal statistics (`slipmap stats`): the statistics we compare with the LAMMPS twin (statistics, not trajectories),
//! computed the same way from either tool's output.

use std::path::Path;

use rustfft::{num_complex::Complex, FftPlanner};
use serde::Serialize;

use crate::StudyError;

/// Signal statistics (units: dyn, s, d).
#[derive(Debug, Serialize)]
pub struct SignalStats {
    pub rows: usize,
    pub duration_s: f64,
    pub mean_f_res_dyn: f64,
    pub std_f_res_dyn: f64,
    pub mean_f_y_dyn: f64,
    /// ⟨F_res⟩ / ⟨F_y⟩.
    pub mu_eff: f64,
    /// Cover height change over the run (d).
    pub cover_dy_d: f64,
    /// Frequency of the largest periodogram peak of F_res above 0 (Hz), and its period (s).
    pub psd_peak_hz: f64,
    pub psd_peak_period_s: f64,
    /// Slip events: drops of F_res from a local maximum by more than half its standard deviation.
    pub events: usize,
    pub median_interval_s: f64,
    pub interval_cv: f64,
    pub median_drop_dyn: f64,
}

/// (t s, F_res dyn, F_y dyn, cover y cm).
pub type Columns = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

/// Read a slipmap signal.csv, or (with `lammps_dt`, s per row) the LAMMPS twin's force file.
pub fn read(file: &Path, lammps_dt: Option<f64>) -> Result<Columns, StudyError> {
    let text = std::fs::read_to_string(file).map_err(|e| StudyError::Invalid(format!("cannot read {}: {e}", file.display())))?;
    let (mut t, mut f, mut fy, mut y) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(|c: char| c == ',' || c.is_whitespace()).filter(|s| !s.is_empty()).collect();
        // As `classify` reads text: a line with no number in it is a header (or a ruler).
        if fields.iter().all(|s| s.parse::<f64>().is_err()) {
            continue;
        }
        let v: Vec<f64> = fields
            .iter()
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| StudyError::Invalid(format!("{}: line {}: not numbers: {line}: {e}", file.display(), n + 1)))?;
        match lammps_dt {
            // step <Fx> <Fy> F_spring x_cover y_cover vx_cover x_tether; F_res = -Fx.
            Some(dt) if v.len() >= 6 => {
                t.push(v[0] * dt);
                f.push(-v[1]);
                fy.push(v[2]);
                y.push(v[5]);
            }
            None if v.len() >= 7 => {
                t.push(v[0]);
                f.push(v[1]);
                fy.push(v[2]);
                y.push(v[5]);
            }
            _ => {
                return Err(StudyError::Invalid(format!(
                    "{}: line {}: expected {} columns",
                    file.display(),
                    n + 1,
                    if lammps_dt.is_some() { 8 } else { 7 }
                )))
            }
        }
    }
    if t.len() < 16 {
        return Err(StudyError::Invalid(format!("{}: {} rows; at least 16 are needed", file.display(), t.len())));
    }
    Ok((t, f, fy, y))
}

pub fn compute(t: &[f64], f: &[f64], fy: &[f64], y: &[f64], d: f64) -> Result<SignalStats, StudyError> {
    let n = f.len();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let mf = mean(f);
    let sd = (f.iter().map(|x| (x - mf).powi(2)).sum::<f64>() / n as f64).sqrt();
    let mfy = mean(fy);
    let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
    // Periodogram (Hann window) of the mean-removed force.
    let m = n.next_power_of_two();
    let mut buf: Vec<Complex<f64>> = (0..m)
        .map(|k| {
            if k < n {
                let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / (n - 1) as f64).cos();
                Complex::new((f[k] - mf) * w, 0.0)
            } else {
                Complex::new(0.0, 0.0)
            }
        })
        .collect();
    FftPlanner::new().plan_fft_forward(m).process(&mut buf);
    let (kmax, _) = (1..m / 2).map(|k| (k, buf[k].norm_sqr())).fold((1, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    let peak_hz = kmax as f64 / (m as f64 * dt);
    // Events: from each local maximum, the drop to the next local minimum.
    let h = 0.5 * sd;
    let (mut times, mut drops) = (Vec::new(), Vec::new());
    let mut k = 1;
    while k + 1 < n {
        if f[k] >= f[k - 1] && f[k] > f[k + 1] {
            let mut j = k + 1;
            while j + 1 < n && f[j + 1] <= f[j] {
                j += 1;
            }
            if f[k] - f[j] > h {
                times.push(t[k]);
                drops.push(f[k] - f[j]);
            }
            k = j;
        }
        k += 1;
    }
    let intervals: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let median = |v: &[f64]| {
        if v.is_empty() {
            return f64::NAN;
        }
        let mut s = v.to_vec();
        s.sort_by(|a, b| a.total_cmp(b));
        s[s.len() / 2]
    };
    let cv = if intervals.len() > 1 {
        let mi = mean(&intervals);
        (intervals.iter().map(|x| (x - mi).powi(2)).sum::<f64>() / intervals.len() as f64).sqrt() / mi
    } else {
        f64::NAN
    };
    Ok(SignalStats {
        rows: n,
        duration_s: t[n - 1] - t[0] + dt,
        mean_f_res_dyn: mf,
        std_f_res_dyn: sd,
        mean_f_y_dyn: mfy,
        mu_eff: mf / mfy,
        cover_dy_d: (y[n - 1] - y[0]) / d,
        psd_peak_hz: peak_hz,
        psd_peak_period_s: 1.0 / peak_hz,
        events: times.len(),
        median_interval_s: median(&intervals),
        interval_cv: cv,
        median_drop_dyn: median(&drops),
    })
}

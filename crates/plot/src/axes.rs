//! Readable axes for the plots: log-axis ticks at round numbers, labels without float noise
//! (no `9.9999999e-5`, no `100.0` twice), and axis names with units from a signal's columns.

/// Ticks for a log axis over [lo, hi]: 1, 2, 5 × 10^k, or every 1…9 × 10^k when that gives fewer
/// than three, plus the ends rounded when even that gives fewer than two (a range inside one step).
/// Each tick is the double nearest the decimal (`2e-3`, not 2 × 0.001).
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Vec::new();
    }
    let within = |mantissas: &[u32]| -> Vec<f64> {
        let (k0, k1) = (lo.log10().floor() as i32 - 1, hi.log10().ceil() as i32 + 1);
        (k0..=k1)
            .flat_map(|k| mantissas.iter().map(move |m| format!("{m}e{k}").parse::<f64>().unwrap_or(f64::NAN)))
            .filter(|v| *v >= lo && *v <= hi)
            .collect()
    };
    let mut t = within(&[1, 2, 5]);
    if t.len() < 3 {
        t = within(&[1, 2, 3, 4, 5, 6, 7, 8, 9]);
    }
    if t.len() < 2 {
        let span = hi - lo;
        t = vec![round_sig(lo + 0.1 * span, 3), round_sig(hi - 0.1 * span, 3)];
        t.dedup();
    }
    t
}

fn round_sig(v: f64, digits: usize) -> f64 {
    format!("{v:.*e}", digits.saturating_sub(1)).parse().unwrap_or(v)
}

/// A tick label: at most three significant digits, trailing zeros dropped; plain decimals from
/// 0.001 to 10⁶, `1e-5` style beyond.
pub fn tick_label(v: &f64) -> String {
    let v = round_sig(*v, 3);
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e6).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Labels for a linear axis over [lo, hi]: enough decimals for ticks about a twentieth of the
/// span apart, trailing zeros dropped, and a tick at zero printed `0`: floating-point noise
/// (−1e-17, −0.0) never shows as "-0.0".
pub fn linear_tick_label(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let span = (hi - lo).abs();
    let decimals = if span > 0.0 && span.is_finite() { (-(span / 20.0).log10()).ceil().clamp(0.0, 12.0) as usize } else { 3 };
    move |v: &f64| {
        if v.abs() <= 1e-9 * span || *v == 0.0 {
            return "0".into();
        }
        let s = format!("{v:.decimals$}");
        let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
        if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
            "0".into()
        } else {
            s
        }
    }
}

/// An axis name with its unit, from a signal column's name: slipmap's own `t_s` is "time (s)",
/// its `f_res_dyn` "force (dyn)" (and its other forces likewise); any other column is named as
/// the file names it.
pub fn column_axis(name: &str) -> String {
    match name {
        "t_s" => "time (s)".into(),
        "f_res_dyn" => "force (dyn)".into(),
        "f_spring_dyn" => "spring force (dyn)".into(),
        "f_y_dyn" => "normal force on the cover (dyn)".into(),
        n => n.to_string(),
    }
}

/// The unit a column's name states, for a time column read from a file: slipmap's own `t_s`,
/// any name ending in `_s` / `_ms` / `_us`, or holding `(s)` / `[s]` (and ms, µs likewise).
/// None when the name says no unit (the file's own time unit, whatever it is).
pub fn column_unit(name: &str) -> Option<&'static str> {
    let lower = name.trim().to_ascii_lowercase();
    for (unit, shown) in [("s", "s"), ("ms", "ms"), ("us", "µs"), ("µs", "µs")] {
        if lower.ends_with(&format!("_{unit}")) || lower.contains(&format!("({unit})")) || lower.contains(&format!("[{unit}]")) {
            return Some(shown);
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_are_round_and_labelled_without_noise() {
        assert_eq!(log_ticks(1e-4, 2.0), vec![1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0]);
        // Inside one decade: every integer multiple.
        assert_eq!(log_ticks(1.3, 5.2), vec![2.0, 3.0, 4.0, 5.0]);
        // Inside one step: the rounded ends, never nothing.
        assert_eq!(log_ticks(0.101, 0.109), vec![0.102, 0.108]);
        let labels: Vec<String> = log_ticks(1e-5, 300.0).iter().map(tick_label).collect();
        assert!(labels.iter().all(|l| l.len() <= 5), "{labels:?}");
        assert!(labels.contains(&"1e-5".to_string()) && labels.contains(&"0.001".to_string()) && labels.contains(&"100".to_string()), "{labels:?}");
        let mut unique = labels.clone();
        unique.dedup();
        assert_eq!(unique, labels);
        assert_eq!(tick_label(&9.9999999e-5), "1e-4");
        assert_eq!(tick_label(&100.00000001), "100");
    }

    #[test]
    fn linear_ticks_never_print_minus_zero() {
        let f = linear_tick_label(-0.15, 0.72);
        assert_eq!(f(&-2.7755575615628914e-17), "0");
        assert_eq!(f(&-0.0), "0");
        assert_eq!(f(&0.35000000000000003), "0.35");
        assert_eq!(f(&-0.1), "-0.1");
        let t = linear_tick_label(4.0, 16.0);
        assert_eq!((t(&6.0), t(&12.5), t(&-1e-15)), ("6".to_string(), "12.5".to_string(), "0".to_string()));
        let wide = linear_tick_label(-3.0e4, 2.0e4);
        assert_eq!((wide(&-10000.0), wide(&-3.6e-12)), ("-10000".to_string(), "0".to_string()));
    }

    #[test]
    fn slipmap_columns_name_their_units() {
        assert_eq!(column_axis("t_s"), "time (s)");
        assert_eq!(column_unit("t_s"), Some("s"));
        assert_eq!(column_unit("time [ms]"), Some("ms"));
        assert_eq!(column_unit("Time (s)"), Some("s"));
        assert_eq!(column_unit("t"), None);
        assert_eq!(column_unit("column 1"), None);
        assert_eq!(column_axis("f_res_dyn"), "force (dyn)");
        assert_eq!(column_axis("Kraft"), "Kraft");
    }
}

/// How a legend entry is drawn.
#[derive(Clone, Copy)]
pub enum Mark {
    Line(plotters::style::RGBColor, u32),
    Dot(plotters::style::RGBColor),
    Dashed(plotters::style::RGBColor),
}

/// A legend in its own area beside a chart, so it never covers data: one row per entry.
pub fn draw_legend<DB: plotters::prelude::DrawingBackend>(
    area: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    entries: &[(String, Mark)],
    top: i32,
) -> Result<(), crate::PlotError>
where
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| crate::PlotError::Draw(format!("{x:?}"));
    for (k, (label, mark)) in entries.iter().enumerate() {
        let y = top + 24 * k as i32;
        match *mark {
            Mark::Line(c, w) => area.draw(&PathElement::new(vec![(8, y), (34, y)], c.stroke_width(w))).map_err(e)?,
            Mark::Dot(c) => area.draw(&Circle::new((21, y), 4, c.filled())).map_err(e)?,
            Mark::Dashed(c) => {
                area.draw(&PathElement::new(vec![(8, y), (16, y)], c.stroke_width(1))).map_err(e)?;
                area.draw(&PathElement::new(vec![(22, y), (30, y)], c.stroke_width(1))).map_err(e)?;
            }
        }
        area.draw(&Text::new(label.clone(), (42, y - 8), ("sans-serif", 14))).map_err(e)?;
    }
    Ok(())
}

//! A classified signal, drawn with the classifier's reasons (`slipmap classify --plot`).

use std::path::Path;

use plotters::prelude::*;
use slipmap_classify::{Report, ShearSignal};

use crate::{font, PlotError};

/// Signal (raw grey, denoised black) with main-slip peaks (red) and troughs (blue), secondary drops
/// (small grey rings: shoulders, ringing) and the stick-stage fits (curved: orange, straight: green)
/// above; the autocorrelation with the period found below (without a period, the autocorrelation
/// and why no period came of it; when it was not computed, why). A record whose slips rise names
/// its slips' ends bottom and top. Axes are named from the columns read
/// (`axes`: time, force), with units for slipmap's own. Legends sit beside the charts; on long
/// records every k-th event marker is drawn (the legend says k).
pub fn plot_classified(path: &Path, sig: &ShearSignal, r: &Report, axes: (&str, &str)) -> Result<(), PlotError> {
    use crate::axes::{column_axis, draw_legend, linear_tick_label, Mark};
    font();
    let (time_axis, force_axis) = (column_axis(axes.0), column_axis(axes.1));
    let root = BitMapBackend::new(path, (1400, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(560);
    let (top, top_key) = top.split_horizontally(1160);
    let (bottom, bottom_key) = bottom.split_horizontally(1160);
    let x = &r.detail.denoised;
    let n = x.len();
    let t = |k: usize| sig.t0 + k as f64 * sig.dt;
    let (lo, hi) = sig.values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let pad = 0.05 * (hi - lo).max(1e-300);
    // A long reason (a dropped start transient, say) would run past the panel at 18 px: the
    // caption shrinks to fit (sans-serif glyphs average about half their size in width).
    let caption = format!("region {} (confidence {:.2}): {}", r.region, r.confidence, r.reason);
    let caption_px = 18f64.min(2.0 * 1140.0 / caption.chars().count().max(1) as f64);
    let mut c = ChartBuilder::on(&top)
        .caption(caption, ("sans-serif", caption_px))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(t(0)..t(n - 1), (lo - pad)..(hi + pad))?;
    c.configure_mesh()
        .x_desc(time_axis.as_str())
        .y_desc(force_axis.as_str())
        .x_label_formatter(&linear_tick_label(t(0), t(n - 1)))
        .y_label_formatter(&linear_tick_label(lo - pad, hi + pad))
        .label_style(("sans-serif", 14))
        .draw()?;
    let stride = (n / 20000).max(1);
    let (grey, orange, green) = (RGBColor(190, 190, 190), RGBColor(240, 140, 0), RGBColor(0, 160, 60));
    c.draw_series(LineSeries::new((0..n).step_by(stride).map(|k| (t(k), sig.values[k])), grey))?;
    c.draw_series(LineSeries::new((0..n).step_by(stride).map(|k| (t(k), x[k])), BLACK))?;
    // At most ~300 markers of each kind: more only hide the signal under them.
    let every = r.detail.events.len().div_ceil(300).max(1);
    let shown = r.detail.events.iter().step_by(every);
    c.draw_series(shown.clone().map(|e| Circle::new((t(e.peak), x[e.peak]), 4, RED.filled())))?;
    c.draw_series(shown.map(|e| Circle::new((t(e.trough), x[e.trough]), 4, BLUE.filled())))?;
    let every2 = r.detail.secondary.len().div_ceil(300).max(1);
    let ring = RGBColor(110, 110, 110);
    // A secondary drop is marked where it starts (classifier 2.12): one inside a main slip — a
    // shoulder's, a rebound's — ends at that slip's trough, where the blue dot already is.
    c.draw_series(r.detail.secondary.iter().step_by(every2).map(|e| Circle::new((t(e.peak), x[e.peak]), 3, ring.stroke_width(1))))?;
    for st in &r.detail.stages {
        let colour = if st.curved { orange } else { green };
        let len = (st.end - st.start).max(1);
        let pts = (0..=16).map(|q| {
            let u = q as f64 / 16.0;
            let y = st.cubic.iter().rev().fold(0.0, |acc, &ci| acc * u + ci);
            (t(st.start + (u * len as f64) as usize), y)
        });
        c.draw_series(LineSeries::new(pts, colour.stroke_width(2)))?;
    }
    let thinned = if every > 1 { format!(" (1 in {every} shown)") } else { String::new() };
    // A record whose slips rise was analysed negated: its slips start at a bottom (red) and end at
    // a top (blue) of the plotted record; name them by what they are here.
    let (start, end) = if r.slip_direction == "rising" { ("bottom", "top") } else { ("peak", "trough") };
    let thinned2 = if every2 > 1 { format!(" (1 in {every2} shown)") } else { String::new() };
    draw_legend(
        &top_key,
        &[
            ("signal as read".into(), Mark::Line(grey, 1)),
            ("denoised (running median)".into(), Mark::Line(BLACK, 1)),
            (format!("main slip: {start}{thinned}"), Mark::Dot(RED)),
            (format!("main slip: {end}{thinned}"), Mark::Dot(BLUE)),
            (format!("secondary drop: {start}{thinned2}"), Mark::Dot(ring)),
            ("curved stick fit".into(), Mark::Line(orange, 2)),
            ("straight stick fit".into(), Mark::Line(green, 2)),
        ],
        60,
    )?;
    // The autocorrelation with the period found; without a period, the autocorrelation looked at
    // and why no period came of it; when it was not computed at all, why.
    let (acf, lag_step, caption, period) = match (&r.detail.periodicity, &r.detail.no_period) {
        (Some(p), _) => (
            &p.acf,
            p.lag_step,
            format!("autocorrelation: {:.2} at the period {:.4} {}, above {} is regular", p.at_period, p.period * sig.dt, time_unit_words(axes.0), r.autocorrelation.threshold),
            Some(p.period * sig.dt),
        ),
        (None, Some(np)) if !np.acf.is_empty() => (&np.acf, np.lag_step, format!("autocorrelation: no period, {}", np.why), None),
        (None, np) => {
            let why = np.as_ref().map_or("no reason recorded", |np| np.why.as_str());
            bottom.draw(&Text::new(format!("autocorrelation not computed: {why}"), (20, 150), ("sans-serif", 18)))?;
            root.present()?;
            return Ok(());
        }
    };
    let lag = |k: usize| k as f64 * lag_step * sig.dt;
    let pts: Vec<(f64, f64)> = acf.iter().enumerate().map(|(k, &a)| (lag(k), a)).collect();
    let lmax = pts.last().map_or(1.0, |q| q.0).max(1e-300);
    let caption_px = 18f64.min(2.0 * 1140.0 / caption.chars().count().max(1) as f64);
    let mut s = ChartBuilder::on(&bottom)
        .caption(caption, ("sans-serif", caption_px))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..lmax, -1.0..1.05)?;
    s.configure_mesh().x_desc(format!("lag: {time_axis}")).y_desc("autocorrelation").label_style(("sans-serif", 14)).draw()?;
    s.draw_series(LineSeries::new(pts, BLACK))?;
    let mut key = vec![("autocorrelation".into(), Mark::Line(BLACK, 1))];
    if let Some(at) = period {
        s.draw_series(LineSeries::new(vec![(at, -1.0), (at, 1.05)], RED))?;
        key.push(("period found".into(), Mark::Line(RED, 1)));
    }
    draw_legend(&bottom_key, &key, 60)?;
    root.present()?;
    Ok(())
}

/// A period's unit from the time column's name: "s" for `t_s`, else "(in the unit of `t`)".
pub fn time_unit_words(time_column: &str) -> String {
    match crate::axes::column_unit(time_column) {
        Some(u) => u.to_string(),
        None => format!("(in the unit of {time_column})"),
    }
}

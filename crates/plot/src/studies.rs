//! The studies' plots: `accuracy.png` and `stopping.png`.

use plotters::prelude::*;
use slipmap_studies::accuracy::{Point, KNOBS, PROBE_CELLS, SEED_FLOOR};
use slipmap_classify::Region;
use slipmap_studies::stopping::RunSummary;

use crate::PlotError;

/// `accuracy.png`, a 3 × 3 grid: one panel per knob (the error of the ensemble mean of μ_eff against
/// wall time, log-log, with its 95 % interval as a bar; a hollow dot where the interval reaches 0,
/// i.e. the ensemble does not resolve the error), the dt divergence (deterministic, over the first
/// tenth of a cycle and over one cycle), the share of each setting's seeds that give the reference
/// majority's label (one panel per cell), and the legend.
pub fn accuracy_png(points: &[Point], path: &std::path::Path) -> Result<(), PlotError> {
    use crate::axes::{draw_legend, linear_tick_label, log_ticks, tick_label, Mark};
    use crate::drawing_error as e;
    use plotters::coord::combinators::BindKeyPoints;
    crate::font();
    let root = BitMapBackend::new(path, (1500, 1350)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let panels = root.split_evenly((3, 3));
    let colours = [RGBColor(0, 90, 180), RGBColor(200, 60, 0)];
    let floor = 1e-4;
    let span = |pts: &[&Point]| {
        let (lo, hi) = pts.iter().filter(|p| p.wall_s > 0.0).fold((f64::INFINITY, 0.0f64), |(a, b), p| (a.min(p.wall_s), b.max(p.wall_s)));
        if lo.is_finite() && hi > 0.0 { (lo / 1.5, hi * 1.5) } else { (0.1, 10.0) }
    };
    for (panel, knob) in panels.iter().zip(KNOBS.iter()) {
        let pts: Vec<&Point> =
            points.iter().filter(|p| p.knob == knob.name && p.setting != knob.reference && p.seeds > 0).collect();
        let (wmin, wmax) = span(&pts);
        // Ticks chosen here: a range inside one decade got no labels at all from plotters.
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("{} (reference {})", knob.name, knob.reference), ("sans-serif", 17))
            .margin(12)
            .x_label_area_size(38)
            .y_label_area_size(55)
            .build_cartesian_2d(
                (wmin..wmax).log_scale().with_key_points(log_ticks(wmin, wmax)),
                (floor..20.0f64).log_scale().with_key_points(vec![1e-4, 1e-3, 0.01, 0.1, 1.0, 10.0]),
            )
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("wall time of one run (s)")
            .y_desc("ensemble mean: |Δμ_eff| / μ_eff")
            .x_label_formatter(&tick_label)
            .y_label_formatter(&|v| if *v <= 1e-4 { "≤ 1e-4".into() } else { tick_label(v) })
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(e)?;
        for (c, (cell, _, _)) in PROBE_CELLS.iter().enumerate() {
            let mut series: Vec<&&Point> = pts.iter().filter(|p| p.cell == *cell).collect();
            series.sort_by(|a, b| a.wall_s.total_cmp(&b.wall_s));
            let col = colours[c];
            // A small sideways offset per cell, so the two cells' bars do not hide each other.
            let shift = if c == 0 { 0.97 } else { 1.03 };
            let xy: Vec<(f64, f64)> = series.iter().map(|p| (p.wall_s * shift, p.mu_eff_error.max(floor))).collect();
            chart.draw_series(LineSeries::new(xy, col.stroke_width(2))).map_err(e)?;
            for p in &series {
                let x = p.wall_s * shift;
                let at = (x, p.mu_eff_error.max(floor));
                if p.mu_eff_ci.is_finite() {
                    let (lo, hi) = ((p.mu_eff_error - p.mu_eff_ci).max(floor), (p.mu_eff_error + p.mu_eff_ci).max(floor));
                    chart.draw_series(std::iter::once(PathElement::new(vec![(x, lo), (x, hi)], col.stroke_width(1)))).map_err(e)?;
                }
                let size = if p.is_default { 8 } else { 5 };
                let resolved = p.mu_eff_ci.is_finite() && p.mu_eff_error - p.mu_eff_ci > 0.0;
                let style = if resolved { col.filled() } else { WHITE.filled() };
                chart.draw_series(std::iter::once(Circle::new(at, size, style))).map_err(e)?;
                chart.draw_series(std::iter::once(Circle::new(at, size, col.stroke_width(2)))).map_err(e)?;
                let label = if p.is_default && knob.name == "dt_fraction" { format!("{} = quick, full", p.setting) } else { format!("{}", p.setting) };
                chart.draw_series(std::iter::once(Text::new(label, (x * 1.04, p.mu_eff_error.max(floor) * 1.15), ("sans-serif", 11)))).map_err(e)?;
            }
        }
    }
    // The dt divergence: deterministic (one packing for every dt); its slope is the order.
    let dt_knob = &KNOBS[0];
    let div: Vec<&Point> = points
        .iter()
        .filter(|p| p.knob == dt_knob.name && p.setting != dt_knob.reference && p.divergence.iter().any(|d| d.is_finite()))
        .collect();
    {
        let vals: Vec<f64> = div.iter().flat_map(|p| p.divergence.iter().cloned()).filter(|d| d.is_finite() && *d > 0.0).collect();
        let (lo, hi) = vals.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        let (lo, hi) = if lo.is_finite() { (lo / 3.0, hi * 3.0) } else { (1e-6, 1.0) };
        let (x0, x1) = (15.0f64, 150.0f64);
        let mut chart = ChartBuilder::on(&panels[5])
            .caption("dt: divergence from t_c/200, same packing", ("sans-serif", 17))
            .margin(12)
            .x_label_area_size(38)
            .y_label_area_size(55)
            .build_cartesian_2d((x0..x1).log_scale().with_key_points(vec![20.0, 35.0, 50.0, 100.0]), (lo..hi).log_scale().with_key_points(log_ticks(lo, hi)))
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("dt fraction (dt = t_c / fraction)")
            .y_desc("RMS ΔF_res / RMS F_res")
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label)
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(e)?;
        for (c, (cell, _, _)) in PROBE_CELLS.iter().enumerate() {
            let mut series: Vec<&&Point> = div.iter().filter(|p| p.cell == *cell).collect();
            series.sort_by(|a, b| a.setting.total_cmp(&b.setting));
            for (w, dashed) in [(0usize, false), (1usize, true)] {
                let xy: Vec<(f64, f64)> = series.iter().filter(|p| p.divergence.get(w).is_some_and(|d| d.is_finite() && *d > 0.0)).map(|p| (p.setting, p.divergence[w])).collect();
                if dashed {
                    chart.draw_series(DashedLineSeries::new(xy.clone(), 6, 4, colours[c].stroke_width(2))).map_err(e)?;
                } else {
                    chart.draw_series(LineSeries::new(xy.clone(), colours[c].stroke_width(2))).map_err(e)?;
                }
                chart.draw_series(xy.iter().map(|&at| Circle::new(at, 4, colours[c].filled()))).map_err(e)?;
            }
        }
        // Slopes dt¹ (dotted) and dt² (dashed) through the first cell's 0.1-cycle point at t_c/35,
        // for the eye (t_c/20 is at the edge of stability, so no guide starts there).
        if let Some(p) = div.iter().find(|p| p.setting == 35.0 && p.divergence[0].is_finite() && p.divergence[0] > 0.0) {
            let y35 = p.divergence[0] * 2.0;
            let grey = RGBColor(120, 120, 120);
            for (order, on, off) in [(1, 1, 3), (2, 5, 3)] {
                let line: Vec<(f64, f64)> = [35.0f64, 100.0].iter().map(|&f| (f, y35 * (35.0 / f).powi(order))).collect();
                chart.draw_series(DashedLineSeries::new(line, on, off, grey.stroke_width(1))).map_err(e)?;
            }
        }
    }
    // The labels: the share of each setting's seeds that give the reference ensemble's majority.
    let knob_colours = [RGBColor(0, 120, 60), RGBColor(150, 0, 150), RGBColor(110, 110, 110), RGBColor(210, 140, 0), RGBColor(0, 150, 190)];
    for (c, (cell, _, _)) in PROBE_CELLS.iter().enumerate() {
        let pts: Vec<&Point> = points.iter().filter(|p| p.cell == *cell && p.knob != SEED_FLOOR && p.seeds > 0).collect();
        let (wmin, wmax) = span(&pts);
        let mut chart = ChartBuilder::on(&panels[6 + c])
            .caption(format!("{cell}: seeds giving the reference's label"), ("sans-serif", 17))
            .margin(12)
            .x_label_area_size(38)
            .y_label_area_size(45)
            .build_cartesian_2d((wmin..wmax).log_scale().with_key_points(log_ticks(wmin, wmax)), -0.05..1.05f64)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("wall time of one run (s)")
            .y_desc("share of seeds")
            .x_label_formatter(&tick_label)
            .y_label_formatter(&linear_tick_label(0.0, 1.0))
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(e)?;
        for (k, knob) in KNOBS.iter().enumerate() {
            let mut series: Vec<&&Point> = pts.iter().filter(|p| p.knob == knob.name).collect();
            series.sort_by(|a, b| a.wall_s.total_cmp(&b.wall_s));
            let col = knob_colours[k];
            chart.draw_series(LineSeries::new(series.iter().map(|p| (p.wall_s, p.label_share)), col.stroke_width(2))).map_err(e)?;
            for p in &series {
                // Filled: the ensemble majority is the reference's; hollow: it is not.
                let style = if p.majority == p.reference_majority { col.filled() } else { WHITE.filled() };
                let size = if p.is_default { 7 } else { 4 };
                chart.draw_series(std::iter::once(Circle::new((p.wall_s, p.label_share), size, style))).map_err(e)?;
                chart.draw_series(std::iter::once(Circle::new((p.wall_s, p.label_share), size, col.stroke_width(2)))).map_err(e)?;
            }
        }
    }
    // One legend for all panels, in the last one: none covers data.
    let mut entries = Vec::new();
    for (c, (cell, _, _)) in PROBE_CELLS.iter().enumerate() {
        entries.push((format!("{cell}: ensemble mean's error, bar = 95 % interval"), Mark::Line(colours[c], 2)));
    }
    entries.push(("hollow dot: the interval reaches 0 (not resolved)".into(), Mark::Dot(RGBColor(150, 150, 150))));
    entries.push(("large dot: the default setting; text: the setting".into(), Mark::Dot(BLACK)));
    entries.push(("dt panel: solid 0.1 cycle, dashed 1; grey: dt (dotted), dt² (dashed)".into(), Mark::Dashed(RGBColor(120, 120, 120))));
    for (k, knob) in KNOBS.iter().enumerate() {
        entries.push((format!("labels: {} (hollow: majority differs)", knob.name), Mark::Line(knob_colours[k], 2)));
    }
    draw_legend(&panels[8], &entries, 20)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Left: each long run's streaming label over time (bars in the region's colour, pale while the
/// confidence is below 0.8, a dot for the long run's final label); right: the fraction of runs
/// whose label has stopped changing, per final region. Both keys sit in a strip below the
/// charts, never on the data; cycles are expected slip cycles, d/V each.
pub fn stopping_png(runs: &[RunSummary], path: &std::path::Path) -> Result<(), PlotError> {
    use crate::axes::{draw_legend, linear_tick_label, log_ticks, tick_label, Mark};
    use crate::drawing_error as e;
    use plotters::coord::combinators::BindKeyPoints;
    crate::font();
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
            let c = crate::diagram::colour(w[0].1).mix(if w[0].2 >= slipmap_classify::SURE_CONFIDENCE { 1.0 } else { 0.35 });
            chart.draw_series(std::iter::once(Rectangle::new([(w[0].0.max(0.1), y + 0.1), (w[1].0.max(0.1), y + 0.9)], c.filled()))).map_err(e)?;
        }
        if let Some(last) = r.evaluations.last() {
            let at = (last.0.max(0.1), y + 0.5);
            chart.draw_series(std::iter::once(Circle::new(at, 4, crate::diagram::colour(r.region).filled()))).map_err(e)?;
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
        let col = crate::diagram::colour(*region);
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

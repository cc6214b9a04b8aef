//! The studies' plots: `accuracy.png` and `stopping.png`.

use plotters::prelude::*;
use slipmap_studies::accuracy::{Point, KNOBS, PROBE_CELLS, SEED_FLOOR};
use slipmap_classify::Region;
use slipmap_studies::stopping::RunSummary;

use crate::PlotError;

/// `accuracy.png`: error against wall time, log-log, one panel per knob, defaults marked.
pub fn accuracy_png(points: &[Point], path: &std::path::Path) -> Result<(), PlotError> {
    use crate::axes::{draw_legend, log_ticks, tick_label, Mark};
    use crate::drawing_error as e;
    use plotters::coord::combinators::BindKeyPoints;
    crate::font();
    let root = BitMapBackend::new(path, (1500, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let panels = root.split_evenly((2, 3));
    let colours = [RGBColor(0, 90, 180), RGBColor(200, 60, 0)];
    for (panel, knob) in panels.iter().zip(KNOBS.iter()) {
        let pts: Vec<&Point> =
            points.iter().filter(|p| p.knob == knob.name && p.setting != knob.reference && p.seeds > 0).collect();
        let floor = 1e-4;
        let (wmin, wmax) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| (a.min(p.wall_s), b.max(p.wall_s)));
        let (wmin, wmax) = if wmin.is_finite() && wmax > 0.0 { (wmin / 1.5, wmax * 1.5) } else { (0.1, 10.0) };
        // Ticks chosen here: a range inside one decade got no labels at all from plotters.
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("{} (reference {})", knob.name, knob.reference), ("sans-serif", 17))
            .margin(12)
            .x_label_area_size(38)
            .y_label_area_size(55)
            .build_cartesian_2d(
                (wmin..wmax).log_scale().with_key_points(log_ticks(wmin, wmax)),
                (floor..2.0f64).log_scale().with_key_points(vec![1e-4, 1e-3, 0.01, 0.1, 1.0]),
            )
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("wall time of one run (s)")
            .y_desc("|Δμ_eff| / μ_eff")
            .x_label_formatter(&tick_label)
            .y_label_formatter(&|v| if *v <= 1e-4 { "≤ 1e-4".into() } else { tick_label(v) })
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(e)?;
        for (c, (cell, _, _)) in PROBE_CELLS.iter().enumerate() {
            // The seed-to-seed floor of this cell, dashed.
            if let Some(f) = points.iter().find(|p| p.knob == SEED_FLOOR && p.cell == *cell) {
                let y = f.mu_eff_error.max(floor);
                chart.draw_series(DashedLineSeries::new(vec![(wmin, y), (wmax, y)], 6, 4, colours[c].stroke_width(1))).map_err(e)?;
            }
            let mut series: Vec<&&Point> = pts.iter().filter(|p| p.cell == *cell).collect();
            series.sort_by(|a, b| a.wall_s.total_cmp(&b.wall_s));
            let xy: Vec<(f64, f64)> = series.iter().map(|p| (p.wall_s, p.mu_eff_error.max(floor))).collect();
            let col = colours[c];
            chart.draw_series(LineSeries::new(xy.clone(), col.stroke_width(2))).map_err(e)?;
            for p in &series {
                let at = (p.wall_s, p.mu_eff_error.max(floor));
                let size = if p.is_default { 8 } else { 4 };
                chart.draw_series(std::iter::once(Circle::new(at, size, col.filled()))).map_err(e)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        if p.is_default && knob.name == "dt_fraction" { format!("{} = quick, full", p.setting) } else { format!("{}", p.setting) },
                        at,
                        ("sans-serif", 11),
                    )))
                    .map_err(e)?;
            }
        }
    }
    // One legend for all panels, in the sixth (empty) one: none covers data.
    if let Some(key) = panels.get(KNOBS.len()) {
        let mut entries = Vec::new();
        for (c, (cell, _, _)) in PROBE_CELLS.iter().enumerate() {
            entries.push((format!("{cell}: error against the knob's reference"), Mark::Line(colours[c], 2)));
            entries.push((format!("{cell}: seed-to-seed scatter at the defaults"), Mark::Dashed(colours[c])));
        }
        entries.push(("large dot: the default setting; labels: the setting".into(), Mark::Dot(BLACK)));
        entries.push(("errors below 1e-4 are drawn at 1e-4".into(), Mark::Dot(RGBColor(150, 150, 150))));
        draw_legend(key, &entries, 60)?;
    }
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

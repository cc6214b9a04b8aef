//! Phase diagrams like the paper's (log-log: shear rate in d/s across, K_c in g/s² up, ∞ drawn at
//! 100), and figure 5 (example signals of regions II, IV and III).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use slipmap_classify::Region;
use slipmap_engine::Stiffness;

use crate::axes::{linear_tick_label, log_ticks, tick_label};
use slipmap_sweep::{CellRegion, Diagram, DiagramCell, RunStatus, SeedLabel, SignalChoice};

use crate::PlotError;
use plotters::coord::combinators::BindKeyPoints;

/// M of the springs-in-series estimate (PHYSICS.md §6): the cover and the grains it drags, g,
/// of the paper's cell.
pub const PAPER_MOVING_MASS_G: f64 = 2.539;

/// Where ∞ is drawn on the K_c axis.
pub const INF_AT: f64 = 100.0;

pub fn colour(r: Region) -> RGBColor {
    match r {
        Region::I => RGBColor(31, 119, 180),
        Region::II => RGBColor(214, 39, 40),
        Region::III => RGBColor(44, 160, 44),
        Region::IV => RGBColor(148, 103, 189),
        Region::V => RGBColor(255, 127, 14),
        Region::Steady => RGBColor(23, 190, 207),
        Region::Undetermined => RGBColor(150, 150, 150),
    }
}

/// K_c ticks: 1-2-5 up to 50, then ∞ at INF_AT (values above it are not K_c values).
fn kc_ticks() -> Vec<f64> {
    let mut t: Vec<f64> = log_ticks(0.2, 300.0).into_iter().filter(|v| *v <= INF_AT / 2.0).collect();
    t.push(INF_AT);
    t
}

fn kc_y(k: Stiffness) -> f64 {
    match k {
        Stiffness::Finite(x) => x,
        Stiffness::Infinite => INF_AT,
    }
}

/// The springs-in-series estimate (PHYSICS.md §6): K_e = 1/(1/K_c + 1/K_d), ω = √(K_e/M) with
/// M = cover + grains; the rate at which the drive time d/V equals the period, V/d = ω/2π.
pub fn series_rate(kc: f64, kd: f64, m: f64) -> f64 {
    let ke = 1.0 / (1.0 / kc + 1.0 / kd);
    (ke / m).sqrt() / (2.0 * std::f64::consts::PI)
}

/// Marker size for a cell whose majority has share `agreement`: full (1) when every seed agrees,
/// down to 0.4 at one half, so a split ensemble reads as a small marker (0.52 at 60 %, still
/// larger than an undetermined cell's dot).
pub fn agreement_scale(agreement: f64) -> f64 {
    0.4 + 0.6 * ((agreement - 0.5) / 0.5).clamp(0.0, 1.0)
}

fn marker<DB: DrawingBackend>(region: CellRegion, failed: bool, p: (i32, i32), scale: f64) -> DynElement<'static, DB, (i32, i32)> {
    let z = |r: f64| ((r * scale).round() as i32).max(2);
    if failed {
        return Cross::new(p, 6, BLACK.stroke_width(2)).into_dyn();
    }
    let region = match region {
        // No region has most seeds: an open black square, always full size.
        CellRegion::Mixed => {
            return Rectangle::new([(p.0 - 8, p.1 - 8), (p.0 + 8, p.1 + 8)], BLACK.stroke_width(2)).into_dyn();
        }
        CellRegion::Region(r) => r,
    };
    let col = colour(region);
    match region {
        Region::I => Circle::new(p, z(9.0), col.filled()).into_dyn(),
        Region::II => TriangleMarker::new(p, z(10.0), col.filled()).into_dyn(),
        Region::III => Cross::new(p, z(9.0), col.stroke_width(4)).into_dyn(),
        Region::IV => {
            let h = z(8.0);
            Rectangle::new([(p.0 - h, p.1 - h), (p.0 + h, p.1 + h)], col.filled()).into_dyn()
        }
        Region::V => Circle::new(p, z(9.0), col.stroke_width(3)).into_dyn(),
        // Steady sliding (no stick-slip): an open diamond.
        Region::Steady => {
            let h = z(10.0);
            PathElement::new(vec![(p.0, p.1 - h), (p.0 + h, p.1), (p.0, p.1 + h), (p.0 - h, p.1), (p.0, p.1 - h)], col.stroke_width(3)).into_dyn()
        }
        Region::Undetermined => Circle::new(p, z(4.0), col.filled()).into_dyn(),
    }
}

/// The second, small marker: a black dot above right of a cell whose majority is undecided (it
/// ran to its cap of seeds without the Wilson bound deciding).
fn undecided_dot<DB: DrawingBackend>(p: (i32, i32)) -> DynElement<'static, DB, (i32, i32)> {
    Circle::new((p.0 + 11, p.1 - 11), 3, BLACK.filled()).into_dyn()
}

fn draw_diagram<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, d: &Diagram, overlay: Option<f64>) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| PlotError::Draw(format!("{x:?}"));
    crate::font();
    area.fill(&WHITE).map_err(e)?;
    let (w, _) = area.dim_in_pixel();
    let (left, right) = area.split_horizontally(w.saturating_sub(260));
    let (rmin, rmax) = d.cells.iter().fold((f64::INFINITY, 0.0f64), |(a, b), c| (a.min(c.rate), b.max(c.rate)));
    let (rmin, rmax) = if rmin.is_finite() { (rmin / 2.0, rmax * 2.0) } else { (0.1, 1000.0) };
    let signal = match d.signal {
        SignalChoice::Grains => "grains' force",
        SignalChoice::Spring => "spring force",
        SignalChoice::GrainsLowpass => "grains' force through the sensor",
    };
    let mut chart = ChartBuilder::on(&left)
        .caption(format!("{} ({} fidelity, {signal})", d.title, d.fidelity), ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(
            (rmin..rmax).log_scale().with_key_points(log_ticks(rmin, rmax)),
            (0.2f64..300.0).log_scale().with_key_points(kc_ticks()),
        )
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("shear rate V/d (d/s)")
        .y_desc("K_c (g/s²)")
        .x_label_formatter(&tick_label)
        .y_label_formatter(&|y| if (*y - INF_AT).abs() < 1e-9 { "∞".into() } else { tick_label(y) })
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(e)?;
    if let Some(kd) = overlay {
        // PHYSICS.md §6: the K_c ~ K_d line, and V/d = √(K_e/M)/2π where it falls in range.
        let m = PAPER_MOVING_MASS_G;
        let pts: Vec<(f64, f64)> = (0..200)
            .map(|i| 0.2 * (1500.0f64).powf(i as f64 / 199.0))
            .map(|kc| (series_rate(kc, kd, m), kc))
            .filter(|p| p.0 > rmin && p.0 < rmax)
            .collect();
        chart.draw_series(LineSeries::new(pts, BLACK.stroke_width(1))).map_err(e)?;
        chart.draw_series(LineSeries::new(vec![(rmin, kd), (rmax, kd)], BLACK.mix(0.6).stroke_width(1))).map_err(e)?;
        chart
            .draw_series(std::iter::once(Text::new(format!("K_c = K_d = {kd:.3}"), (rmin * 1.1, kd * 1.12), ("sans-serif", 13))))
            .map_err(e)?;
    }
    for c in &d.cells {
        let y = kc_y(c.kc);
        let p = chart.backend_coord(&(c.rate, y));
        left.draw(&marker::<DB>(c.region, c.all_failed(), p, agreement_scale(c.agreement))).map_err(e)?;
        if !c.decided && c.seeds_run > 1 {
            left.draw(&undecided_dot::<DB>(p)).map_err(e)?;
        }
    }
    // Legend beside the chart: the regions, then what size and the dot mean.
    let reg = CellRegion::Region;
    let mut rows: Vec<(CellRegion, bool, f64, String)> = [Region::I, Region::II, Region::III, Region::IV, Region::V]
        .into_iter()
        .map(|r| (reg(r), false, 1.0, format!("region {r}")))
        .collect();
    rows.push((reg(Region::Steady), false, 1.0, "steady sliding".into()));
    rows.push((CellRegion::Mixed, false, 1.0, format!("mixed: no region > {:.0} % of seeds", 100.0 * d.ensemble.majority_above)));
    rows.push((reg(Region::Undetermined), false, 1.0, "undetermined (short or coarse)".into()));
    rows.push((reg(Region::Undetermined), true, 1.0, "stopped: overlap > d/4".into()));
    for a in [1.0, 0.8, 0.6] {
        rows.push((reg(Region::II), false, a, format!("majority of {:.0} % of seeds", 100.0 * a)));
    }
    for (k, (r, failed, scale, label)) in rows.iter().enumerate() {
        let y = 60 + 28 * k as i32;
        right.draw(&marker::<DB>(*r, *failed, (20, y), agreement_scale(*scale))).map_err(e)?;
        right.draw(&Text::new(label.clone(), (40, y - 8), ("sans-serif", 14))).map_err(e)?;
    }
    let y = 60 + 28 * rows.len() as i32;
    right.draw(&undecided_dot::<DB>((9, y + 11))).map_err(e)?;
    right.draw(&Text::new(format!("undecided at the cap ({} seed{})", d.ensemble.cap, if d.ensemble.cap == 1 { "" } else { "s" }), (40, y - 8), ("sans-serif", 14))).map_err(e)?;
    rows.push((reg(Region::Undetermined), false, 1.0, String::new()));
    if overlay.is_some() {
        // The overlay's two lines have legend rows too.
        let y = 60 + 28 * rows.len() as i32;
        right.draw(&PathElement::new(vec![(8, y), (34, y)], BLACK.mix(0.6).stroke_width(1))).map_err(e)?;
        right.draw(&Text::new("K_c = K_d (springs in series)".to_string(), (40, y - 8), ("sans-serif", 13))).map_err(e)?;
        right.draw(&PathElement::new(vec![(8, y + 24), (34, y + 24)], BLACK.stroke_width(1))).map_err(e)?;
        right.draw(&Text::new("V/d = √(K_e/M)/2π, where in range".to_string(), (40, y + 16), ("sans-serif", 13))).map_err(e)?;
        rows.push((reg(Region::Undetermined), false, 1.0, String::new()));
    }
    let n = |f: &dyn Fn(&DiagramCell) -> bool| d.cells.iter().filter(|c| f(c)).count();
    let runs: Vec<&SeedLabel> = d.cells.iter().flat_map(|c| &c.seeds).collect();
    let e_ = &d.ensemble;
    let notes = [
        format!("{} cells, {} seed runs", d.cells.len(), runs.len()),
        format!("seeds {}… ({} per cell, up to {})", e_.seed(0), e_.first, e_.cap),
        format!("{} cells undecided, {} mixed", n(&|c| !c.decided && c.seeds_run > 1), n(&|c| c.region == CellRegion::Mixed)),
        format!("{} runs stopped early, {} by the guard", runs.iter().filter(|s| s.stopped_early).count(), runs.iter().filter(|s| s.status != RunStatus::Ok).count()),
        "∞ = constant velocity".to_string(),
    ];
    for (k, t) in notes.iter().enumerate() {
        right.draw(&Text::new(t.clone(), (10, 60 + 28 * rows.len() as i32 + 16 + 20 * k as i32), ("sans-serif", 13))).map_err(e)?;
    }
    Ok(())
}

/// Draw `DIR/<stem>.png` and `.svg`: each cell's majority region, sized by its agreement.
pub fn plot_diagram(d: &Diagram, out_stem: &Path, overlay: Option<f64>) -> Result<(), PlotError> {
    let first = d;
    let png = out_stem.with_extension("png");
    let svg = out_stem.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, (1200, 700)).into_drawing_area();
        draw_diagram(&root, first, overlay)?;
        root.present().map_err(crate::drawing_error)?;
    }
    {
        let root = SVGBackend::new(&svg, (1200, 700)).into_drawing_area();
        draw_diagram(&root, first, overlay)?;
        root.present().map_err(crate::drawing_error)?;
    }
    Ok(())
}

/// One example signal for figure 5.
pub struct Example {
    pub region: Region,
    pub label: String,
    pub t: Vec<f64>,
    pub f: Vec<f64>,
}

/// Figure 5: example signals of regions II, IV and III stacked, each on its own force range
/// (padded so no stroke is clipped), each with its key beside the chart.
pub fn plot_examples(examples: &[Example], missing: &[Region], out_stem: &Path) -> Result<(), PlotError> {
    crate::font();
    let png = out_stem.with_extension("png");
    let svg = out_stem.with_extension("svg");
    draw_examples(BitMapBackend::new(&png, (1000, 800)).into_drawing_area(), examples, missing)?;
    draw_examples(SVGBackend::new(&svg, (1000, 800)).into_drawing_area(), examples, missing)?;
    Ok(())
}

fn draw_examples<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, examples: &[Example], missing: &[Region]) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| PlotError::Draw(format!("{x:?}"));
    root.fill(&WHITE).map_err(e)?;
    let title = if missing.is_empty() {
        "Fig. 5: example signals of regions II, IV and III from the sweeps".to_string()
    } else {
        format!("Fig. 5: example signals from the sweeps (no cell in region {} found)", missing.iter().map(|r| r.name()).collect::<Vec<_>>().join(", "))
    };
    let areas = root.titled(&title, ("sans-serif", 20)).map_err(e)?;
    let panels = areas.split_evenly((examples.len().max(1), 1));
    for (ex, panel) in examples.iter().zip(panels.iter()) {
        let (area, key) = panel.split_horizontally(panel.dim_in_pixel().0 as i32 - 150);
        let (lo, hi) = ex.f.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let (lo, hi) = if lo.is_finite() { (lo, hi.max(lo + 1e-12)) } else { (0.0, 1.0) };
        let pad = 0.05 * (hi - lo);
        let t0 = ex.t.first().copied().unwrap_or(0.0);
        let t1 = ex.t.last().copied().unwrap_or(1.0).max(t0 + 1e-9);
        let mut c = ChartBuilder::on(&area)
            .caption(&ex.label, ("sans-serif", 15))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
            .map_err(e)?;
        c.configure_mesh()
            .x_desc("time (s)")
            .y_desc("F_res (dyn)")
            .x_label_formatter(&linear_tick_label(t0, t1))
            .y_label_formatter(&linear_tick_label(lo - pad, hi + pad))
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(e)?;
        // One pixel wide: plotters draws a wider polyline as a polygon with mitred joins and no
        // miter limit, so a drop and rise within one pixel column (a contact spike of the grains'
        // force) drew a spike far outside the chart, below its axis.
        c.draw_series(LineSeries::new(ex.t.iter().copied().zip(ex.f.iter().copied()), colour(ex.region).stroke_width(1))).map_err(e)?;
        crate::axes::draw_legend(&key, &[(format!("F_res, region {}", ex.region), crate::axes::Mark::Line(colour(ex.region), 1))], 40)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::agreement_scale;

    #[test]
    fn a_marker_shrinks_with_its_cells_agreement() {
        assert_eq!(agreement_scale(1.0), 1.0);
        assert!((agreement_scale(0.5) - 0.4).abs() < 1e-12 && agreement_scale(0.2) == agreement_scale(0.5));
        let (a60, a80) = (agreement_scale(0.6), agreement_scale(0.8));
        assert!(0.4 < a60 && a60 < a80 && a80 < 1.0);
        // A 60 % circle (9 px at full size) stays larger than an undetermined cell's 4 px dot.
        assert!(9.0 * a60 > 4.0);
    }
}

//! Phase diagrams like the paper's (log-log: shear rate in d/s across, K_c in g/s² up, ∞ drawn at
//! 100), and figure 5 (example signals of regions II, IV and III).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use slipmap_classify::Region;
use slipmap_engine::Stiffness;

use crate::runner::Diagram;

/// Where ∞ is drawn on the K_c axis.
pub const INF_AT: f64 = 100.0;

pub fn colour(r: Region) -> RGBColor {
    match r {
        Region::I => RGBColor(31, 119, 180),
        Region::II => RGBColor(214, 39, 40),
        Region::III => RGBColor(44, 160, 44),
        Region::IV => RGBColor(148, 103, 189),
        Region::V => RGBColor(255, 127, 14),
        Region::Undetermined => RGBColor(150, 150, 150),
    }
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

fn draw_diagram<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, d: &Diagram, overlay: Option<f64>) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    crate::cli_classify::font();
    area.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let (rmin, rmax) = d.cells.iter().fold((f64::INFINITY, 0.0f64), |(a, b), c| (a.min(c.rate), b.max(c.rate)));
    let (rmin, rmax) = if rmin.is_finite() { (rmin / 2.0, rmax * 2.0) } else { (0.1, 1000.0) };
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{} — {} fidelity, classifying the {} force", d.title, d.fidelity, match d.signal { crate::plan::SignalChoice::Grains => "grains'", crate::plan::SignalChoice::Spring => "spring" }), ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((rmin..rmax).log_scale(), (0.3f64..300.0).log_scale())
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    chart
        .configure_mesh()
        .x_desc("shear rate V/d (d/s)")
        .y_desc("K_c (g/s²)")
        .y_label_formatter(&|y| if (*y - INF_AT).abs() < 1e-9 { "∞".into() } else { format!("{y}") })
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    if let Some(kd) = overlay {
        let m = 2.539; // cover + grains (g), PHYSICS.md §6
        let pts: Vec<(f64, f64)> = (0..200)
            .map(|i| 0.3 * (1000.0f64).powf(i as f64 / 199.0))
            .map(|kc| (series_rate(kc, kd, m), kc))
            .filter(|p| p.0 > rmin && p.0 < rmax)
            .collect();
        chart
            .draw_series(LineSeries::new(pts, BLACK.stroke_width(1)))
            .map_err(|e| anyhow::anyhow!("{e:?}"))?
            .label(format!("springs in series: V/d = √(K_e/M)/2π, K_d = {kd}"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        chart
            .draw_series(LineSeries::new(vec![(rmin, kd), (rmax, kd)], BLACK.mix(0.5).stroke_width(1)))
            .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    }
    for region in [Region::I, Region::II, Region::III, Region::IV, Region::V, Region::Undetermined] {
        let pts: Vec<(f64, f64)> = d.cells.iter().filter(|c| c.region == region).map(|c| (c.rate, kc_y(c.kc))).collect();
        let col = colour(region);
        let series = chart
            .draw_series(pts.iter().map(|&p| -> DynElement<DB, (f64, f64)> {
                match region {
                    Region::I => Circle::new(p, 9, col.filled()).into_dyn(),
                    Region::II => TriangleMarker::new(p, 10, col.filled()).into_dyn(),
                    Region::III => Cross::new(p, 9, col.stroke_width(3)).into_dyn(),
                    Region::IV => Rectangle::new([(p.0 / 1.08, p.1 / 1.08), (p.0 * 1.08, p.1 * 1.08)], col.filled()).into_dyn(),
                    Region::V => Circle::new(p, 9, col.stroke_width(3)).into_dyn(),
                    Region::Undetermined => Circle::new(p, 4, col.filled()).into_dyn(),
                }
            }))
            .map_err(|e| anyhow::anyhow!("{e:?}"))?;
        if !pts.is_empty() {
            let label = if region == Region::Undetermined { "undetermined".to_string() } else { format!("region {region}") };
            series.label(label).legend(move |(x, y)| Circle::new((x + 10, y), 6, col.filled()));
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e:?}"))?;
    Ok(())
}

/// Draw `DIR/<stem>.png` and `.svg`. With several seeds a cell shows the first seed's region
/// (all seeds are in diagram.json).
pub fn plot_diagram(d: &Diagram, out_stem: &Path, overlay: Option<f64>) -> anyhow::Result<()> {
    let mut first = d.clone();
    first.cells.retain(|c| c.seed == d.cells.iter().map(|c| c.seed).min().unwrap_or(1));
    let png = out_stem.with_extension("png");
    let svg = out_stem.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, (1000, 700)).into_drawing_area();
        draw_diagram(&root, &first, overlay)?;
        root.present().map_err(|e| anyhow::anyhow!("{e:?}"))?;
    }
    {
        let root = SVGBackend::new(&svg, (1000, 700)).into_drawing_area();
        draw_diagram(&root, &first, overlay)?;
        root.present().map_err(|e| anyhow::anyhow!("{e:?}"))?;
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

/// Figure 5: example signals of regions II, IV and III stacked, each normalised to its range.
pub fn plot_examples(examples: &[Example], missing: &[Region], out_stem: &Path) -> anyhow::Result<()> {
    crate::cli_classify::font();
    let png = out_stem.with_extension("png");
    let svg = out_stem.with_extension("svg");
    draw_examples(BitMapBackend::new(&png, (1000, 800)).into_drawing_area(), examples, missing)?;
    draw_examples(SVGBackend::new(&svg, (1000, 800)).into_drawing_area(), examples, missing)?;
    Ok(())
}

fn draw_examples<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, examples: &[Example], missing: &[Region]) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{x:?}");
    root.fill(&WHITE).map_err(e)?;
    let title = if missing.is_empty() {
        "Fig. 5: example signals of regions II, IV and III from the sweeps".to_string()
    } else {
        format!("Fig. 5: example signals from the sweeps (no cell in region {} found)", missing.iter().map(|r| r.name()).collect::<Vec<_>>().join(", "))
    };
    let areas = root.titled(&title, ("sans-serif", 20)).map_err(e)?;
    let panels = areas.split_evenly((examples.len().max(1), 1));
    for (ex, area) in examples.iter().zip(panels.iter()) {
        let (lo, hi) = ex.f.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let t0 = ex.t.first().copied().unwrap_or(0.0);
        let t1 = ex.t.last().copied().unwrap_or(1.0).max(t0 + 1e-9);
        let mut c = ChartBuilder::on(area)
            .caption(&ex.label, ("sans-serif", 15))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, lo..hi.max(lo + 1e-12))
            .map_err(e)?;
        c.configure_mesh().x_desc("t (s)").y_desc("F_res (dyn)").label_style(("sans-serif", 12)).draw().map_err(e)?;
        c.draw_series(LineSeries::new(ex.t.iter().copied().zip(ex.f.iter().copied()), colour(ex.region).stroke_width(2))).map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

//! A snapshot of the cell with its force chains (`slipmap run --snapshot`).

use std::path::Path;

use plotters::prelude::*;
use slipmap_engine::{DiskKind, World};

use crate::PlotError;

/// A PNG of the cell: grains grey, cover and blades blue, bottom black, and a line between the
/// centres of every touching pair with width proportional to its elastic normal force
/// k_n · overlap (the force chains). A banner above names the run (`title`: t, K_c, V, preset) and
/// holds a scale bar and the key of the line widths.
pub fn snapshot_png(path: &Path, w: &World, kn: f64, title: &str) -> Result<(), PlotError> {
    let ymin = -0.02;
    let ymax = w.y().iter().cloned().fold(0.0, f64::max) + 0.02;
    let scale = 1600.0 / w.length(); // pixels per cm
    let banner = 90;
    let (wpx, hpx) = (1600u32, ((ymax - ymin) * scale).ceil() as u32 + banner);
    {
        let root = BitMapBackend::new(path, (wpx, hpx)).into_drawing_area();
        root.fill(&WHITE)?;
        crate::font();
        let (head, cell) = root.split_vertically(banner);
        let px = |x: f64, y: f64| ((x * scale) as i32, ((ymax - y) * scale) as i32);
        for i in 0..w.len() {
            let colour = match w.kind(i) {
                DiskKind::Mobile => RGBColor(200, 200, 200),
                DiskKind::Cover => RGBColor(90, 130, 220),
                DiskKind::Bottom => RGBColor(40, 40, 40),
            };
            let r = (w.radius()[i] * scale) as i32;
            cell.draw(&Circle::new(px(w.x()[i], w.y()[i]), r, colour.filled()))?;
        }
        // Force chains: every touching pair, mobile first (as in the engine's pair rule).
        let chains: Vec<(usize, f64, f64, f64)> = w.touching_pairs().into_iter().map(|(i, _, dx, dy, o)| (i, dx, dy, kn * o)).collect();
        let fmax = chains.iter().map(|c| c.3).fold(0.0f64, f64::max);
        let red = RGBColor(200, 40, 40);
        let width = |f: f64| (1.0 + 9.0 * f / fmax.max(1e-300)) as u32;
        for (i, dx, dy, f) in chains {
            let a = px(w.x()[i], w.y()[i]);
            let b = px(w.x()[i] + dx, w.y()[i] + dy);
            cell.draw(&PathElement::new(vec![a, b], red.stroke_width(width(f))))?;
        }
        head.draw(&Text::new(title.to_string(), (12, 10), ("sans-serif", 20)))?;
        // Scale bar: 1 mm, or 5 d on a cell too short for it.
        let d = 2.0 * w.radius().iter().cloned().fold(0.0, f64::max);
        let (bar_cm, bar_label) = if 0.1 * scale < 0.4 * wpx as f64 { (0.1, "1 mm".to_string()) } else { (5.0 * d, "5 d".to_string()) };
        let bar_px = (bar_cm * scale) as i32;
        head.draw(&Rectangle::new([(12, 42), (12 + bar_px, 50)], BLACK.filled()))?;
        head.draw(&Text::new(format!("{bar_label} (scale)"), (20 + bar_px, 38), ("sans-serif", 16)))?;
        // Line-width key: k_n · overlap at a quarter, half and all of the largest.
        let mut x0 = 12;
        head.draw(&Text::new("force chains, k_n · overlap:".to_string(), (x0, 66), ("sans-serif", 16)))?;
        x0 += 230;
        for frac in [0.25, 0.5, 1.0] {
            let f = frac * fmax;
            head.draw(&PathElement::new(vec![(x0, 74), (x0 + 40, 74)], red.stroke_width(width(f))))?;
            head.draw(&Text::new(format!("{f:.2e} dyn"), (x0 + 48, 66), ("sans-serif", 16)))?;
            x0 += 170;
        }
        root.present().map_err(|e| PlotError::Write { path: path.into(), reason: e.to_string() })?;
    }
    Ok(())
}

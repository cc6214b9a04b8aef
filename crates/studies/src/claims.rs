//! The paper's text claims C1–C7 about figures 1–4 (PHYSICS.md §7), checked against our diagrams.
//! A claim is "held", "not held", or "not testable" when the cells it needs are undetermined.
//!
//! A cell's region is its ensemble's majority (`slipmap_sweep::ensemble`). A `mixed` cell (no
//! region above half its seeds) shows no region: it neither supplies nor contradicts a region's
//! presence or absence (C1–C6), and it fails C7, which asks every cell of its zone to be IV or V.
//! It does count as determined for "testable".

use slipmap_classify::Region;
use slipmap_engine::Stiffness;

use slipmap_sweep::{CellRegion, Diagram, DiagramCell};

fn fig<'a>(ds: &'a [Diagram], name: &str) -> Option<&'a Diagram> {
    ds.iter().find(|d| d.sweep == name)
}

fn list(cells: &[&DiagramCell]) -> String {
    if cells.is_empty() {
        return "none".into();
    }
    cells.iter().map(|c| format!("{} at K_c {} / {} d/s", c.region, c.kc, c.rate)).collect::<Vec<_>>().join(", ")
}

fn counts(d: &Diagram) -> String {
    let mut s = Vec::new();
    for r in Region::OUTCOMES.into_iter().chain([Region::Undetermined]) {
        let n = d.cells.iter().filter(|c| c.region == r).count();
        if n > 0 {
            s.push(format!("{n}×{r}"));
        }
    }
    let mixed = d.cells.iter().filter(|c| c.region == CellRegion::Mixed).count();
    if mixed > 0 {
        s.push(format!("{mixed}×mixed"));
    }
    s.join(" ")
}

/// The claims table (Markdown).
pub fn table(ds: &[Diagram]) -> String {
    let mut rows: Vec<(String, String, String, String)> = Vec::new();
    let verdict = |ok: bool, testable: bool| if !testable { "not testable" } else if ok { "held" } else { "not held" };
    let finite = |c: &DiagramCell| !c.kc.is_infinite();
    // C1
    {
        let mut ok = true;
        let mut testable = true;
        let mut notes = Vec::new();
        for d in ds {
            let i_finite: Vec<&DiagramCell> = d.cells.iter().filter(|c| c.region == Region::I && finite(c)).collect();
            let i_inf = d.cells.iter().filter(|c| c.region == Region::I && !finite(c)).count();
            ok &= i_finite.is_empty() && i_inf > 0;
            testable &= d.cells.iter().any(|c| c.region != Region::Undetermined);
            notes.push(format!("{}: {} at ∞, at finite K_c: {}", d.sweep, i_inf, list(&i_finite)));
        }
        rows.push(("C1".into(), "region I appears only at K_c = ∞, in all four figures".into(), verdict(ok, testable).into(), notes.join("; ")));
    }
    // C2
    if let Some(d) = fig(ds, "fig1") {
        let mut ok = true;
        let mut testable = true;
        let mut notes = Vec::new();
        let mut kcs: Vec<Stiffness> = d.cells.iter().map(|c| c.kc).collect();
        kcs.dedup();
        for k in kcs {
            let low: Vec<&DiagramCell> = d.cells.iter().filter(|c| c.kc == k && c.rate <= 2.0).collect();
            ok &= low.iter().any(|c| c.region == Region::II);
            testable &= low.iter().any(|c| c.region != Region::Undetermined);
            notes.push(format!("K_c {k}, ≤ 2 d/s: {}", low.iter().map(|c| c.region.name()).collect::<Vec<_>>().join(" ")));
        }
        rows.push(("C2".into(), "fig. 1: region II at small shear rates, for every K_c".into(), verdict(ok, testable).into(), notes.join("; ")));
    }
    // C3
    if let Some(d) = fig(ds, "fig1") {
        let iii: Vec<&DiagramCell> = d.cells.iter().filter(|c| c.region == Region::III).collect();
        rows.push(("C3".into(), "fig. 1: no region III".into(), verdict(iii.is_empty(), true).into(), format!("region III cells: {}", list(&iii))));
    }
    // C4
    if let Some(d) = fig(ds, "fig2") {
        let ii: Vec<&DiagramCell> = d.cells.iter().filter(|c| c.region == Region::II && c.rate > 2.0).collect();
        rows.push(("C4".into(), "fig. 2: no region II above 0.4 mm/s (2 d/s)".into(), verdict(ii.is_empty(), true).into(), format!("region II above 2 d/s: {}", list(&ii))));
    }
    // C5
    {
        let mut bad = Vec::new();
        let mut any = 0;
        for name in ["fig3", "fig4"] {
            if let Some(d) = fig(ds, name) {
                for c in d.cells.iter().filter(|c| c.region == Region::II) {
                    any += 1;
                    let above10 = match c.kc {
                        Stiffness::Infinite => true,
                        Stiffness::Finite(k) => k > 10.0,
                    };
                    if !(above10 && c.rate < 100.0) {
                        bad.push(format!("{name}: K_c {} / {} d/s", c.kc, c.rate));
                    }
                }
            }
        }
        rows.push((
            "C5".into(),
            "figs. 3, 4: region II only for K_c above 10, and only below 20 mm/s (100 d/s)".into(),
            verdict(bad.is_empty() && any > 0, true).into(),
            format!("{any} region II cell(s); outside the claimed zone: {}", if bad.is_empty() { "none".into() } else { bad.join(", ") }),
        ));
    }
    // C6
    {
        let mut ok = true;
        let mut notes = Vec::new();
        for name in ["fig2", "fig3", "fig4"] {
            if let Some(d) = fig(ds, name) {
                let at1: Vec<&DiagramCell> = d.cells.iter().filter(|c| c.kc == Stiffness::Finite(1.0)).collect();
                let n3 = at1.iter().filter(|c| c.region == Region::III).count();
                ok &= n3 > 0;
                notes.push(format!("{name}: {n3} of {} cells at K_c = 1 are III ({})", at1.len(), at1.iter().map(|c| c.region.name()).collect::<Vec<_>>().join(" ")));
            }
        }
        rows.push(("C6".into(), "figs. 2, 3, 4: region III at K_c = 1".into(), verdict(ok, true).into(), notes.join("; ")));
    }
    // C7
    {
        let mut ok = true;
        let mut testable = false;
        let mut notes = Vec::new();
        for d in ds {
            let hi: Vec<&DiagramCell> = d.cells.iter().filter(|c| c.kc == Stiffness::Finite(1.0) && c.rate >= 100.0).collect();
            testable |= hi.iter().any(|c| c.region != Region::Undetermined);
            ok &= !hi.is_empty() && hi.iter().all(|c| c.region == Region::IV || c.region == Region::V);
            notes.push(format!("{}: {}", d.sweep, hi.iter().map(|c| c.region.name()).collect::<Vec<_>>().join(" ")));
        }
        rows.push((
            "C7".into(),
            "regular shape (IV, V) when K_c is of the order of K_d (≈ 0.4–0.6, so K_c = 1 here) and at large rates (≥ 100 d/s)".into(),
            verdict(ok, testable).into(),
            notes.join("; "),
        ));
    }
    let mut s = String::from("| claim | the paper says | in our diagrams | what the simulation shows |\n|---|---|---|---|\n");
    for (c, text, v, notes) in rows {
        s += &format!("| {c} | {text} | **{v}** | {notes} |\n");
    }
    s += "\nA cell's region is the majority of its seeds; a mixed cell (no region above half of them) shows no region: it neither supplies nor contradicts C1–C6 and fails C7.\n\nRegion counts per figure: ";
    s += &ds.iter().map(|d| format!("{}: {}", d.sweep, counts(d))).collect::<Vec<_>>().join("; ");
    s += "\n";
    s
}

//! The sweeps' progress bar on stderr (`slipmap_sweep::runner::Progress`).

use std::io::IsTerminal;
use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of cells per sweep run: "fig1 [=====>    ] 12/40 cells, 2 running, ETA 3m"; hidden when
/// `quiet` or when stderr is not a terminal.
pub struct CellBar {
    show: bool,
    bar: Mutex<ProgressBar>,
}

impl CellBar {
    pub fn new(quiet: bool) -> CellBar {
        CellBar { show: !quiet && std::io::stderr().is_terminal(), bar: Mutex::new(ProgressBar::hidden()) }
    }
    fn with(&self, f: impl FnOnce(&ProgressBar)) {
        f(&self.bar.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

impl slipmap_sweep::runner::Progress for CellBar {
    fn begin(&self, sweep: &str, total: usize, done: usize) {
        let bar = if self.show { ProgressBar::new(total as u64) } else { ProgressBar::hidden() };
        bar.set_style(
            ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} cells, {msg}, ETA {eta}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_prefix(sweep.to_string());
        bar.set_position(done as u64);
        bar.set_message("0 running");
        *self.bar.lock().unwrap_or_else(|e| e.into_inner()) = bar;
    }
    fn started(&self, running: usize) {
        self.with(|b| b.set_message(format!("{running} running")));
    }
    fn finished(&self, running: usize) {
        self.with(|b| {
            b.set_message(format!("{running} running"));
            b.inc(1);
        });
    }
    fn end(&self) {
        self.with(|b| b.finish_and_clear());
    }
}

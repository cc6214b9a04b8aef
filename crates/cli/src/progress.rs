//! The sweeps' progress on stderr (`slipmap_sweep::runner::Progress`): a bar on a terminal, plain
//! lines in a log (nohup, cron, Slurm), nothing with `--quiet`.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// At most one log line per this interval (the last cell of a round always gets one).
const LOG_EVERY: Duration = Duration::from_secs(60);

/// How progress is shown.
#[derive(Clone, Copy, PartialEq)]
enum Show {
    Nothing,
    /// A bar of cells per round: "fig1 [=====>    ] 12/40 cells, 2 running, ETA 3m".
    Bar,
    /// A line when a round starts, then "fig1: 12/40 seed cells of the round, 2 running, 3m10s
    /// so far, ETA 7m00s" at most once a minute and at the round's last cell: a log has no bar
    /// to redraw.
    Lines,
}

/// A round as the log lines count it.
struct Round {
    sweep: String,
    total: usize,
    done: usize,
    /// Cells already stored when the round began (the ETA counts only those run now).
    stored: usize,
    start: Instant,
    last_line: Instant,
}

/// The runner's progress, shown as the place stderr goes to asks (`Show`).
pub struct CellBar {
    show: Show,
    bar: Mutex<ProgressBar>,
    round: Mutex<Option<Round>>,
}

impl CellBar {
    pub fn new(quiet: bool) -> CellBar {
        let show = match (quiet, std::io::stderr().is_terminal()) {
            (true, _) => Show::Nothing,
            (false, true) => Show::Bar,
            (false, false) => Show::Lines,
        };
        CellBar { show, bar: Mutex::new(ProgressBar::hidden()), round: Mutex::new(None) }
    }
    fn with(&self, f: impl FnOnce(&ProgressBar)) {
        f(&self.bar.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

/// "1h02m", "3m10s", "42s".
fn span(d: Duration) -> String {
    let s = d.as_secs();
    match s {
        0..=59 => format!("{s}s"),
        60..=3599 => format!("{}m{:02}s", s / 60, s % 60),
        _ => format!("{}h{:02}m", s / 3600, s % 3600 / 60),
    }
}

impl slipmap_sweep::runner::Progress for CellBar {
    fn begin(&self, sweep: &str, total: usize, done: usize) {
        if self.show == Show::Lines {
            let now = Instant::now();
            if done < total {
                eprintln!("{sweep}: {} of {total} seed cells to run in this round ({done} already stored)", total - done);
            }
            *self.round.lock().unwrap_or_else(|e| e.into_inner()) =
                Some(Round { sweep: sweep.to_string(), total, done, stored: done, start: now, last_line: now });
        }
        let bar = if self.show == Show::Bar { ProgressBar::new(total as u64) } else { ProgressBar::hidden() };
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
        if let Some(r) = self.round.lock().unwrap_or_else(|e| e.into_inner()).as_mut() {
            r.done += 1;
            let now = Instant::now();
            if r.done == r.total || now.duration_since(r.last_line) >= LOG_EVERY {
                r.last_line = now;
                let so_far = now.duration_since(r.start);
                // The cells run so far in this round set the pace; the longest run first, so the
                // ETA errs long early on.
                let run_now = (r.done - r.stored) as u32;
                let eta = so_far / run_now.max(1) * (r.total - r.done) as u32;
                eprintln!(
                    "{}: {}/{} seed cells of the round, {running} running, {} so far, ETA {}",
                    r.sweep,
                    r.done,
                    r.total,
                    span(so_far),
                    span(eta)
                );
            }
        }
    }
    fn end(&self) {
        self.with(|b| b.finish_and_clear());
        *self.round.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }
}

#[cfg(test)]
mod tests {
    use super::span;
    use std::time::Duration;

    #[test]
    fn spans_read_as_a_person_would_write_them() {
        assert_eq!(span(Duration::from_secs(42)), "42s");
        assert_eq!(span(Duration::from_secs(190)), "3m10s");
        assert_eq!(span(Duration::from_secs(3720)), "1h02m");
    }
}

//! Results leave the engine through a push sink: `begin`, `record` per output row, `finish`.
//! A CSV writer, an in-memory signal, a progress bar and an early-stopping classifier are sinks.

use serde::{Deserialize, Serialize};
use std::io::Write;

/// One output row of the shear signal (PHYSICS.md §2.8).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Steps since the drive started.
    pub step: u64,
    /// Time since the drive started (s) = step · dt.
    pub t_s: f64,
    /// F_res = −(x force of the grains on the cover), mean over the output interval (dyn).
    pub f_res_dyn: f64,
    /// y force of the grains on the cover (up > 0), mean over the output interval (dyn).
    pub f_y_dyn: f64,
    /// Force of the drive on the cover in x at this step (dyn): K_c (x₀ + X(t) − x) for a spring;
    /// for constant velocity, the force that holds the velocity, −F_x(grains).
    pub f_spring_dyn: f64,
    /// Cover position and x velocity at this step (cm, cm/s); x is unwrapped.
    pub x_cover_cm: f64,
    pub y_cover_cm: f64,
    pub vx_cover_cm_s: f64,
}

/// The exact header of `signal.csv`.
pub const SIGNAL_HEADER: &str = "t_s,f_res_dyn,f_y_dyn,f_spring_dyn,x_cover_cm,y_cover_cm,vx_cover_cm_s";

/// What a sink tells the engine after a row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    Continue,
    /// Stop the run here (early stopping); not an error.
    Stop,
}

/// Receiver of the signal.
pub trait Sink {
    fn begin(&mut self, _dt: f64, _sample_every: u64, _total_steps: u64) -> std::io::Result<()> {
        Ok(())
    }
    fn record(&mut self, sample: &Sample) -> std::io::Result<Flow>;
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Discards everything (preparation, benchmarks).
pub struct NullSink;
impl Sink for NullSink {
    fn record(&mut self, _: &Sample) -> std::io::Result<Flow> {
        Ok(Flow::Continue)
    }
}

/// Keeps every row in memory.
#[derive(Default, Debug, Clone)]
pub struct SignalBuffer {
    pub rows: Vec<Sample>,
}
impl Sink for SignalBuffer {
    fn record(&mut self, s: &Sample) -> std::io::Result<Flow> {
        self.rows.push(*s);
        Ok(Flow::Continue)
    }
}

/// Writes `signal.csv` rows. Numbers are printed with Rust's shortest round-trip format, so the
/// same run gives the same bytes and the file reads back to the same f64 values.
pub struct CsvSink<W: Write> {
    out: W,
}

impl<W: Write> CsvSink<W> {
    pub fn new(out: W) -> Self {
        CsvSink { out }
    }
    pub fn into_inner(self) -> W {
        self.out
    }
}

impl<W: Write> Sink for CsvSink<W> {
    fn begin(&mut self, _: f64, _: u64, _: u64) -> std::io::Result<()> {
        writeln!(self.out, "{SIGNAL_HEADER}")
    }
    fn record(&mut self, s: &Sample) -> std::io::Result<Flow> {
        writeln!(
            self.out,
            "{},{},{},{},{},{},{}",
            s.t_s, s.f_res_dyn, s.f_y_dyn, s.f_spring_dyn, s.x_cover_cm, s.y_cover_cm, s.vx_cover_cm_s
        )?;
        Ok(Flow::Continue)
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// Two sinks in one: both see every row; either may stop the run.
pub struct Tee<'a, A: Sink + ?Sized, B: Sink + ?Sized>(pub &'a mut A, pub &'a mut B);
impl<A: Sink + ?Sized, B: Sink + ?Sized> Sink for Tee<'_, A, B> {
    fn begin(&mut self, dt: f64, every: u64, total: u64) -> std::io::Result<()> {
        self.0.begin(dt, every, total)?;
        self.1.begin(dt, every, total)
    }
    fn record(&mut self, s: &Sample) -> std::io::Result<Flow> {
        let a = self.0.record(s)?;
        let b = self.1.record(s)?;
        Ok(if a == Flow::Stop || b == Flow::Stop { Flow::Stop } else { Flow::Continue })
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.0.finish()?;
        self.1.finish()
    }
}

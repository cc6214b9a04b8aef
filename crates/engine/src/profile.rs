//! Stage timers: where a step's time goes (`slipmap run --profile`).
//!
//! The step is generic over a [`Timer`] and laps it at the end of each named [`Stage`]. Every
//! run but a profiled one uses [`NoTimer`], whose laps are empty inline functions: the
//! monomorphised step has no timer calls at all. [`StageTimer`] reads the monotonic clock
//! (`std::time::Instant`) once per lap, about ten times per step.

use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The stages of a step, in the order the Verlet loop runs them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// v += a dt/2 (both halves of the step).
    HalfKick,
    /// x += v dt, the clock, the cover placed.
    Drift,
    /// The displacement check and, when a disk moved more than skin/2, the rebuild.
    NeighborRebuild,
    /// Forces and torques zeroed.
    ClearForces,
    /// The pair kernel (paper eqs. 1–6) and the overlap guard.
    Contacts,
    /// Gravity and the preparation's extra damping (the walls act through contacts).
    WallsAndBodyForces,
    /// The grains' force on the cover, the spring drive's force.
    CoverAndDrive,
    /// The output interval's averages and the sink.
    Output,
}

impl Stage {
    pub const ALL: [Stage; 8] = [
        Stage::HalfKick,
        Stage::Drift,
        Stage::NeighborRebuild,
        Stage::ClearForces,
        Stage::Contacts,
        Stage::WallsAndBodyForces,
        Stage::CoverAndDrive,
        Stage::Output,
    ];
}

/// What the step calls at the end of each stage.
pub trait Timer {
    /// Start timing from now (the time since the last lap is dropped).
    fn restart(&mut self);
    /// The time since the last lap (or restart) goes to `stage`.
    fn lap(&mut self, stage: Stage);
}

/// No timing: every call is empty and inlined away.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoTimer;

impl Timer for NoTimer {
    #[inline(always)]
    fn restart(&mut self) {}
    #[inline(always)]
    fn lap(&mut self, _: Stage) {}
}

/// Seconds spent in each stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimes {
    pub half_kick_s: f64,
    pub drift_s: f64,
    pub neighbor_rebuild_s: f64,
    pub clear_forces_s: f64,
    pub contacts_s: f64,
    pub walls_and_body_forces_s: f64,
    pub cover_and_drive_s: f64,
    pub output_s: f64,
}

impl StageTimes {
    /// The time of one stage (s).
    pub fn get(&self, stage: Stage) -> f64 {
        match stage {
            Stage::HalfKick => self.half_kick_s,
            Stage::Drift => self.drift_s,
            Stage::NeighborRebuild => self.neighbor_rebuild_s,
            Stage::ClearForces => self.clear_forces_s,
            Stage::Contacts => self.contacts_s,
            Stage::WallsAndBodyForces => self.walls_and_body_forces_s,
            Stage::CoverAndDrive => self.cover_and_drive_s,
            Stage::Output => self.output_s,
        }
    }

    fn get_mut(&mut self, stage: Stage) -> &mut f64 {
        match stage {
            Stage::HalfKick => &mut self.half_kick_s,
            Stage::Drift => &mut self.drift_s,
            Stage::NeighborRebuild => &mut self.neighbor_rebuild_s,
            Stage::ClearForces => &mut self.clear_forces_s,
            Stage::Contacts => &mut self.contacts_s,
            Stage::WallsAndBodyForces => &mut self.walls_and_body_forces_s,
            Stage::CoverAndDrive => &mut self.cover_and_drive_s,
            Stage::Output => &mut self.output_s,
        }
    }

    /// All stages together (s).
    pub fn total(&self) -> f64 {
        Stage::ALL.iter().map(|&s| self.get(s)).sum()
    }
}

/// Times the stages with the monotonic clock.
#[derive(Clone, Copy, Debug)]
pub struct StageTimer {
    last: Instant,
    pub times: StageTimes,
}

impl Default for StageTimer {
    fn default() -> StageTimer {
        StageTimer { last: Instant::now(), times: StageTimes::default() }
    }
}

impl Timer for StageTimer {
    #[inline]
    fn restart(&mut self) {
        self.last = Instant::now();
    }
    #[inline]
    fn lap(&mut self, stage: Stage) {
        let now = Instant::now();
        *self.times.get_mut(stage) += (now - self.last).as_secs_f64();
        self.last = now;
    }
}

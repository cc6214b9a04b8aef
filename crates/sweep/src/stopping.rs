//! Early stopping: a cell stops once its streaming label has held long enough.

use serde::{Deserialize, Serialize};
use slipmap_classify::{Region, Streaming, Thresholds};
use slipmap_engine::{Flow, Sample, Sink};

use crate::key::{ClassifierId, StopKey};
use crate::sweep_plan::SignalChoice;

/// When a cell may stop early: once the streaming label r has *held* — sure (confidence ≥ 0.8) and
/// unchanged over at least two evaluations — for `cycles[r]` expected stick-slip cycles. A region
/// whose labels the study found unreliable at any hold has `None`: a cell showing it runs its
/// planned length. The numbers come from `slipmap stopping` (results/stopping/, README "How long
/// must a run be"): calibrated on odd seeds, scored on even ones.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HoldRule {
    /// Hold needed per region, I…V, in expected cycles (`Cell::cycle_s`).
    pub cycles: [Option<f64>; 5],
}

impl HoldRule {
    /// Whether a stream whose trailing sure run is `held` (Streaming::held) may stop, for rows
    /// `row_dt_s` apart and an expected cycle of `cycle_s`.
    pub fn stops(&self, held: Option<(Region, usize, usize)>, row_dt_s: f64, cycle_s: f64) -> bool {
        let Some((region, evaluations, span)) = held else { return false };
        let Some(k) = Region::ALL.iter().position(|r| *r == region) else { return false };
        match self.cycles[k] {
            Some(c) => evaluations >= 2 && span as f64 * row_dt_s >= c * cycle_s,
            None => false,
        }
    }
}

/// The sweeps' rule, from `slipmap stopping` (results/stopping/stopping.md; a test checks that
/// the two agree).
/// Only a region V label proved reliable early (0 of 13 calibration stops wrong at a hold of half
/// a cycle); I–IV flip too often (at least 15 % of their stops wrong at the best hold tried), so cells
/// showing them run their planned length.
pub const SWEEP_HOLD: HoldRule = HoldRule { cycles: [None, None, None, None, Some(0.5)] };

/// The force the early stop watches: the grains' force (`Sample::f_res_dyn`, see [`EarlyStop`]).
pub const WATCHED: SignalChoice = SignalChoice::Grains;

/// The thresholds of the streaming classifier the hold rule was calibrated with (`slipmap
/// stopping` used the defaults). Part of the stop rule, so of the simulation key: a labeller given
/// other thresholds relabels cells without changing where they stopped.
pub fn stop_thresholds() -> Thresholds {
    Thresholds::default()
}

/// The sweeps' stop rule with everything it depends on.
pub fn stop_key() -> StopKey {
    StopKey { hold: SWEEP_HOLD, watched: WATCHED, streaming: ClassifierId::of(&stop_thresholds()) }
}

/// Feeds the classified signal to the streaming classifier after the discarded start, and stops
/// the run once its label has held as long as [`SWEEP_HOLD`] asks.
pub(crate) struct EarlyStop {
    pub discard_step: u64,
    pub enabled: bool,
    pub rule: HoldRule,
    pub row_dt_s: f64,
    pub cycle_s: f64,
    pub stream: Streaming,
    pub stopped: bool,
}

impl Sink for EarlyStop {
    fn record(&mut self, s: &Sample) -> std::io::Result<Flow> {
        if s.step <= self.discard_step || !self.enabled {
            return Ok(Flow::Continue);
        }
        // The label can only change at an evaluation: the rule is asked then, not every sample.
        if self.stream.push(s.t_s, s.f_res_dyn) && self.rule.stops(self.stream.held(), self.row_dt_s, self.cycle_s) {
            self.stopped = true;
            return Ok(Flow::Stop);
        }
        Ok(Flow::Continue)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_label_stops_a_cell_only_after_holding_its_regions_cycles() {
        let rule = HoldRule { cycles: [Some(2.0), None, Some(0.5), None, None] };
        // Rows 0.01 s apart, cycles of 1 s: region I needs 200 rows of hold, III 50.
        assert!(!rule.stops(None, 0.01, 1.0));
        assert!(!rule.stops(Some((Region::I, 5, 199)), 0.01, 1.0));
        assert!(rule.stops(Some((Region::I, 5, 200)), 0.01, 1.0));
        // One evaluation is no hold, however long the record.
        assert!(!rule.stops(Some((Region::I, 1, 10_000)), 0.01, 1.0));
        // A region the study found unreliable never stops a cell.
        assert!(!rule.stops(Some((Region::II, 50, 1_000_000)), 0.01, 1.0));
        assert!(rule.stops(Some((Region::III, 2, 50)), 0.01, 1.0));
        assert!(!rule.stops(Some((Region::Undetermined, 9, 1_000_000)), 0.01, 1.0));
    }

    #[test]
    fn the_sweeps_rule_is_the_calibrated_one_in_results() {
        // results/stopping/stopping.json is written by `slipmap stopping`; the constant must be it.
        let text = include_str!("../../../results/stopping/stopping.json");
        let v: serde_json::Value = serde_json::from_str(text).unwrap();
        let calibrated: Vec<Option<f64>> = serde_json::from_value(v["rule"]["cycles"].clone()).unwrap();
        assert_eq!(calibrated, SWEEP_HOLD.cycles.to_vec());
    }
}

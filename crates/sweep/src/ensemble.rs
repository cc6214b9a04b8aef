//! A diagram cell is an ensemble of packings (seeds): its region is the majority of the seeds'
//! labels, or `mixed` when no region has more than half of them, and the ensemble grows,
//! seed by seed, while that majority is undecided.
//!
//! The rule ([`EnsembleRule`], README "Sweeps: a cell is an ensemble"):
//! - start with `first` seeds (B+1 … B+first, B = `--seed-base`);
//! - the majority is the region most seeds show (a tie has none); its share k/n is the cell's
//!   `agreement`; the cell is `mixed` unless k/n > [`MAJORITY_ABOVE`];
//! - the majority is *decided* when the lower Wilson score bound of k/n at z = [`WILSON_Z`]
//!   (one-sided 95 %) is above one half: the chance that most packings would show another region
//!   is then below 5 %, under binomial sampling of packings;
//! - while undecided and fewer than `cap` seeds ran, add the next seed.
//!
//! With z = 1.645: 3 of 3, 4 of 4, 6 of 7 and 7 of 8 decide; 2 of 3, 3 of 4, 4 of 5 and 5 of 6 do
//! not. Every decision reads the labels only (never a wall time or a completion order), so the
//! seeds a cell needs are the same whatever the thread count or shard split.

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use slipmap_classify::Region;

/// z of the Wilson bound: one-sided 95 %.
pub const WILSON_Z: f64 = 1.645;

/// A region is a cell's majority when more than this share of its seeds show it.
pub const MAJORITY_ABOVE: f64 = 0.5;

/// How many seeds a cell runs, from which base.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnsembleRule {
    /// Seeds every cell runs (n₀).
    pub first: u64,
    /// Seeds a cell may grow to while its majority is undecided (≥ `first`; = `first` for a fixed
    /// ensemble).
    pub cap: u64,
    /// Seeds are `seed_base + 1 … seed_base + cap`.
    pub seed_base: u64,
    /// The Wilson z and the majority share (the constants above, recorded in every diagram).
    pub wilson_z: f64,
    pub majority_above: f64,
}

impl EnsembleRule {
    pub fn new(first: u64, cap: u64, seed_base: u64) -> EnsembleRule {
        EnsembleRule { first, cap: cap.max(first), seed_base, wilson_z: WILSON_Z, majority_above: MAJORITY_ABOVE }
    }

    /// The seed of a cell's ensemble member `i` (0-based).
    pub fn seed(&self, i: u64) -> u64 {
        self.seed_base + 1 + i
    }

    /// Whether an ensemble showing `labels` (in seed order) must add a seed.
    pub fn wants_more(&self, labels: &[Region]) -> bool {
        let n = labels.len() as u64;
        n < self.first || (n < self.cap && !Tally::of(labels).decided(self.wilson_z))
    }
}

/// A cell's region: a region most of its seeds show, or none (`mixed`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellRegion {
    Region(Region),
    /// No region has more than [`MAJORITY_ABOVE`] of the seeds.
    Mixed,
}

impl CellRegion {
    pub fn name(self) -> &'static str {
        match self {
            CellRegion::Region(r) => r.name(),
            CellRegion::Mixed => "mixed",
        }
    }

    /// The majority region, if any.
    pub fn region(self) -> Option<Region> {
        match self {
            CellRegion::Region(r) => Some(r),
            CellRegion::Mixed => None,
        }
    }
}

/// `cell.region == Region::II`: a mixed cell is no region.
impl PartialEq<Region> for CellRegion {
    fn eq(&self, other: &Region) -> bool {
        *self == CellRegion::Region(*other)
    }
}

impl std::fmt::Display for CellRegion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Written as the region's name ("I" … "V", "steady", "undetermined") or "mixed".
impl Serialize for CellRegion {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            CellRegion::Region(r) => r.serialize(s),
            CellRegion::Mixed => s.serialize_str("mixed"),
        }
    }
}

impl<'de> Deserialize<'de> for CellRegion {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<CellRegion, D::Error> {
        let s = String::deserialize(d)?;
        if s == "mixed" {
            return Ok(CellRegion::Mixed);
        }
        Region::deserialize(serde::de::value::StrDeserializer::<D::Error>::new(&s)).map(CellRegion::Region)
    }
}

/// The count of an ensemble's labels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tally {
    /// The region most seeds show; none on a tie (or no seeds).
    pub top: Option<Region>,
    /// Seeds showing the most frequent region.
    pub count: usize,
    pub seeds: usize,
}

impl Tally {
    pub fn of(labels: &[Region]) -> Tally {
        let mut counts: Vec<(Region, usize)> = Vec::new();
        for &r in labels {
            match counts.iter_mut().find(|(q, _)| *q == r) {
                Some((_, n)) => *n += 1,
                None => counts.push((r, 1)),
            }
        }
        let best = counts.iter().map(|c| c.1).max().unwrap_or(0);
        let leaders: Vec<Region> = counts.iter().filter(|c| c.1 == best).map(|c| c.0).collect();
        Tally { top: (leaders.len() == 1).then(|| leaders[0]), count: best, seeds: labels.len() }
    }

    /// The most frequent region's share (the cell's `agreement`); 0 with no seeds.
    pub fn share(&self) -> f64 {
        if self.seeds == 0 {
            0.0
        } else {
            self.count as f64 / self.seeds as f64
        }
    }

    /// The cell's region: the majority when its share is above [`MAJORITY_ABOVE`], else mixed.
    pub fn region(&self) -> CellRegion {
        match self.top {
            Some(r) if self.share() > MAJORITY_ABOVE => CellRegion::Region(r),
            _ => CellRegion::Mixed,
        }
    }

    /// Whether the majority is decided: the Wilson lower bound of its share is above one half.
    pub fn decided(&self, z: f64) -> bool {
        self.top.is_some() && wilson_lower(self.count, self.seeds, z) > 0.5
    }
}

/// Lower Wilson score bound of a proportion k/n at z (Wilson 1927):
/// (p̂ + z²/2n − z √(p̂(1−p̂)/n + z²/4n²)) / (1 + z²/n); 0 for n = 0.
pub fn wilson_lower(k: usize, n: usize, z: f64) -> f64 {
    if n == 0 {
        return 0.0;
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    (p + z2 / (2.0 * n) - z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt()) / (1.0 + z2 / n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use Region::*;

    #[test]
    fn wilson_bound_matches_hand_values() {
        // 3 of 3 at z = 1.645: (1 + 0.451 − 0.451) / 1.902 = 0.5258.
        assert!((wilson_lower(3, 3, WILSON_Z) - 0.52575).abs() < 1e-4);
        // 8 of 10 at z = 1.96 (the textbook 95 % two-sided interval): 0.4902.
        assert!((wilson_lower(8, 10, 1.96) - 0.4902).abs() < 1e-4);
        assert_eq!(wilson_lower(0, 0, WILSON_Z), 0.0);
        assert!(wilson_lower(0, 5, WILSON_Z).abs() < 1e-12);
    }

    #[test]
    fn the_documented_decisions_hold() {
        let decided = |k: usize, n: usize| wilson_lower(k, n, WILSON_Z) > 0.5;
        for (k, n) in [(3, 3), (4, 4), (6, 7), (7, 8), (5, 5)] {
            assert!(decided(k, n), "{k} of {n} should decide");
        }
        for (k, n) in [(2, 3), (3, 4), (4, 5), (5, 6), (1, 1), (2, 2)] {
            assert!(!decided(k, n), "{k} of {n} should not decide");
        }
    }

    #[test]
    fn majority_ties_and_mixed() {
        let t = Tally::of(&[II, V, II]);
        assert_eq!((t.top, t.count, t.seeds), (Some(II), 2, 3));
        assert_eq!(t.region(), CellRegion::Region(II));
        assert!((t.share() - 2.0 / 3.0).abs() < 1e-12);
        // A tie has no majority: mixed.
        let t = Tally::of(&[II, V]);
        assert_eq!((t.top, t.region()), (None, CellRegion::Mixed));
        // A plurality at or below one half is mixed too.
        let t = Tally::of(&[II, II, V, V, III]);
        assert_eq!(t.region(), CellRegion::Mixed);
        let t = Tally::of(&[II, II, V, IV]);
        assert_eq!((t.top, t.region()), (Some(II), CellRegion::Mixed));
        assert!(!t.decided(WILSON_Z));
    }

    #[test]
    fn an_ensemble_grows_only_while_undecided_and_below_its_cap() {
        let rule = EnsembleRule::new(3, 5, 0);
        assert!(rule.wants_more(&[II, II]), "below n₀");
        assert!(!rule.wants_more(&[II, II, II]), "3 of 3 decides");
        assert!(rule.wants_more(&[II, V, II]));
        assert!(rule.wants_more(&[II, V, II, II]), "3 of 4 does not decide");
        assert!(!rule.wants_more(&[II, V, II, II, II]), "the cap");
        let fixed = EnsembleRule::new(3, 3, 0);
        assert!(!fixed.wants_more(&[II, V, III]));
        assert_eq!(EnsembleRule::new(3, 5, 10).seed(0), 11);
        assert_eq!(EnsembleRule::new(3, 1, 0).cap, 3, "the cap is at least n₀");
    }

    #[test]
    fn cell_regions_serialise_as_names() {
        for (c, s) in [(CellRegion::Mixed, "\"mixed\""), (CellRegion::Region(Steady), "\"steady\""), (CellRegion::Region(IV), "\"IV\"")] {
            assert_eq!(serde_json::to_string(&c).unwrap(), s);
            assert_eq!(serde_json::from_str::<CellRegion>(s).unwrap(), c);
        }
        assert!(serde_json::from_str::<CellRegion>("\"VI\"").is_err());
        assert!(CellRegion::Region(II) == II && CellRegion::Mixed != Undetermined);
    }
}

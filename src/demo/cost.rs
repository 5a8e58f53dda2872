//! Cost as it happens: the panel's rolling series (GPU time per frame and per pass kind,
//! fragment invocations, mean samples and look-ups per ray) and, when a choice changes, the median of the
//! frames before it next to the median of the frames after it. Plain logic; the panel plots
//! it.

use crate::vk::PassResult;
use std::collections::{BTreeMap, VecDeque};

/// One frame's cost.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sample {
    pub gpu_ms: f64,
    /// GPU time summed by pass kind ("raycast", "main", "slices", ...).
    pub kinds: BTreeMap<String, f64>,
    /// Fragment shader invocations (pipeline statistics), when the device counts them.
    pub fragments: Option<u64>,
    /// Mean samples a ray evaluated (IOS with `count_samples`, thesis Fig 3.11), over the rays
    /// that took any.
    pub samples_per_ray: Option<f64>,
    /// The mean of the rays' SIMD group's longest count (what the groups ran), and the share
    /// of it the rays took (`frame::group_sample_stats`).
    pub group_samples_per_ray: Option<f64>,
    pub simd_use: Option<f64>,
    /// Where the scene skips or leaps, the mean look-ups of the skip map and the leap
    /// distance a ray made, and its SIMD group's most, over the rays that sampled or looked
    /// up (`frame::lookup_stats`).
    pub lookups_per_ray: Option<f64>,
    pub group_lookups_per_ray: Option<f64>,
}

/// A frame's per-ray counters as `FrameResult` holds them (each None where not counted).
#[derive(Clone, Copy, Debug, Default)]
pub struct Counts<'a> {
    pub samples: Option<&'a [u32]>,
    pub group_samples: Option<&'a [u32]>,
    pub lookups: Option<&'a [u32]>,
    pub group_lookups: Option<&'a [u32]>,
}

impl<'a> Counts<'a> {
    pub fn of(f: &'a crate::render::FrameResult) -> Self {
        Self {
            samples: f.sample_counts.as_deref(),
            group_samples: f.group_sample_counts.as_deref(),
            lookups: f.lookup_counts.as_deref(),
            group_lookups: f.group_lookup_counts.as_deref(),
        }
    }
}

impl Sample {
    pub fn new(passes: &[PassResult], c: Counts) -> Self {
        let mut kinds = BTreeMap::new();
        for p in passes {
            *kinds.entry(super::stats::kind(&p.name).to_string()).or_insert(0.0) += p.gpu_ms;
        }
        let f: Vec<u64> = passes.iter().filter_map(|p| p.fragment_invocations).collect();
        let counts = c.samples.filter(|c| !c.is_empty());
        let samples_per_ray = counts.map(|c| crate::frame::sample_count_stats(c, None).0);
        let groups = counts.zip(c.group_samples).map(|(c, g)| crate::frame::group_sample_stats(c, g, None));
        // Over the rays that sampled or looked up (one that skipped all the way took no sample).
        let looks = counts.zip(c.lookups).map(|(s, l)| crate::frame::lookup_stats(s, l, c.group_lookups, None));
        Self {
            gpu_ms: passes.iter().map(|p| p.gpu_ms).sum(),
            kinds,
            fragments: (!f.is_empty()).then(|| f.iter().sum()),
            samples_per_ray,
            group_samples_per_ray: groups.map(|g| g.0),
            simd_use: groups.map(|g| g.1),
            lookups_per_ray: looks.map(|l| l.0),
            group_lookups_per_ray: looks.and_then(|l| l.2),
        }
    }
}

/// A change and the medians of GPU time around it.
#[derive(Clone, Debug, PartialEq)]
pub struct Change {
    pub what: String,
    pub before_ms: Option<f64>,
    /// Filled once `AFTER` frames have been measured since the change.
    pub after_ms: Option<f64>,
    after: Vec<f64>,
}

/// Frames that make the "after" median.
pub const AFTER: usize = 10;

pub struct History {
    capacity: usize,
    pub samples: VecDeque<Sample>,
    /// The latest changes, newest last (a few).
    pub changes: VecDeque<Change>,
}

pub fn median(v: &[f64]) -> Option<f64> {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return None;
    }
    s.sort_by(f64::total_cmp);
    let n = s.len();
    Some(if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) })
}

impl History {
    pub fn new(capacity: usize) -> Self {
        Self { capacity: capacity.max(1), samples: VecDeque::new(), changes: VecDeque::new() }
    }

    pub fn push(&mut self, s: Sample) {
        if let Some(c) = self.changes.back_mut() {
            if c.after_ms.is_none() {
                c.after.push(s.gpu_ms);
                if c.after.len() >= AFTER {
                    c.after_ms = median(&c.after);
                }
            }
        }
        self.samples.push_back(s);
        while self.samples.len() > self.capacity {
            self.samples.pop_front();
        }
    }

    /// A choice changed: the median of the last `AFTER` frames is "before"; the next
    /// `AFTER` frames make "after".
    pub fn changed(&mut self, what: &str) {
        let last: Vec<f64> = self.samples.iter().rev().take(AFTER).map(|s| s.gpu_ms).collect();
        self.changes.push_back(Change {
            what: what.into(),
            before_ms: median(&last),
            after_ms: None,
            after: Vec::new(),
        });
        while self.changes.len() > 4 {
            self.changes.pop_front();
        }
    }

    /// The series of one quantity, oldest first (None where a frame lacks it).
    pub fn series(&self, f: impl Fn(&Sample) -> Option<f64>) -> Vec<Option<f64>> {
        self.samples.iter().map(f).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pass(name: &str, ms: f64, frags: Option<u64>) -> PassResult {
        PassResult { name: name.into(), gpu_ms: ms, fragment_invocations: frags, ..Default::default() }
    }

    #[test]
    fn a_sample_sums_passes_by_kind_and_averages_rays_that_ran() {
        let counts = Counts {
            samples: Some(&[0, 4, 8]),
            group_samples: Some(&[0, 8, 8]),
            lookups: Some(&[1, 3, 5]),
            group_lookups: Some(&[1, 5, 5]),
        };
        let s = Sample::new(&[pass("main 0", 2.0, Some(10)), pass("main 1", 3.0, Some(5))], counts);
        assert_eq!(s.gpu_ms, 5.0);
        assert_eq!(s.kinds["main"], 5.0);
        assert_eq!(s.fragments, Some(15));
        assert_eq!(s.samples_per_ray, Some(6.0), "rays that missed the volume are left out");
        assert_eq!(s.group_samples_per_ray, Some(8.0), "the longest of the group, for each of its rays");
        assert_eq!(s.simd_use, Some(0.75), "12 of the 16 samples the groups ran");
        assert_eq!(s.lookups_per_ray, Some(3.0), "over the three rays that sampled or looked up");
        assert_eq!(s.group_lookups_per_ray, Some(11.0 / 3.0));
        let n = Sample::new(&[pass("raycast", 1.0, None)], Counts::default());
        assert_eq!((n.fragments, n.samples_per_ray, n.group_samples_per_ray), (None, None, None));
        assert_eq!((n.lookups_per_ray, n.group_lookups_per_ray), (None, None));
    }

    #[test]
    fn before_and_after_medians_of_a_change() {
        let mut h = History::new(100);
        for ms in [10.0, 11.0, 12.0] {
            h.push(Sample { gpu_ms: ms, ..Default::default() });
        }
        h.changed("technique Oop");
        assert_eq!(h.changes[0].before_ms, Some(11.0));
        for i in 0..AFTER {
            assert_eq!(h.changes[0].after_ms, None);
            h.push(Sample { gpu_ms: 20.0 + i as f64, ..Default::default() });
        }
        assert_eq!(h.changes[0].after_ms, Some(24.5));
        assert_eq!(h.series(|s| Some(s.gpu_ms)).len(), 3 + AFTER);
        let mut small = History::new(2);
        for _ in 0..5 {
            small.push(Sample::default());
        }
        assert_eq!(small.samples.len(), 2);
    }
}

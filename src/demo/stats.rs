//! Rolling GPU-time statistics for the demo: the last N frames' timestamp-query times, per
//! pass kind ("raycast", "slices", "entry", "main", "intermediate", ...), as medians.

use crate::vk::PassResult;
use std::collections::{BTreeMap, VecDeque};

pub struct Rolling {
    window: usize,
    frames: VecDeque<f64>,
    kinds: BTreeMap<String, VecDeque<f64>>,
    passes: VecDeque<usize>,
}

/// A pass's kind: its name without the pass number ("main 3" -> "main").
pub(crate) fn kind(name: &str) -> &str {
    name.trim_end_matches(|c: char| c.is_ascii_digit() || c == ' ')
}

fn median(v: &VecDeque<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s: Vec<f64> = v.iter().copied().collect();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    Some(if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) })
}

impl Rolling {
    pub fn new(window: usize) -> Self {
        Self { window: window.max(1), frames: VecDeque::new(), kinds: BTreeMap::new(), passes: VecDeque::new() }
    }

    /// Forget everything (the technique or its settings changed).
    pub fn clear(&mut self) {
        self.frames.clear();
        self.kinds.clear();
        self.passes.clear();
    }

    pub fn push(&mut self, passes: &[PassResult]) {
        let push = |q: &mut VecDeque<f64>, v: f64, n: usize| {
            q.push_back(v);
            while q.len() > n {
                q.pop_front();
            }
        };
        push(&mut self.frames, passes.iter().map(|p| p.gpu_ms).sum(), self.window);
        let mut per: BTreeMap<&str, f64> = BTreeMap::new();
        for p in passes {
            *per.entry(kind(&p.name)).or_default() += p.gpu_ms;
        }
        for (k, v) in per {
            push(self.kinds.entry(k.to_string()).or_default(), v, self.window);
        }
        self.passes.push_back(passes.len());
        while self.passes.len() > self.window {
            self.passes.pop_front();
        }
    }

    /// Frames in the window.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// Median GPU time of a whole frame, ms.
    pub fn frame_median(&self) -> Option<f64> {
        median(&self.frames)
    }

    /// "12.3 ms GPU (median of 30: raycast 12.3; 1 pass)".
    pub fn summary(&self) -> String {
        let Some(total) = self.frame_median() else {
            return "no frames yet".into();
        };
        let kinds: Vec<String> =
            self.kinds.iter().filter_map(|(k, v)| median(v).map(|m| format!("{k} {m:.1}"))).collect();
        let passes = self.passes.back().copied().unwrap_or(0);
        format!(
            "{total:.1} ms GPU (median of {}: {}; {passes} pass{})",
            self.frames.len(),
            kinds.join(", "),
            if passes == 1 { "" } else { "es" }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pass(name: &str, ms: f64) -> PassResult {
        PassResult { name: name.into(), gpu_ms: ms, ..Default::default() }
    }

    #[test]
    fn medians_roll_and_group_numbered_passes() {
        let mut r = Rolling::new(3);
        for ms in [10.0, 1000.0, 12.0, 11.0] {
            r.push(&[pass("entry", 1.0), pass("main 0", ms), pass("main 1", ms)]);
        }
        // The window holds the last three frames: totals 2001, 25, 23.
        assert_eq!(r.len(), 3);
        assert_eq!(r.frame_median(), Some(25.0));
        let s = r.summary();
        assert!(s.contains("main 24.0") && s.contains("entry 1.0") && s.contains("3 passes"), "{s}");
        r.clear();
        assert!(r.is_empty());
        assert_eq!(kind("intermediate 12"), "intermediate");
    }
}

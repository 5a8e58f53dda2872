//! The interactive frame-rate budget: while the view, the light or the TF is being dragged,
//! the demo renders a cheaper level (a smaller image, blitted scaled, and fewer samples per
//! ray), chosen from the frame times it measures so a frame fits `--interactive-ms`; when the
//! input stops it returns to full quality. Plain logic, no window: given frame times, the
//! next level.
//!
//! The cost model is the one the thesis's timings follow for a ray caster (Sect. 3.4: time
//! grows with the pixels covered times the samples a ray takes): a level's cost relative to
//! full quality is `scale^2 / samples_divisor`. Each level remembers its own time, the
//! median of its last three frames (one frame in a few takes twice as long on a loaded
//! machine, and one such frame must not send the level down for good); a level not measured yet is predicted from the level just measured
//! by the ratio of their costs. Remembered times matter because lavapipe's time is not
//! linear in that cost: on the CT, 256^2 x 128 samples took 3x the time of 192^2 x 128,
//! not 1.8x, and a prediction from the cheaper level alone flips between the two.

/// One quality level: the image scaled by `scale` in each direction, the samples divided by
/// `samples_div`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Level {
    pub scale: f64,
    pub samples_div: u32,
}

impl Level {
    /// Cost relative to full quality.
    pub fn cost(&self) -> f64 {
        self.scale * self.scale / self.samples_div as f64
    }

    /// The level's image size and sample count for a full-quality size and sample count
    /// (at least 16 pixels a side and 8 samples, the scene's lower bound).
    pub fn apply(&self, size: [u32; 2], samples: u32) -> ([u32; 2], u32) {
        let s = |v: u32| ((v as f64 * self.scale).round() as u32).max(16).min(v.max(16));
        ([s(size[0]), s(size[1])], (samples / self.samples_div).max(8).min(samples.max(8)))
    }
}

/// Full quality first, then cheaper and cheaper (each about half the cost of the last).
pub const LEVELS: [Level; 6] = [
    Level { scale: 1.0, samples_div: 1 },
    Level { scale: 0.75, samples_div: 1 },
    Level { scale: 0.5, samples_div: 1 },
    Level { scale: 0.5, samples_div: 2 },
    Level { scale: 0.375, samples_div: 2 },
    Level { scale: 0.25, samples_div: 2 },
];

/// Going to a finer level needs the prediction this far under the budget, so the level
/// does not flip between two neighbours from frame to frame.
const HYSTERESIS: f64 = 0.8;

/// Frame times a level remembers (their median is its time).
const KEPT: usize = 3;

#[derive(Clone, Debug, PartialEq)]
pub struct Budget {
    /// The frame-time budget while interacting, ms.
    pub target_ms: f64,
    /// The level interactive frames use now (index into LEVELS).
    level: usize,
    /// Each level's last measured frame times, ms (at most `KEPT`).
    measured: [Vec<f64>; LEVELS.len()],
}

impl Budget {
    pub fn new(target_ms: f64) -> Self {
        Self { target_ms, level: 0, measured: Default::default() }
    }

    /// The level the next interactive frame uses.
    pub fn level(&self) -> usize {
        self.level
    }

    /// Forget the measured times (the scene changed, so the costs did), keeping the level.
    pub fn forget(&mut self) {
        self.measured = Default::default();
    }

    /// An interactive frame rendered at `level` took `ms`: the level for the next one, the
    /// finest whose time (remembered, or predicted from this frame) fits the budget; the
    /// coarsest when none does. A non-finite or non-positive time tells nothing and keeps
    /// the level.
    pub fn measured(&mut self, level: usize, ms: f64) -> usize {
        let Some(at) = LEVELS.get(level) else { return self.level };
        if !(ms.is_finite() && ms > 0.0) {
            return self.level;
        }
        let kept = &mut self.measured[level];
        kept.push(ms);
        if kept.len() > KEPT {
            kept.remove(0);
        }
        let time = |i: usize| super::cost::median(&self.measured[i]);
        let per_cost = time(level).unwrap_or(ms) / at.cost();
        let fits = |i: usize| {
            let predicted = time(i).unwrap_or(per_cost * LEVELS[i].cost());
            let bar = if i < level { self.target_ms * HYSTERESIS } else { self.target_ms };
            predicted <= bar
        };
        self.level = (0..LEVELS.len()).find(|&i| fits(i)).unwrap_or(LEVELS.len() - 1);
        self.level
    }
}

/// Whether the input counts as still going: the last drag event was less than `idle_ms` ago.
pub fn interacting(ms_since_last_input: Option<f64>, idle_ms: f64) -> bool {
    ms_since_last_input.is_some_and(|t| t < idle_ms)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slow_full_frame_steps_down_to_the_level_that_fits() {
        // 300 ms at full quality (the CT at 512^2 on lavapipe) and a 100 ms budget: full costs
        // 1, 0.75^2 = 0.5625 (169 ms), 0.25 (75 ms) fits.
        let mut b = Budget::new(100.0);
        assert_eq!(b.measured(0, 300.0), 2);
        assert_eq!(b.level(), 2);
        // At level 2, 75 ms measured: level 1 would take 169 ms, stay.
        assert_eq!(b.measured(2, 75.0), 2);
        // One fast frame (30 ms): the median of 75 and 30, 52.5 ms, predicts level 1 at 118
        // ms, over the bar of 80; two of three fast: 30 ms predicts 67.5 ms, finer.
        assert_eq!(b.measured(2, 30.0), 2);
        assert_eq!(b.measured(2, 30.0), 1);
        // A fresh budget: 38 ms at level 2 predicts 85.5 ms at level 1, over the bar (no
        // flip up), while 100 ms is the budget going down: level 2 stays.
        let mut c = Budget::new(100.0);
        assert_eq!(c.measured(2, 38.0), 2);
    }

    #[test]
    fn nothing_fits_means_the_coarsest_and_fast_means_full() {
        let mut b = Budget::new(100.0);
        assert_eq!(b.measured(0, 10_000.0), LEVELS.len() - 1);
        let mut f = Budget::new(100.0);
        assert_eq!(f.measured(LEVELS.len() - 1, 1.0), 0);
        // Bad measurements keep the level.
        assert_eq!(f.measured(0, f64::NAN), 0);
        assert_eq!(f.measured(0, -1.0), 0);
        assert_eq!(f.measured(99, 1000.0), 0);
    }

    #[test]
    fn a_level_measured_too_slow_is_not_predicted_back_from_a_cheaper_one() {
        // What lavapipe did on the CT: 110 ms at level 3, 36 ms at level 4. From level 4
        // alone, level 3 would be predicted at 64 ms and tried again.
        let mut b = Budget::new(100.0);
        assert_eq!(b.measured(3, 110.0), 4);
        assert_eq!(b.measured(4, 36.0), 4, "level 3 took 110 ms: stay");
        assert_eq!(b.measured(4, 36.0), 4);
        // One slow frame in three does not send it down.
        assert_eq!(b.measured(4, 142.0), 4);
        assert_eq!(b.measured(4, 150.0), 5, "two of three slow do");
        // Forgotten (the scene changed), the prediction decides again.
        b.forget();
        assert_eq!(b.measured(4, 36.0), 3);
    }

    #[test]
    fn levels_get_cheaper_and_apply_keeps_bounds() {
        for w in LEVELS.windows(2) {
            assert!(w[1].cost() < w[0].cost());
        }
        assert_eq!(LEVELS[0].apply([512, 512], 256), ([512, 512], 256));
        assert_eq!(LEVELS[3].apply([512, 384], 256), ([256, 192], 128));
        assert_eq!(LEVELS[5].apply([20, 20], 8), ([16, 16], 8));
        assert!(interacting(Some(50.0), 200.0));
        assert!(!interacting(Some(250.0), 200.0) && !interacting(None, 200.0));
    }
}

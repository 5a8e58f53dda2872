//! The frames of an animation (thesis Sect. 4.4: the scene rendered at successive times):
//! `voltex render --animate START:END:FPS` renders the scene at t = START + k / FPS for
//! k = 0 ..= floor((END - START) * FPS), frame k into `frame_NNNNN.png`.

use std::path::{Path, PathBuf};

/// The most frames one `--animate` renders.
pub const MAX_FRAMES: u64 = 10_000;

/// `(END - START) * FPS` within this of a whole number counts as that number: 0.1:0.3:10 is
/// three frames, though (0.3 - 0.1) * 10 is 1.9999999999999998 in f64.
const WHOLE: f64 = 1e-9;

/// A `--animate` value that cannot be rendered: what was given and what to give instead.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimelineError {
    #[error("--animate {given}: expected START:END:FPS (seconds, seconds, frames per second), e.g. 0:2:30")]
    Form { given: String },
    #[error("--animate {given}: {what} `{text}` is not a number")]
    NotNumber { given: String, what: &'static str, text: String },
    #[error("--animate {given}: {what} {value} must be finite and within {max:e} seconds (the scene time's range)")]
    OutOfRange { given: String, what: &'static str, value: f64, max: f64 },
    #[error("--animate {given}: END {end} is before START {start}; give END >= START")]
    Backwards { given: String, start: f64, end: f64 },
    #[error("--animate {given}: FPS {fps} must be a positive number of frames per second")]
    Fps { given: String, fps: f64 },
    #[error(
        "--animate {given}: {frames} frames, more than the {max} one run renders; shorten the range or lower FPS \
         (or render it in parts)"
    )]
    TooMany { given: String, frames: f64, max: u64 },
}

/// START, END and FPS of `--animate`, checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timeline {
    pub start: f64,
    pub end: f64,
    pub fps: f64,
    frames: u64,
}

impl std::str::FromStr for Timeline {
    type Err = TimelineError;

    fn from_str(given: &str) -> Result<Self, TimelineError> {
        let g = || given.to_string();
        let parts: Vec<&str> = given.split(':').collect();
        let [start, end, fps] = parts[..] else { return Err(TimelineError::Form { given: g() }) };
        let num = |what: &'static str, text: &str| {
            text.trim().parse::<f64>().map_err(|_| TimelineError::NotNumber {
                given: g(),
                what,
                text: text.to_string(),
            })
        };
        let (start, end, fps) = (num("START", start)?, num("END", end)?, num("FPS", fps)?);
        let max = super::effects::keyframes::MAX_TIME;
        for (what, value) in [("START", start), ("END", end)] {
            if !(value.is_finite() && value.abs() <= max) {
                return Err(TimelineError::OutOfRange { given: g(), what, value, max });
            }
        }
        if end < start {
            return Err(TimelineError::Backwards { given: g(), start, end });
        }
        if !(fps.is_finite() && fps > 0.0) {
            return Err(TimelineError::Fps { given: g(), fps });
        }
        let intervals = ((end - start) * fps + WHOLE).floor();
        if intervals + 1.0 > MAX_FRAMES as f64 {
            return Err(TimelineError::TooMany { given: g(), frames: intervals + 1.0, max: MAX_FRAMES });
        }
        Ok(Self { start, end, fps, frames: intervals as u64 + 1 })
    }
}

impl Timeline {
    /// How many frames: floor((END - START) * FPS) + 1.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// The scene time of frame k: START + k / FPS.
    pub fn time(&self, k: u64) -> f64 {
        self.start + k as f64 / self.fps
    }

    /// Every frame's time, in order.
    pub fn times(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.frames).map(|k| self.time(k))
    }
}

/// Frame k's file in `dir`: `frame_00000.png`, ...
pub fn frame_path(dir: &Path, k: u64) -> PathBuf {
    dir.join(format!("frame_{k:05}.png"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Timeline, TimelineError> {
        s.parse()
    }

    #[test]
    fn frames_run_from_start_by_one_over_fps_up_to_end() {
        let t = parse("0:0.2:10").unwrap();
        assert_eq!(t.frames(), 3);
        assert_eq!(t.times().collect::<Vec<_>>(), vec![0.0, 0.1, 0.2]);
        // END need not fall on a frame: floor((1 - 0) * 2.5) + 1 = 3 frames, 0, 0.4, 0.8.
        assert_eq!(parse("0:1:2.5").unwrap().times().collect::<Vec<_>>(), vec![0.0, 0.4, 0.8]);
        // f64 rounding of END - START does not lose the last frame.
        assert_eq!(parse("0.1:0.3:10").unwrap().frames(), 3);
        assert_eq!(parse("2:2:30").unwrap().frames(), 1, "START = END: one frame");
        assert_eq!(parse("-1:1:1").unwrap().times().collect::<Vec<_>>(), vec![-1.0, 0.0, 1.0]);
        assert_eq!(parse("0:9999:1").unwrap().frames(), MAX_FRAMES);
        assert_eq!(frame_path(Path::new("out"), 7), Path::new("out/frame_00007.png"));
    }

    #[test]
    fn bad_values_say_which_and_why() {
        assert!(matches!(parse("0:1"), Err(TimelineError::Form { .. })));
        assert!(matches!(parse("0:1:2:3"), Err(TimelineError::Form { .. })));
        let e = parse("0:x:30").unwrap_err();
        assert!(matches!(&e, TimelineError::NotNumber { what: "END", text, .. } if text == "x"), "{e:?}");
        assert!(e.to_string().contains("END `x` is not a number"), "{e}");
        assert!(matches!(parse("2:1:30"), Err(TimelineError::Backwards { .. })));
        assert!(parse("2:1:30").unwrap_err().to_string().contains("END 1 is before START 2"));
        assert!(matches!(parse("0:1:0"), Err(TimelineError::Fps { .. })));
        assert!(matches!(parse("0:1:-5"), Err(TimelineError::Fps { .. })));
        assert!(matches!(parse("0:1:NaN"), Err(TimelineError::Fps { .. })));
        assert!(matches!(parse("0:inf:1"), Err(TimelineError::OutOfRange { what: "END", .. })));
        let e = parse("0:10000:1").unwrap_err();
        assert!(matches!(e, TimelineError::TooMany { max: MAX_FRAMES, .. }), "{e:?}");
        assert!(e.to_string().contains("10001 frames"), "{e}");
    }
}

//! The demo's scene clock (thesis Sect. 4.4: procedural textures animated "in real-time" by
//! their parameters over time): while it plays, the scene time advances with wall time; it
//! pauses and resumes, and steps one frame of 1/30 s while paused. Plain logic, driven by
//! the event loop with the wall time between frames, so the tests need no window.

use crate::scene::effects::keyframes::MAX_TIME;

/// One frame step: 1/30 s of scene time.
pub const STEP: f64 = 1.0 / 30.0;

#[derive(Clone, Debug, PartialEq)]
pub struct Clock {
    /// The scene time, seconds.
    pub time: f64,
    pub playing: bool,
    /// Where it started: it returns there rather than leave the scene time's range.
    start: f64,
}

impl Clock {
    /// A clock at the scene's time, playing.
    pub fn new(time: f64) -> Self {
        Self { time, playing: true, start: time }
    }

    /// Move on by `elapsed` seconds of wall time when playing.
    pub fn advance(&mut self, elapsed: f64) {
        if self.playing && elapsed.is_finite() && elapsed > 0.0 {
            self.time += elapsed;
            if self.time > MAX_TIME {
                self.time = self.start;
            }
        }
    }

    /// Pause or resume; what it did.
    pub fn toggle(&mut self) -> String {
        self.playing = !self.playing;
        format!("scene time {} s ({})", self.time, if self.playing { "playing" } else { "paused" })
    }

    /// Pause (if playing) and move on one frame; what it did.
    pub fn step(&mut self) -> String {
        self.playing = false;
        self.time += STEP;
        if self.time > MAX_TIME {
            self.time = self.start;
        }
        format!("scene time {} s (paused, stepped 1/30 s)", self.time)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_plays_with_wall_time_pauses_and_steps_one_frame() {
        let mut c = Clock::new(1.0);
        c.advance(0.25);
        assert_eq!(c.time, 1.25);
        assert!(c.toggle().contains("paused"));
        c.advance(10.0);
        assert_eq!(c.time, 1.25, "a paused clock stands still");
        c.step();
        assert_eq!(c.time, 1.25 + STEP);
        assert!(!c.playing);
        assert!(c.toggle().contains("playing"));
        c.advance(0.5);
        assert_eq!(c.time, 1.25 + STEP + 0.5);
        // Stepping while playing pauses first.
        let t = c.time;
        c.step();
        assert_eq!((c.time, c.playing), (t + STEP, false));
        c.playing = true;
        c.advance(f64::NAN);
        c.advance(-1.0);
        assert_eq!(c.time, t + STEP, "no time from a clock going backwards");
        c.advance(2.0 * MAX_TIME);
        assert_eq!(c.time, 1.0, "back to the start rather than past the scene time's range");
    }
}

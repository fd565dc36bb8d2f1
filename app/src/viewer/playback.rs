//! The playback clock: which frame the views show, play and pause, and the measured frame rate.

use std::time::Instant;

/// Where playback is.
#[derive(Debug)]
pub struct Playback {
    /// The frame shown (fractional while playing).
    pub frame: f32,
    /// Playing or paused.
    pub playing: bool,
    last_tick: Option<Instant>,
    /// Frames per second of the window, smoothed.
    pub fps_estimate: f32,
}

impl Default for Playback {
    fn default() -> Self {
        Self {
            frame: 0.0,
            playing: true,
            last_tick: None,
            fps_estimate: 0.0,
        }
    }
}

impl Playback {
    /// Advances by the time since the last call (at most 0.1 s) at 30 fps times `speed`, over a
    /// motion of `len` frames; returns the unclamped seconds since the last call (`None` the
    /// first time).
    pub fn tick(&mut self, len: usize, speed: f32, looping: bool) -> Option<f64> {
        let now = Instant::now();
        let raw = self.last_tick.map(|t| (now - t).as_secs_f64());
        self.last_tick = Some(now);
        let dt = (raw.unwrap_or(0.0) as f32).min(0.1);
        if dt > 0.0 {
            self.fps_estimate = 0.9 * self.fps_estimate + 0.1 / dt;
        }
        let len = len as f32;
        if self.playing {
            self.frame += dt * 30.0 * speed;
            if self.frame > len - 1.0 {
                self.frame = if looping { 0.0 } else { len - 1.0 };
            }
        }
        self.frame = self.frame.clamp(0.0, (len - 1.0).max(0.0));
        raw
    }

    /// One frame on (`+1`) or back (`-1`), paused.
    pub fn step(&mut self, by: f32, len: usize) {
        self.frame = (self.frame + by).clamp(0.0, (len as f32 - 1.0).max(0.0));
        self.playing = false;
    }

    /// The frame shown, as an index.
    pub fn index(&self) -> usize {
        self.frame as usize
    }

    /// Seconds until the shown frame index changes while playing at `speed`:
    /// `(1 - fract(frame)) / (30 speed)`, at least 1 ms.
    pub fn until_next_frame(&self, speed: f32) -> f32 {
        let left = 1.0 - self.frame.fract();
        (left / (30.0 * speed.max(0.01))).max(0.001)
    }
}

#[cfg(test)]
mod tests {
    use super::Playback;

    #[test]
    fn the_next_repaint_comes_when_the_frame_changes() {
        let p = Playback {
            frame: 10.25,
            ..Default::default()
        };
        assert!((p.until_next_frame(1.0) - 0.75 / 30.0).abs() < 1e-6);
        assert!((p.until_next_frame(2.0) - 0.75 / 60.0).abs() < 1e-6);
        let on_a_boundary = Playback::default();
        assert!((on_a_boundary.until_next_frame(1.0) - 1.0 / 30.0).abs() < 1e-6);
        assert!(on_a_boundary.until_next_frame(1e9) >= 0.001);
    }
}

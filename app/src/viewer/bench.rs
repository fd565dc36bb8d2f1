//! `PHYSDIFF_VIEWER_BENCH=1`: the viewer toggles a projection step every few seconds and prints
//! its frame rates to stderr, idle and during a recompute.

use std::time::Instant;

/// Frame-rate bookkeeping of the benchmark mode.
#[derive(Debug, Default)]
pub struct Bench {
    started: Option<Instant>,
    last_toggle: Option<Instant>,
    idle: (u32, f64),
    busy: (u32, f64),
    toggles: u32,
    recompute_secs: Vec<f64>,
}

impl Bench {
    /// The benchmark, if `PHYSDIFF_VIEWER_BENCH` is set.
    pub fn from_env() -> Option<Self> {
        std::env::var_os("PHYSDIFF_VIEWER_BENCH").map(|_| Self::default())
    }

    /// Counts a frame of `dt` seconds, idle or `busy`; every 3 s (when idle, once a run has
    /// finished) prints the line and returns `true`: time to toggle a step. `last_recompute` is
    /// the duration of the last recompute.
    pub fn tick(&mut self, dt: f64, busy: bool, ready: bool, last_recompute: Option<f64>) -> bool {
        let started = *self.started.get_or_insert_with(Instant::now);
        let counter = if busy { &mut self.busy } else { &mut self.idle };
        counter.0 += 1;
        counter.1 += dt;
        let due = self
            .last_toggle
            .is_none_or(|t| t.elapsed().as_secs_f64() > 3.0);
        if busy || !due || started.elapsed().as_secs_f64() <= 3.0 || !ready {
            return false;
        }
        if self.toggles > 0
            && let Some(s) = last_recompute
        {
            self.recompute_secs.push(s);
        }
        self.toggles += 1;
        self.last_toggle = Some(Instant::now());
        eprintln!(
            "viewer bench: idle {:.1} fps ({} frames), during recompute {:.1} fps ({} frames), toggle -> final motion {:?} s",
            self.idle.0 as f64 / self.idle.1.max(1e-9),
            self.idle.0,
            self.busy.0 as f64 / self.busy.1.max(1e-9),
            self.busy.0,
            self.recompute_secs
        );
        true
    }
}

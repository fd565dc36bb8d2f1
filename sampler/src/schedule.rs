//! Noise schedules, in the variance-exploding form the paper writes its algorithms in.
//!
//! A model trained in the usual variance-preserving form, `x_t^vp = sqrt(abar_t) x + sqrt(1 - abar_t) eps`,
//! sees the same data as the paper's `x_t = x + sigma_t eps` (Sec. 3.1, `p_t(x_t | x) = N(x, sigma_t^2 I)`)
//! scaled by `sqrt(abar_t)`, with `sigma_t = sqrt((1 - abar_t) / abar_t)` and
//! `x_t^vp = x_t / sqrt(1 + sigma_t^2)`.

/// Why a schedule cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScheduleError {
    /// Zero training steps, or more sampling steps than training steps.
    #[error("bad step counts: {sampling} sampling steps of {training} training steps")]
    Steps {
        /// Sampling steps asked for.
        sampling: usize,
        /// Training steps of the schedule.
        training: usize,
    },
}

/// A discrete noise schedule of `T` training steps: `abar[t]` for `t = 1..=T` (index `t - 1`).
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseSchedule {
    abar: Vec<f64>,
}

impl NoiseSchedule {
    /// The cosine schedule (Nichol & Dhariwal 2021, Eq. 17):
    /// `abar(t) = f(t) / f(0)`, `f(t) = cos^2(((t / T) + s) / (1 + s) * pi / 2)`, `s = 0.008`, with
    /// each step's `beta_t = 1 - abar(t) / abar(t - 1)` clipped to 0.999.
    pub fn cosine(training_steps: usize) -> Result<Self, ScheduleError> {
        if training_steps == 0 {
            return Err(ScheduleError::Steps {
                sampling: 0,
                training: 0,
            });
        }
        let s = 0.008;
        let f = |t: f64| {
            (((t / training_steps as f64) + s) / (1.0 + s) * std::f64::consts::FRAC_PI_2)
                .cos()
                .powi(2)
        };
        let mut abar = Vec::with_capacity(training_steps);
        let mut prev = 1.0;
        for t in 1..=training_steps {
            let beta = (1.0 - f(t as f64) / f(t as f64 - 1.0)).min(0.999);
            prev *= 1.0 - beta;
            abar.push(prev);
        }
        Ok(Self { abar })
    }

    /// Number of training steps `T`.
    pub fn training_steps(&self) -> usize {
        self.abar.len()
    }

    /// `abar_t` for `t` in `1..=T`; `abar_0 = 1`.
    pub fn alpha_bar(&self, t: usize) -> f64 {
        if t == 0 {
            1.0
        } else {
            self.abar[(t - 1).min(self.abar.len() - 1)]
        }
    }

    /// The variance-exploding noise level `sigma_t = sqrt((1 - abar_t) / abar_t)`; `sigma_0 = 0`.
    pub fn sigma(&self, t: usize) -> f64 {
        let a = self.alpha_bar(t);
        ((1.0 - a) / a).sqrt()
    }

    /// `S` training timesteps evenly spaced from `T` down to 1 (rounded), the sampling steps
    /// of a respaced sampler, in sampling order (noisiest first).
    pub fn respaced(&self, sampling_steps: usize) -> Result<Vec<usize>, ScheduleError> {
        let t = self.training_steps();
        if sampling_steps == 0 || sampling_steps > t {
            return Err(ScheduleError::Steps {
                sampling: sampling_steps,
                training: t,
            });
        }
        if sampling_steps == 1 {
            return Ok(vec![t]);
        }
        Ok((0..sampling_steps)
            .map(|i| {
                let x = t as f64 - (t - 1) as f64 * i as f64 / (sampling_steps - 1) as f64;
                x.round() as usize
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_schedule_runs_from_clean_to_pure_noise() {
        let s = NoiseSchedule::cosine(1000).expect("schedule");
        assert_eq!(s.sigma(0), 0.0);
        assert!(s.sigma(1) < 0.02, "sigma_1 = {}", s.sigma(1));
        assert!(
            s.sigma(1000) > 100.0,
            "sigma_T = {} must dwarf the data's unit std",
            s.sigma(1000)
        );
        for t in 1..1000 {
            assert!(s.sigma(t + 1) > s.sigma(t), "sigma increases with t");
        }
        // The VP form and the VE form describe the same noise-to-signal ratio.
        let t = 500;
        let vp_ratio = (1.0 - s.alpha_bar(t)).sqrt() / s.alpha_bar(t).sqrt();
        assert!((vp_ratio - s.sigma(t)).abs() < 1e-12);
    }

    #[test]
    fn respacing_is_even_and_ends_at_one() {
        let s = NoiseSchedule::cosine(1000).expect("schedule");
        let steps = s.respaced(50).expect("respaced");
        assert_eq!(steps.len(), 50);
        assert_eq!((steps[0], steps[49]), (1000, 1));
        assert!(steps.windows(2).all(|w| w[0] > w[1]));
        assert!(s.respaced(0).is_err() && s.respaced(1001).is_err());
    }
}

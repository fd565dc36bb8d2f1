//! The physics-guided sampler: the paper's Algorithms 1 and 2 in their variance-exploding form.
//!
//! One step from time `t` to `s < t` (Algorithm 2; Algorithm 1 is the same without line 3-7):
//! 1. `x~ = D(x_t, t, c)` (with classifier-free guidance, `x~ = x~_u + w (x~_c - x~_u)`);
//! 2. `x^ = P(x~)` if the schedule projects at this step, else `x^ = x~`;
//! 3. `v_s = (1 - eta) sigma_s^2 (sigma_t^2 - sigma_s^2) / sigma_t^2`;
//! 4. `mu_s = x^ + sqrt(sigma_s^2 - v_s) / sigma_t (x_t - x^)`;
//! 5. `x_s = mu_s + sqrt(v_s) z`, `z ~ N(0, I)`.
//!
//! With the paper's convention, `eta = 0` is DDPM (`v_s` is the DDPM posterior variance, and
//! `mu_s = x^ + sigma_s^2 / sigma_t^2 (x_t - x^)`) and `eta = 1` is the deterministic DDIM
//! (`v_s = 0`, `mu_s = x^ + sigma_s / sigma_t (x_t - x^)`). The chain starts at
//! `x_T = sigma_T z`; the last step has `sigma_s = 0`, so `x_0 = x^`.
//!
//! Every step's noise comes from its own random stream `(seed, step)`, so that
//! [`Sampler::resume_from`] reproduces a full run with the new schedule bit for bit.

use crate::projection_schedule::ProjectionSchedule;
use crate::rng::Rng;
use crate::schedule::NoiseSchedule;

/// Motion features in the denoiser's normalised space: `frames x dim`, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Frames.
    pub frames: usize,
    /// Numbers per frame.
    pub dim: usize,
    /// `frames * dim` numbers.
    pub data: Vec<f32>,
}

impl Sample {
    /// The same shape with every number passed through `f`.
    pub fn map(&self, f: impl Fn(f32) -> f32) -> Sample {
        Sample {
            frames: self.frames,
            dim: self.dim,
            data: self.data.iter().map(|&v| f(v)).collect(),
        }
    }
}

/// Why sampling stopped.
#[derive(Debug, thiserror::Error)]
pub enum SampleError {
    /// The denoiser failed or returned something unusable.
    #[error("denoiser: {0}")]
    Denoiser(String),
    /// The evaluator failed or returned something unusable.
    #[error("evaluator: {0}")]
    Evaluator(String),
    /// The projection failed.
    #[error("projection: {0}")]
    Projection(String),
    /// A value became NaN or infinite.
    #[error("step {step}: {what} is not finite")]
    NotFinite {
        /// Sampling step (0 = first).
        step: usize,
        /// Which quantity.
        what: &'static str,
    },
    /// Stopped by the caller.
    #[error("cancelled")]
    Cancelled,
    /// Bad settings.
    #[error("{0}")]
    Settings(String),
}

/// What a motion is conditioned on: its content (the action class) and its style, each `None`
/// for its null token (the model's unconditional embedding of it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Condition {
    /// Content class; `None`: any content.
    pub content: Option<usize>,
    /// Style; `None`: any style.
    pub style: Option<usize>,
}

impl Condition {
    /// Unconditional: null content and null style.
    pub const NONE: Condition = Condition {
        content: None,
        style: None,
    };

    /// The content `c` in any style.
    pub fn content(c: usize) -> Self {
        Self {
            content: Some(c),
            style: None,
        }
    }

    /// True when both are null (guidance has nothing to push towards).
    pub fn is_none(&self) -> bool {
        self.content.is_none() && self.style.is_none()
    }
}

/// The denoiser `D(x_t, t, c)` in the variance-exploding form: given `x_t = x + sigma_t eps`
/// (normalised features), it returns its estimate of `x`.
pub trait Denoiser {
    /// `D(x_t, t, c)` with classifier-free guidance `w`: `x~_u + w (x~_c - x~_u)`, `x~_c` under
    /// `cond`, `x~_u` with both content and style null (`w = 1`: conditional only;
    /// [`Condition::NONE`]: unconditional). `t` is the training timestep, `sigma` its noise level.
    fn denoise(
        &mut self,
        x_t: &Sample,
        t: usize,
        sigma: f64,
        cond: Condition,
        guidance: f32,
    ) -> Result<Sample, SampleError>;
}

/// The physics projection `P` on normalised features (the wiring decodes, simulates, encodes).
pub trait Projection {
    /// `x^ = P(x~)` where `x^` is the result: the last sampling step's projection (its
    /// `sigma_next = 0`, so `x_0 = x^`) or a post-processing one.
    fn project(&mut self, x: &Sample) -> Result<Sample, SampleError>;

    /// `x^ = P(x~)` at a sampling step before the last, whose `x^` only guides the later
    /// denoising steps (Algorithm 2's `x_s` is drawn around it): it may be simulated more coarsely
    /// than the result. By default the same as [`Projection::project`].
    fn project_guide(&mut self, x: &Sample) -> Result<Sample, SampleError> {
        self.project(x)
    }

    /// What the denoiser is given back of a guiding projection `x^ = P(x~)` (Algorithm 2's `x_s`
    /// is drawn around it), with `raw` the denoiser's `x~` before [`Projection::correct`] and `x`
    /// the corrected one that was projected: by default `x^` itself. The step's record keeps
    /// `x^`, the simulated motion; only the update to `x_s` reads this (the wiring may give back
    /// what it, not the simulation, put into `x^`).
    fn given_back(
        &mut self,
        _raw: &Sample,
        _x: &Sample,
        projected: &Sample,
    ) -> Result<Sample, SampleError> {
        Ok(projected.clone())
    }

    /// `x~` corrected before it is used as a motion: projected (where the schedule says) or
    /// taken as the result (the last step's). A cheap kinematic correction, such as the root
    /// carried by the legs; by default none. The steps between keep the denoiser's own `x~`.
    fn correct(&mut self, x: Sample) -> Result<Sample, SampleError> {
        Ok(x)
    }
}

/// Whether sampling step `step` (sampling order) of `steps` only guides the later denoising steps
/// when it projects ([`Projection::project_guide`]): every step but the last, whose
/// `sigma_next = 0` makes its `x^` the result.
pub fn guides(step: usize, steps: usize) -> bool {
    step + 1 < steps
}

/// One sampling step as it happened.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// Training timestep `t` of this step.
    pub t: usize,
    /// `sigma_t`.
    pub sigma: f64,
    /// `sigma_s` of the step it leads to.
    pub sigma_next: f64,
    /// The noisy input `x_t`.
    pub x_t: Sample,
    /// The denoised motion `x~`.
    pub denoised: Sample,
    /// The projected motion `x^`, when this step projected.
    pub projected: Option<Sample>,
    /// The noise `z` drawn for `x_s` (none when `v_s = 0`).
    pub noise: Option<Vec<f32>>,
}

/// A whole run: every step, and the result.
#[derive(Debug, Clone, PartialEq)]
pub struct History {
    /// Steps in sampling order.
    pub steps: Vec<StepRecord>,
    /// The final sample (after post-processing projections, if any).
    pub result: Sample,
    /// The result before post-processing.
    pub kinematic_result: Sample,
    /// The schedule that made it.
    pub schedule: ProjectionSchedule,
}

/// Progress of a run, for a progress bar: `done` of `total` steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Steps done.
    pub done: usize,
    /// All steps (sampling steps plus post-processing projections).
    pub total: usize,
}

/// Sampling settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampler {
    /// The training noise schedule.
    pub noise: NoiseSchedule,
    /// Training timesteps of the sampling steps, noisiest first.
    pub timesteps: Vec<usize>,
    /// The paper's eta: 0 = DDPM-like, 1 = deterministic DDIM.
    pub eta: f32,
    /// Classifier-free guidance scale.
    pub guidance: f32,
    /// Random seed.
    pub seed: u64,
}

fn finite(s: &Sample, step: usize, what: &'static str) -> Result<(), SampleError> {
    if s.data.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(SampleError::NotFinite { step, what })
    }
}

fn check_shape(s: &Sample, frames: usize, dim: usize, who: &str) -> Result<(), SampleError> {
    if s.frames == frames && s.dim == dim && s.data.len() == frames * dim {
        Ok(())
    } else {
        Err(SampleError::Settings(format!(
            "{who} returned {}x{} for {frames}x{dim}",
            s.frames, s.dim
        )))
    }
}

impl Sampler {
    /// A sampler of `steps` steps respaced from `noise`.
    pub fn new(
        noise: NoiseSchedule,
        steps: usize,
        eta: f32,
        guidance: f32,
        seed: u64,
    ) -> Result<Self, SampleError> {
        let timesteps = noise
            .respaced(steps)
            .map_err(|e| SampleError::Settings(e.to_string()))?;
        if !(0.0..=1.0).contains(&eta) || !guidance.is_finite() {
            return Err(SampleError::Settings(format!(
                "eta must be in [0, 1] and guidance finite (eta {eta}, guidance {guidance})"
            )));
        }
        Ok(Self {
            noise,
            timesteps,
            eta,
            guidance,
            seed,
        })
    }

    /// `v_s = (1 - eta) sigma_s^2 (sigma_t^2 - sigma_s^2) / sigma_t^2` (see the module docs).
    pub fn variance(&self, sigma_t: f64, sigma_s: f64) -> f64 {
        let (t2, s2) = (sigma_t * sigma_t, sigma_s * sigma_s);
        ((1.0 - self.eta as f64) * s2 * (t2 - s2) / t2).max(0.0)
    }

    fn sigma_after(&self, k: usize) -> f64 {
        self.timesteps
            .get(k + 1)
            .map_or(0.0, |&t| self.noise.sigma(t))
    }

    /// The starting noise `x_T = sigma_T z`.
    pub fn initial(&self, frames: usize, dim: usize) -> Sample {
        let sigma = self.noise.sigma(self.timesteps[0]) as f32;
        let z = Rng::new(self.seed, u64::MAX).normals(frames * dim);
        Sample {
            frames,
            dim,
            data: z.into_iter().map(|v| v * sigma).collect(),
        }
    }

    /// A full run (see [`Sampler::resume_from`] for the arguments).
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &self,
        denoiser: &mut dyn Denoiser,
        projection: &mut dyn Projection,
        cond: Condition,
        frames: usize,
        dim: usize,
        schedule: &ProjectionSchedule,
        on_progress: &mut dyn FnMut(Progress) -> bool,
    ) -> Result<History, SampleError> {
        let start = History {
            steps: Vec::new(),
            result: self.initial(frames, dim),
            kinematic_result: self.initial(frames, dim),
            schedule: schedule.clone(),
        };
        self.resume_from(&start, 0, denoiser, projection, cond, schedule, on_progress)
    }

    /// Recomputes a run from sampling step `k` on with `schedule`, keeping `previous.steps[..k]`
    /// (their `x_t` and the `x_t` of step `k` do not depend on what comes later). Equal, bit for
    /// bit, to a full run with `schedule`. `on_progress` is called after every step; returning
    /// `false` cancels.
    #[allow(clippy::too_many_arguments)]
    pub fn resume_from(
        &self,
        previous: &History,
        k: usize,
        denoiser: &mut dyn Denoiser,
        projection: &mut dyn Projection,
        cond: Condition,
        schedule: &ProjectionSchedule,
        on_progress: &mut dyn FnMut(Progress) -> bool,
    ) -> Result<History, SampleError> {
        let n = self.timesteps.len();
        let k = k.min(previous.steps.len());
        let (frames, dim) = (previous.result.frames, previous.result.dim);
        let mask = schedule.mask(n);
        let total = n + schedule.post();
        let mut steps: Vec<StepRecord> = previous.steps[..k].to_vec();
        let mut x = match previous.steps.get(k) {
            Some(s) => s.x_t.clone(),
            None if k == 0 => self.initial(frames, dim),
            // Every sampling step kept: only post-processing projections remain.
            None if k == n && previous.steps.len() == n => previous.kinematic_result.clone(),
            None => {
                return Err(SampleError::Settings(format!(
                    "cannot resume from step {k} of {}",
                    previous.steps.len()
                )));
            }
        };
        for (step, &t) in self.timesteps.iter().enumerate().skip(k) {
            let sigma = self.noise.sigma(t);
            let sigma_next = self.sigma_after(step);
            let denoised = denoiser.denoise(&x, t, sigma, cond, self.guidance)?;
            check_shape(&denoised, frames, dim, "the denoiser")?;
            finite(&denoised, step, "the denoised motion")?;
            // A guide's x~ before its correction, for what it is given back.
            let raw = (mask[step] && guides(step, n)).then(|| denoised.clone());
            let denoised = if mask[step] || step + 1 == n {
                let c = projection.correct(denoised)?;
                check_shape(&c, frames, dim, "the correction")?;
                finite(&c, step, "the corrected motion")?;
                c
            } else {
                denoised
            };
            let projected = if mask[step] {
                let p = if guides(step, n) {
                    projection.project_guide(&denoised)?
                } else {
                    projection.project(&denoised)?
                };
                check_shape(&p, frames, dim, "the projection")?;
                finite(&p, step, "the projected motion")?;
                Some(p)
            } else {
                None
            };
            let given = match (&projected, &raw) {
                (Some(p), Some(raw)) => {
                    let g = projection.given_back(raw, &denoised, p)?;
                    check_shape(&g, frames, dim, "the guide given back")?;
                    finite(&g, step, "the guide given back")?;
                    Some(g)
                }
                _ => None,
            };
            let xh = given.as_ref().or(projected.as_ref()).unwrap_or(&denoised);
            let v = self.variance(sigma, sigma_next);
            let coef = ((sigma_next * sigma_next - v).max(0.0).sqrt() / sigma) as f32;
            let noise = (v > 0.0).then(|| Rng::new(self.seed, step as u64).normals(frames * dim));
            let sd = v.sqrt() as f32;
            let next: Vec<f32> = (0..frames * dim)
                .map(|i| {
                    xh.data[i]
                        + coef * (x.data[i] - xh.data[i])
                        + noise.as_ref().map_or(0.0, |z| sd * z[i])
                })
                .collect();
            let next = Sample {
                frames,
                dim,
                data: next,
            };
            finite(&next, step, "x_s")?;
            steps.push(StepRecord {
                t,
                sigma,
                sigma_next,
                x_t: x,
                denoised,
                projected,
                noise,
            });
            x = next;
            if !on_progress(Progress {
                done: step + 1,
                total,
            }) {
                return Err(SampleError::Cancelled);
            }
        }
        let kinematic_result = x.clone();
        for i in 0..schedule.post() {
            x = projection.project(&x)?;
            check_shape(&x, frames, dim, "the projection")?;
            finite(&x, n, "the post-processed motion")?;
            if !on_progress(Progress {
                done: n + i + 1,
                total,
            }) {
                return Err(SampleError::Cancelled);
            }
        }
        Ok(History {
            steps,
            result: x,
            kinematic_result,
            schedule: schedule.clone(),
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A test denoiser from a function of `x_t` and `sigma`.
    pub(crate) struct FnDenoiser<F>(pub F);
    impl<F: FnMut(&Sample, f64) -> Sample> Denoiser for FnDenoiser<F> {
        fn denoise(
            &mut self,
            x: &Sample,
            _: usize,
            sigma: f64,
            _: Condition,
            _: f32,
        ) -> Result<Sample, SampleError> {
            Ok((self.0)(x, sigma))
        }
    }

    /// The ideal denoiser of a data distribution that is one point `x*`: `D(x_t) = x*`.
    fn point(target: Vec<f32>) -> FnDenoiser<impl FnMut(&Sample, f64) -> Sample> {
        FnDenoiser(move |x: &Sample, _| Sample {
            frames: x.frames,
            dim: x.dim,
            data: target.clone(),
        })
    }

    /// The ideal denoiser of N(0, I) data: `D(x_t) = x_t / (1 + sigma^2)`.
    pub(crate) struct GaussDenoiser;
    impl Denoiser for GaussDenoiser {
        fn denoise(
            &mut self,
            x: &Sample,
            _: usize,
            sigma: f64,
            _: Condition,
            _: f32,
        ) -> Result<Sample, SampleError> {
            let k = (1.0 / (1.0 + sigma * sigma)) as f32;
            Ok(x.map(|v| v * k))
        }
    }

    /// A "projection" that clamps every number to [-0.5, 0.5] and counts its calls.
    #[derive(Default)]
    struct Clamp(usize);
    impl Projection for Clamp {
        fn project(&mut self, x: &Sample) -> Result<Sample, SampleError> {
            self.0 += 1;
            Ok(x.map(|v| v.clamp(-0.5, 0.5)))
        }
    }

    /// A run of `s` with the Gaussian denoiser, unconditioned, `frames x dim`.
    fn gauss_run(
        s: &Sampler,
        p: &mut dyn Projection,
        frames: usize,
        dim: usize,
        schedule: &ProjectionSchedule,
    ) -> History {
        s.run(
            &mut GaussDenoiser,
            p,
            Condition::NONE,
            frames,
            dim,
            schedule,
            &mut |_| go(),
        )
        .expect("runs")
    }

    fn sampler(eta: f32, seed: u64) -> Sampler {
        Sampler::new(
            NoiseSchedule::cosine(1000).expect("schedule"),
            50,
            eta,
            1.0,
            seed,
        )
        .expect("sampler")
    }

    fn go() -> bool {
        true
    }

    #[test]
    fn both_ends_of_eta_reach_the_data() {
        let target: Vec<f32> = (0..12).map(|i| i as f32 * 0.1 - 0.5).collect();
        for eta in [0.0, 1.0] {
            let h = sampler(eta, 3)
                .run(
                    &mut point(target.clone()),
                    &mut Clamp::default(),
                    Condition::NONE,
                    4,
                    3,
                    &ProjectionSchedule::None,
                    &mut |_| go(),
                )
                .expect("runs");
            assert_eq!(
                h.result.data, target,
                "eta {eta}: a point distribution is sampled exactly"
            );
            // eta = 1 draws no noise at all; eta = 0 draws it at every step but the last.
            let drawn = h.steps.iter().filter(|s| s.noise.is_some()).count();
            assert_eq!(drawn, if eta == 1.0 { 0 } else { 49 });
        }
        // v_s at both ends and in between.
        let s = sampler(0.0, 0);
        assert!((s.variance(2.0, 1.0) - 0.75).abs() < 1e-12);
        assert_eq!(sampler(1.0, 0).variance(2.0, 1.0), 0.0);
        assert!((sampler(0.5, 0).variance(2.0, 1.0) - 0.375).abs() < 1e-12);
    }

    /// With the exact denoiser of N(0, 1) data, DDIM (eta = 1, the probability-flow ODE) keeps the
    /// unit variance; DDPM with the posterior variance (eta = 0) shrinks it a little at 50 steps,
    /// as the plug-in posterior ignores the uncertainty of `x` given `x_t`.
    #[test]
    fn samples_of_a_gaussian_have_the_right_spread() {
        for (eta, lo, hi) in [(1.0, 0.95, 1.05), (0.0, 0.8, 1.0)] {
            let h = gauss_run(
                &sampler(eta, 11),
                &mut Clamp::default(),
                500,
                10,
                &ProjectionSchedule::None,
            );
            let n = h.result.data.len() as f64;
            let var = h
                .result
                .data
                .iter()
                .map(|x| (*x as f64).powi(2))
                .sum::<f64>()
                / n;
            assert!((lo..hi).contains(&var), "eta {eta}: variance {var}");
        }
    }

    #[test]
    fn schedules_project_where_they_say_and_post_processing_comes_after() {
        let s = sampler(0.0, 5);
        let mut p = Clamp::default();
        let h = s
            .run(
                &mut GaussDenoiser,
                &mut p,
                Condition::content(2),
                6,
                4,
                &ProjectionSchedule::paper_default(),
                &mut |_| go(),
            )
            .expect("runs");
        assert_eq!(p.0, 4);
        assert!(
            h.steps[46..].iter().all(|st| st.projected.is_some())
                && h.steps[..46].iter().all(|st| st.projected.is_none())
        );
        assert!(
            h.result.data.iter().all(|v| v.abs() <= 0.5),
            "the last step's projection is the result"
        );
        let mut p = Clamp::default();
        let post = gauss_run(&s, &mut p, 6, 4, &ProjectionSchedule::Post(2));
        assert_eq!(p.0, 2);
        assert!(post.steps.iter().all(|st| st.projected.is_none()));
        assert_ne!(post.kinematic_result, post.result);
    }

    /// A projection that records, per call, whether it was asked for a guide.
    #[derive(Default)]
    struct Calls(Vec<bool>);
    impl Projection for Calls {
        fn project(&mut self, x: &Sample) -> Result<Sample, SampleError> {
            self.0.push(false);
            Ok(x.clone())
        }
        fn project_guide(&mut self, x: &Sample) -> Result<Sample, SampleError> {
            self.0.push(true);
            Ok(x.clone())
        }
    }

    /// Counts corrections and projections; a correction shifts every number by 1.
    #[derive(Default)]
    struct Shift {
        corrected: usize,
        projected_shifted: Vec<bool>,
    }
    impl Projection for Shift {
        fn project(&mut self, x: &Sample) -> Result<Sample, SampleError> {
            self.projected_shifted.push(x.data.iter().all(|v| *v > 0.5));
            Ok(x.clone())
        }
        fn correct(&mut self, x: Sample) -> Result<Sample, SampleError> {
            self.corrected += 1;
            Ok(x.map(|v| v.abs() + 1.0))
        }
    }

    #[test]
    fn the_motions_used_are_corrected_and_kept_so() {
        let s = sampler(0.0, 5);
        let run = |schedule: ProjectionSchedule| {
            let mut p = Shift::default();
            let h = gauss_run(&s, &mut p, 6, 4, &schedule);
            (p, h)
        };
        // No projection: only the result is corrected.
        let (p, h) = run(ProjectionSchedule::None);
        assert_eq!(p.corrected, 1);
        let last = h.steps.last().expect("steps");
        assert!(last.denoised.data.iter().all(|v| *v >= 1.0));
        assert!(h.steps[0].denoised.data.iter().any(|v| *v < 1.0));
        // end4space1: the four projected steps (the last among them), each projecting what was
        // corrected, the history keeping the corrected x~.
        let (p, h) = run(ProjectionSchedule::paper_default());
        assert_eq!(p.corrected, 4);
        assert_eq!(p.projected_shifted, [true; 4]);
        let corrected = h
            .steps
            .iter()
            .filter(|st| st.denoised.data.iter().all(|v| *v >= 1.0))
            .count();
        assert_eq!(corrected, 4);
    }

    #[test]
    fn only_the_projection_that_is_the_result_runs_in_full() {
        let s = sampler(0.0, 5);
        let calls = |schedule: ProjectionSchedule| {
            let mut p = Calls::default();
            gauss_run(&s, &mut p, 6, 4, &schedule);
            p.0
        };
        // end4space1: three guides, then the last step's projection, the result.
        assert_eq!(
            calls(ProjectionSchedule::paper_default()),
            [true, true, true, false]
        );
        // Uniform spacing includes the last step too.
        assert_eq!(
            calls(ProjectionSchedule::Uniform(4)),
            [true, true, true, false]
        );
        // Steps 10 and 5 from the end: denoising steps follow both, so both guide.
        let steps = ProjectionSchedule::Steps([5, 10].into_iter().collect());
        assert_eq!(calls(steps), [true, true]);
        // Post-processing projections are results.
        assert_eq!(calls(ProjectionSchedule::Post(2)), [false, false]);
    }

    /// Projects as the identity and gives a guide back shifted by `self.0`.
    struct GivesBack(f32);
    impl Projection for GivesBack {
        fn project(&mut self, x: &Sample) -> Result<Sample, SampleError> {
            Ok(x.clone())
        }
        fn given_back(
            &mut self,
            _raw: &Sample,
            _x: &Sample,
            p: &Sample,
        ) -> Result<Sample, SampleError> {
            let shift = self.0;
            Ok(p.map(|v| v + shift))
        }
    }

    #[test]
    fn a_guide_is_recorded_as_simulated_and_given_back_as_the_projection_says() {
        let s = sampler(0.5, 5);
        let schedule = ProjectionSchedule::paper_default();
        let plain = gauss_run(&s, &mut GivesBack(0.0), 6, 4, &schedule);
        let shifted = gauss_run(&s, &mut GivesBack(100.0), 6, 4, &schedule);
        let n = plain.steps.len();
        let first = n - 4;
        // Up to the first guide the runs are the same, its record too (the simulated x^).
        assert_eq!(plain.steps[first].projected, shifted.steps[first].projected);
        // The next step is drawn around what was given back.
        let (a, b) = (&plain.steps[first + 1].x_t, &shifted.steps[first + 1].x_t);
        assert!(a.data.iter().zip(&b.data).all(|(a, b)| b - a > 1.0));
        // The result's projection is not a guide: a run whose only projection is the last
        // step's gives nothing back.
        let last = ProjectionSchedule::Steps([0].into_iter().collect());
        let plain = gauss_run(&s, &mut GivesBack(0.0), 6, 4, &last);
        let shifted = gauss_run(&s, &mut GivesBack(100.0), 6, 4, &last);
        assert_eq!(plain.result, shifted.result);
    }

    #[test]
    fn resume_from_equals_a_full_run_and_runs_are_repeatable() {
        let s = sampler(0.0, 9);
        let base = ProjectionSchedule::paper_default();
        let full = gauss_run(&s, &mut Clamp::default(), 8, 5, &base);
        assert_eq!(full, gauss_run(&s, &mut Clamp::default(), 8, 5, &base));
        for k in [0, 20, 45, 49] {
            let toggled = base.toggled(50, k);
            let mut calls = 0;
            let resumed = s
                .resume_from(
                    &full,
                    k,
                    &mut GaussDenoiser,
                    &mut Clamp::default(),
                    Condition::NONE,
                    &toggled,
                    &mut |_| {
                        calls += 1;
                        true
                    },
                )
                .expect("resumes");
            let fresh = gauss_run(&s, &mut Clamp::default(), 8, 5, &toggled);
            assert_eq!(resumed, fresh, "resume from {k}");
            assert_eq!(calls, 50 - k, "only steps from {k} on are recomputed");
        }
        // From the end: a kinematic run resumed at step 50 with post-processing is post-processing.
        let none = gauss_run(&s, &mut Clamp::default(), 8, 5, &ProjectionSchedule::None);
        let post = ProjectionSchedule::Post(2);
        let resumed = s
            .resume_from(
                &none,
                50,
                &mut GaussDenoiser,
                &mut Clamp::default(),
                Condition::NONE,
                &post,
                &mut |_| go(),
            )
            .expect("resumes");
        let fresh = gauss_run(&s, &mut Clamp::default(), 8, 5, &post);
        assert_eq!(resumed, fresh, "post-processing resumed from the end");
    }

    #[test]
    fn cancel_and_bad_denoisers_are_errors() {
        let s = sampler(0.0, 1);
        let r = s.run(
            &mut GaussDenoiser,
            &mut Clamp::default(),
            Condition::NONE,
            2,
            2,
            &ProjectionSchedule::None,
            &mut |p| p.done < 10,
        );
        assert!(matches!(r, Err(SampleError::Cancelled)));
        let r = s.run(
            &mut FnDenoiser(|x: &Sample, _| x.map(|_| f32::NAN)),
            &mut Clamp::default(),
            Condition::NONE,
            2,
            2,
            &ProjectionSchedule::None,
            &mut |_| go(),
        );
        assert!(
            matches!(r, Err(SampleError::NotFinite { step: 0, .. })),
            "{r:?}"
        );
        assert!(Sampler::new(NoiseSchedule::cosine(1000).expect("s"), 50, 1.5, 1.0, 0).is_err());
    }
}

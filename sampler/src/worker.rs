//! Sampling on a worker thread, with progress and cancel, so that a window stays responsive.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::thread::JoinHandle;

use crate::projection_schedule::ProjectionSchedule;
use crate::sampler::{Denoiser, History, Projection, SampleError, Sampler};

/// What a background run needs, besides the denoiser and the projection.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// Settings.
    pub sampler: Sampler,
    /// Content and style.
    pub cond: crate::sampler::Condition,
    /// Frames.
    pub frames: usize,
    /// Numbers per frame.
    pub dim: usize,
    /// Projection schedule.
    pub schedule: ProjectionSchedule,
    /// Resume from this history at this step instead of starting afresh.
    pub resume: Option<(History, usize)>,
}

/// What a finished run hands back: the result, the denoiser and the projection.
pub type Outcome<D, P> = (Result<History, SampleError>, D, P);

/// A run in progress.
#[derive(Debug)]
pub struct Job<D, P> {
    done: Arc<AtomicUsize>,
    total: Arc<AtomicUsize>,
    cancel: Arc<AtomicBool>,
    handle: Option<JoinHandle<Outcome<D, P>>>,
}

/// Starts `request` on a new thread; the denoiser and the projection come back with the result.
pub fn spawn<D, P>(request: Request, mut denoiser: D, mut projection: P) -> Job<D, P>
where
    D: Denoiser + Send + 'static,
    P: Projection + Send + 'static,
{
    let done = Arc::new(AtomicUsize::new(0));
    let total = Arc::new(AtomicUsize::new(
        request.sampler.timesteps.len() + request.schedule.post(),
    ));
    let cancel = Arc::new(AtomicBool::new(false));
    let (d, t, c) = (done.clone(), total.clone(), cancel.clone());
    let handle = std::thread::spawn(move || {
        let mut progress = |p: crate::sampler::Progress| {
            d.store(p.done, Ordering::Relaxed);
            t.store(p.total, Ordering::Relaxed);
            !c.load(Ordering::Relaxed)
        };
        let r = match &request.resume {
            Some((history, k)) => request.sampler.resume_from(
                history,
                *k,
                &mut denoiser,
                &mut projection,
                request.cond,
                &request.schedule,
                &mut progress,
            ),
            None => request.sampler.run(
                &mut denoiser,
                &mut projection,
                request.cond,
                request.frames,
                request.dim,
                &request.schedule,
                &mut progress,
            ),
        };
        (r, denoiser, projection)
    });
    Job {
        done,
        total,
        cancel,
        handle: Some(handle),
    }
}

impl<D, P> Job<D, P> {
    /// Steps done and all steps.
    pub fn progress(&self) -> (usize, usize) {
        (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }

    /// Asks the run to stop after the current step.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Whether the run has finished (then [`Job::join`] does not block).
    pub fn is_finished(&self) -> bool {
        self.handle.as_ref().is_none_or(JoinHandle::is_finished)
    }

    /// Waits for the result; `None` if the worker panicked or was already joined.
    pub fn join(mut self) -> Option<Outcome<D, P>> {
        self.handle.take()?.join().ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::Sample;
    use crate::schedule::NoiseSchedule;

    /// The Gaussian denoiser of the sampler's tests, made slow enough to watch.
    struct Slow;
    impl Denoiser for Slow {
        fn denoise(
            &mut self,
            x: &Sample,
            t: usize,
            sigma: f64,
            c: crate::sampler::Condition,
            w: f32,
        ) -> Result<Sample, SampleError> {
            std::thread::sleep(std::time::Duration::from_millis(2));
            crate::sampler::tests::GaussDenoiser.denoise(x, t, sigma, c, w)
        }
    }
    struct Same;
    impl Projection for Same {
        fn project(&mut self, x: &Sample) -> Result<Sample, SampleError> {
            Ok(x.clone())
        }
    }

    fn request() -> Request {
        let sampler = Sampler::new(
            NoiseSchedule::cosine(1000).expect("schedule"),
            50,
            0.0,
            1.0,
            1,
        )
        .expect("sampler");
        Request {
            sampler,
            cond: crate::sampler::Condition::NONE,
            frames: 4,
            dim: 3,
            schedule: ProjectionSchedule::paper_default(),
            resume: None,
        }
    }

    #[test]
    fn a_background_run_reports_progress_and_gives_the_same_result() {
        let req = request();
        let direct = req
            .sampler
            .run(
                &mut Slow,
                &mut Same,
                crate::sampler::Condition::NONE,
                4,
                3,
                &req.schedule,
                &mut |_| true,
            )
            .expect("runs");
        let job = spawn(req, Slow, Same);
        while !job.is_finished() {
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        assert_eq!(job.progress(), (50, 50));
        let (result, _, _) = job.join().expect("joins");
        assert_eq!(result.expect("ok"), direct);
    }

    #[test]
    fn a_background_run_can_be_cancelled() {
        let job = spawn(request(), Slow, Same);
        job.cancel();
        let (result, _, _) = job.join().expect("joins");
        assert!(matches!(result, Err(SampleError::Cancelled)));
    }
}

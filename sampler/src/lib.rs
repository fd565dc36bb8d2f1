//! The diffusion side of physdiff. It knows nothing about skeletons: motions are plain arrays of
//! feature vectors.
//!
//! Where things live:
//! - [`sampler`]: the paper's Algorithms 1 and 2 in their variance-exploding form ([`Sampler`]),
//!   the per-step [`History`] with `resume_from`, and the [`Denoiser`] and [`Projection`] traits;
//! - [`schedule`]: the noise schedule and its respacing; [`projection_schedule`]: where the
//!   projection runs (`end4space1`, `uniformN`, `postN`, ...);
//! - [`onnx`]: the trained denoiser in ONNX Runtime; [`evaluator`]: the trained evaluator
//!   (classifier and embeddings for FID);
//! - [`worker`]: sampling on a thread of its own, with progress and cancel; [`rng`]: the seeded
//!   random streams (one per step, so that a resumed run equals a full one).

pub mod evaluator;
mod interface;
pub mod onnx;
pub mod projection_schedule;
pub mod rng;
pub mod sampler;
pub mod schedule;
pub mod worker;

pub use projection_schedule::ProjectionSchedule;
pub use sampler::{
    Condition, Denoiser, History, Progress, Projection, Sample, SampleError, Sampler, StepRecord,
    guides,
};
pub use schedule::{NoiseSchedule, ScheduleError};

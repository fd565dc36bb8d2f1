//! The diffusion side of physdiff: the noise schedule, the paper's Algorithms 1 and 2 (in their
//! variance-exploding form), the projection schedule, the per-step history with `resume_from`, and
//! the `Denoiser` and `Projection` traits, the ONNX denoiser ([`onnx`]) and evaluator
//! ([`evaluator`]), and sampling on a worker thread with progress and cancel ([`worker`]).
//!
//! It knows nothing about skeletons: motions are plain arrays of feature vectors.

pub mod evaluator;
pub mod onnx;
pub mod projection_schedule;
pub mod rng;
pub mod sampler;
pub mod schedule;
pub mod worker;

pub use projection_schedule::ProjectionSchedule;
pub use sampler::{
    Denoiser, History, Progress, Projection, Sample, SampleError, Sampler, StepRecord,
};
pub use schedule::{NoiseSchedule, ScheduleError};

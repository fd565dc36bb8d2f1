//! The diffusion side of physdiff: noise schedules now; the sampler of the paper's Algorithms 1
//! and 2, the projection schedule and the ONNX denoiser come with the sampler issue.
//!
//! It knows nothing about skeletons: motions are plain arrays of feature vectors.

pub mod schedule;

pub use schedule::{NoiseSchedule, ScheduleError};

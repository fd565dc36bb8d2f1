//! physdiff: physics-guided motion diffusion (PhysDiff, Yuan et al., ICCV 2023) on a CPU.
//!
//! This root crate wires the two halves together: [`sampler`] (diffusion, which knows nothing of
//! skeletons) and [`sim`] (the humanoid, its motions and files, the physics projection and the
//! metrics, which knows nothing of diffusion). The command line, the viewer, the evaluation, the
//! benchmarks and the end-to-end tests share it.
//!
//! Where things live:
//! - [`session`]: one settings value ([`session::SessionSettings`]) and the sampler with its
//!   projection built from it ([`session::Session`]);
//! - [`pipeline`]: the sampler's `Projection` trait implemented by the simulator
//!   ([`pipeline::SimProjection`]) on the denoiser's normalised features;
//! - [`model`]: the trained denoiser's and evaluator's metadata, and loading the denoiser;
//! - [`assets`]: finding `assets/` and loading the humanoid and the clip catalogue;
//! - [`lecture`]: curated samples that show the paper's point, for the viewer's menu;
//! - [`evaluation`]: the paper's experiments (Tables 2 and 4, Figures 5 and 6) with a resumable
//!   cache, and [`stats`]: FID and diversity.

pub mod assets;
pub mod evaluation;
pub mod guide;
pub mod lecture;
pub mod model;
pub mod pipeline;
pub mod session;
pub mod stats;

pub use sampler;
pub use sim;

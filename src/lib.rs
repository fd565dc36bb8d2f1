//! physdiff: physics-guided motion diffusion (PhysDiff, Yuan et al., ICCV 2023) on a CPU.
//!
//! This root crate wires the two halves together: [`sampler`] (diffusion, which knows nothing of
//! skeletons) and [`sim`] (the humanoid, motions, kinematics and, later, physics, which knows
//! nothing of diffusion). The command line, the viewer and the end-to-end tests share it.

pub mod assets;
pub mod evaluation;
pub mod model;
pub mod pipeline;
pub mod stats;

pub use sampler;
pub use sim;

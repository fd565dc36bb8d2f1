//! The simulator side of physdiff: the humanoid (skeleton, shapes, masses), motions and their
//! files, forward kinematics, the feature codec and the training data set. Later: the rapier
//! character, the imitation policy, the projection and the physics metrics.
//!
//! It knows nothing about diffusion.

pub mod asset;
pub mod codec;
pub mod dataset;
pub mod deepmimic;
pub mod error;
pub mod export;
pub mod files;
pub mod fk;
pub mod glb;
pub mod humanoid;
pub mod mesh;
pub mod metrics;
pub mod motion;
pub mod physics;
pub mod planting;
pub mod projection;
pub mod urdf;

pub use error::{Result, SimError};
pub use humanoid::{Humanoid, Iso3};
pub use motion::{JointValue, Motion, Pose};

//! The simulator side of physdiff. It knows nothing about diffusion.
//!
//! Where things live:
//! - the character and its motions as data: [`humanoid`] (skeleton, shapes, masses), [`fk`]
//!   (forward kinematics, lowest points), [`mesh`] (triangle meshes of the shapes), [`motion`]
//!   (poses and motions), [`codec`] (motion <-> the denoiser's feature vectors), [`contact`] (which
//!   foot stands, per frame);
//! - [`formats`]: every file format (the JSON motion file, DeepMimic `.txt`, BVH, glTF export, the
//!   humanoid asset, URDF) and [`formats::read_motion`] / [`formats::write_motion`] by extension;
//! - [`physics`]: the projection `P_pi` (the rapier character, the imitation policy, foot
//!   planting, [`physics::project`]) and the physics metrics;
//! - [`retarget`]: BVH of any skeleton onto the humanoid (skeleton maps, units, up axis);
//! - [`dataset`]: the bundled clip catalogue and the training data set that `training/` reads.

pub mod carry;
pub mod codec;
pub mod contact;
pub mod dataset;
pub mod error;
pub mod fk;
mod foot_contacts;
pub mod formats;
pub mod humanoid;
pub(crate) mod legs;
pub mod mannequin;
pub mod mesh;
pub mod motion;
pub mod physics;
pub mod retarget;

pub use error::{Result, SimError};
pub use humanoid::{Humanoid, Iso3};
pub use motion::{JointValue, Motion, Pose};

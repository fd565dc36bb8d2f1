//! The physics projection `P_pi` of PhysDiff (Sec. 3.2) and the physics metrics (Sec. 4).
//!
//! - [`character`]: the simulated humanoid in rapier3d (a multibody from the [`crate::Humanoid`]
//!   asset, implicit PD joints, the residual on the root, joint torques, the ground's forces);
//! - [`stance`]: the stance legs carry the root tracker's wrench through the ground;
//! - [`policy`]: the imitation policy `pi` ([`Policy`]) and the tracking controller
//!   ([`TrackingPolicy`]);
//! - [`planting`]: the tracking controller's foot planting (two-bone leg IK on stance feet);
//! - [`projection`]: [`project`], the policy driving the character to imitate a motion, with its
//!   residual budget, resets and parallel segments, and what it did ([`ProjectionReport`]);
//! - [`metrics`]: penetrate, float, skate and phys-err ([`physics_metrics`]), from kinematics alone;
//! - [`glide`]: how far the standing foot slides while the body walks ([`glide()`]).

pub mod character;
pub mod glide;
pub(crate) mod gravity;
pub mod metrics;
pub mod planting;
pub mod policy;
pub mod projection;
pub mod stance;
#[cfg(test)]
pub(crate) mod test_support;

pub use character::{GroundForce, MAX_SUBSTEPS, SimCharacter, SimSettings};
pub use glide::{Glide, glide};
pub use gravity::GRAVITY;
pub use metrics::{PhysicsMetrics, physics_metrics};
pub use policy::{Action, Observation, Policy, TrackingPolicy};
pub use projection::{FrameForces, ProjectionConfig, ProjectionReport, project};

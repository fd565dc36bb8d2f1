//! The simulated humanoid in rapier3d: a multibody built from the [`Humanoid`] asset.
//!
//! - One dynamic rigid body per joint; the root is a free-floating multibody base, every other
//!   joint a multibody joint (spherical, revolute with its limits, or fixed) with contacts between
//!   jointed neighbours disabled. Self-collision between other bodies is off as well: the humanoid
//!   collides with the ground only (with self-collision between non-neighbour links, DeepMimic's punch
//!   clip fell in an early tracking experiment).
//! - Masses, centres of mass and inertia from the asset ([`crate::humanoid::Body::inertia_about_com`]);
//!   colliders are massless. The pelvis body's origin sits at its centre of mass, because rapier
//!   integrates the free root's linear velocity at the body origin.
//! - The ground: the half-space `y <= 0`, friction 0.9, no restitution; gravity 9.81 m/s^2 down.
//! - Joints are driven by implicit PD springs (rapier puts `dt^2 k` on the mass-matrix diagonal, so
//!   they are stable at any gain): per axis the spring's rest position is re-linearised every
//!   physics step to `rest = q + e + (k_d / k_p) qdot_ref`, where `e` is the error to the target
//!   (`log(q_target q^-1)` for spherical joints, in the parent frame where rapier's generalised
//!   velocities live; `theta_target - theta` for revolute ones) and the last term is velocity
//!   feed-forward folded into the spring, since the implicit damper pulls toward zero velocity.
//! - The root gets a bounded residual wrench from [`SimCharacter::apply_residual`], an explicit
//!   force recomputed every physics step (see [`crate::physics::projection`] for the budget), and
//!   the legs joint torques from [`SimCharacter::add_joint_torque`] ([`crate::physics::stance`]).
//!   What the ground did is read back from rapier's contacts ([`SimCharacter::ground_forces`]).

mod build;
mod drive;
mod ground;
mod hold;
mod root;
mod settings;
mod state;
mod velocity;

use glam::Vec3;
use rapier3d::prelude::*;

use crate::humanoid::{Humanoid, Iso3};

pub use ground::GroundForce;
pub use root::{RootGains, RootLimits, RootTarget};
pub use settings::{MAX_SUBSTEPS, PdGains, SimSettings};
pub use velocity::{PoseVelocity, finite_difference_velocity};
pub(crate) use velocity::{clip_norm, rotation_error};

/// The rapier world holding one humanoid and the ground.
pub struct SimCharacter {
    world: PhysicsWorld,
    humanoid: Humanoid,
    settings: SimSettings,
    /// Rigid body of each joint (a fixed joint shares its parent's).
    bodies: Vec<RigidBodyHandle>,
    /// Per joint, its frame in its rigid body's frame (`rigidbody_from_joint`).
    frames: Vec<Iso3>,
    /// Multibody link id of each joint.
    links: Vec<usize>,
    /// Per animated joint (slot), its joint index.
    slots: Vec<usize>,
    /// Gains per animated joint.
    gains: Vec<PdGains>,
    /// The pelvis body's origin in its joint frame (its centre of mass).
    root_com: Vec3,
    /// The ground's collider.
    ground: ColliderHandle,
    /// The joint torques on the pelvis body this step ([`SimCharacter::add_joint_torque`]).
    legs_on_root: Vec3,
    /// Each humanoid collider and the joint whose body it belongs to.
    collider_joint: Vec<(ColliderHandle, usize)>,
}

impl std::fmt::Debug for SimCharacter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimCharacter")
            .field("joints", &self.bodies.len())
            .field("settings", &self.settings)
            .finish()
    }
}

impl SimCharacter {
    /// The settings it was built with.
    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    /// The humanoid it simulates.
    pub fn humanoid(&self) -> &Humanoid {
        &self.humanoid
    }

    /// The PD gains per animated joint.
    pub fn gains(&self) -> &[PdGains] {
        &self.gains
    }

    fn multibody_mut(&mut self) -> Option<&mut Multibody> {
        let link = self
            .world
            .multibody_joints
            .rigid_body_link(self.bodies[0])?;
        let index = link.multibody;
        self.world.multibody_joints.get_multibody_mut(index)
    }

    fn multibody(&self) -> Option<&Multibody> {
        let link = self
            .world
            .multibody_joints
            .rigid_body_link(self.bodies[0])?;
        self.world.multibody_joints.get_multibody(link.multibody)
    }

    /// Total mass (kg).
    pub fn mass(&self) -> f32 {
        self.humanoid.total_mass()
    }

    /// One physics step of `dt` seconds.
    pub fn step(&mut self, dt: f32) {
        self.world.integration_parameters.dt = dt;
        self.world.step();
    }

    /// True when some body's state is not finite or absurdly fast (the simulation blew up).
    pub(crate) fn blown_up(&self) -> bool {
        self.bodies.iter().any(|b| {
            self.world.bodies.get(*b).is_none_or(|rb| {
                let p = rb.position().translation;
                !p.is_finite()
                    || !rb.linvel().is_finite()
                    || rb.linvel().length() > 100.0
                    || rb.angvel().length() > 500.0
            })
        })
    }
}

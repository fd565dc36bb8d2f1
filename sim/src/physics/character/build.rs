//! The rapier world built from the humanoid: the ground, a rigid body per joint (fixed joints
//! merged), colliders, multibody joints, gains.

use glam::{Quat, Vec3};
use rapier3d::geometry::{BroadPhaseBvh, BvhOptimizationStrategy};
use rapier3d::prelude::*;

use crate::error::{Result, SimError};
use crate::humanoid::{Geometry, Humanoid, Iso3, JointKind};

use super::SimCharacter;
use super::settings::{PdGains, SimSettings, default_gains};

pub(super) fn pose_of(t: Iso3) -> rapier3d::math::Pose {
    rapier3d::math::Pose::from_parts(t.translation, t.rotation)
}

fn mass_properties(com: Vec3, mass: f32, inertia: glam::Mat3) -> MassProperties {
    use rapier3d::na;
    let m = na::Matrix3::from_fn(|r, c| inertia.col(c)[r]);
    let eig = m.symmetric_eigen();
    let mut rot = eig.eigenvectors;
    if rot.determinant() < 0.0 {
        rot.column_mut(2).neg_mut();
    }
    let cols = [0, 1, 2].map(|c| Vec3::new(rot[(0, c)], rot[(1, c)], rot[(2, c)]));
    let frame = Quat::from_mat3(&glam::Mat3::from_cols(cols[0], cols[1], cols[2])).normalize();
    let principal = Vec3::new(eig.eigenvalues[0], eig.eigenvalues[1], eig.eigenvalues[2])
        .max(Vec3::splat(1e-6));
    MassProperties::with_principal_inertia_frame(com, mass, principal, frame)
}

/// The humanoid's colliders: group 1, colliding with group 2 (the ground) only.
fn body_group() -> InteractionGroups {
    InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And)
}

impl SimCharacter {
    /// Builds the world for humanoid `h` (see the module docs).
    pub fn new(h: &Humanoid, settings: SimSettings) -> Result<Self> {
        settings.validate()?;
        let (mut world, ground) = world_with_ground(&settings);
        let root_com = h.joints()[0].body.com;
        let (owner, frames) = merged_bodies(h, root_com);
        let handles = rigid_bodies(&mut world, h, &owner, &frames);
        let (bodies, collider_joint) =
            colliders(&mut world, h, &settings, &owner, &frames, &handles)?;
        multibody_joints(&mut world, h, &owner, &frames, &bodies)?;
        let links = links(&world, &bodies)?;
        let slots = h.motion_joints().to_vec();
        let gains = slots
            .iter()
            .map(|&j| {
                let g = default_gains(h, j);
                PdGains {
                    kp: g.kp * settings.gain_scale,
                    kd: g.kd * settings.gain_scale,
                }
            })
            .collect();
        let mut sim = Self {
            world,
            humanoid: h.clone(),
            settings,
            bodies,
            frames,
            links,
            slots,
            gains,
            root_com,
            ground,
            legs_on_root: Vec3::ZERO,
            collider_joint,
        };
        // No damping on the free root (rapier adds 0.1 on every angular DOF by default).
        let implicit_coriolis = sim.settings.implicit_coriolis;
        if let Some(mb) = sim.multibody_mut() {
            for d in 0..6 {
                mb.damping_mut()[d] = 0.0;
            }
            mb.set_implicit_coriolis(implicit_coriolis);
        }
        Ok(sim)
    }
}

/// An empty world (gravity, solver iterations, contacts that may sink 0.5 mm) with the ground's
/// half-space `y <= 0`, and the ground's collider. No continuous collision detection: the only
/// thing a body can hit is the half-space, and a body below it is in contact whatever its speed,
/// so nothing tunnels. The broad phase's tree is not re-optimised: it holds a dozen colliders
/// that never change, so its shape costs nothing (docs/decisions.md, "The simulator's
/// bookkeeping cut").
fn world_with_ground(settings: &SimSettings) -> (PhysicsWorld, ColliderHandle) {
    let mut world = PhysicsWorld::new();
    world.gravity = Vec3::new(0.0, -crate::physics::gravity::GRAVITY, 0.0);
    world.integration_parameters.num_solver_iterations = settings.solver_iterations;
    // rapier lets contacts sink by 5 mm by default; the metrics' tolerance band is 5 mm.
    world.integration_parameters.normalized_allowed_linear_error = 0.0005;
    world.integration_parameters.max_ccd_substeps = 0;
    world.broad_phase = BroadPhaseBvh::with_optimization_strategy(BvhOptimizationStrategy::None);
    let ground_group =
        InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);
    let ground_body = world.bodies.insert(RigidBodyBuilder::fixed());
    let ground = world.colliders.insert_with_parent(
        ColliderBuilder::halfspace(rapier3d::na::Unit::new_unchecked(Vector::Y))
            .friction(settings.friction)
            .restitution(0.0)
            .collision_groups(ground_group),
        ground_body,
        &mut world.bodies,
    );
    (world, ground)
}

/// Per joint, the joint whose rigid body carries it and its frame in that body
/// (`rigidbody_from_joint`): fixed joints (DeepMimic's wrists) are merged into their parent's
/// rigid body, since they add links without degrees of freedom and the mass matrix costs per
/// link; the pelvis body's origin is its centre of mass `root_com`.
fn merged_bodies(h: &Humanoid, root_com: Vec3) -> (Vec<usize>, Vec<Iso3>) {
    let n = h.joints().len();
    let mut owner = vec![0usize; n];
    let mut frames = vec![Iso3::IDENTITY; n];
    for (i, j) in h.joints().iter().enumerate() {
        match (i, j.kind, j.parent) {
            (0, _, _) => frames[0] = Iso3::new(Quat::IDENTITY, -root_com),
            (_, JointKind::Fixed, Some(p)) => {
                owner[i] = owner[p];
                frames[i] = frames[p] * Iso3::new(Quat::IDENTITY, j.offset);
            }
            _ => owner[i] = i,
        }
    }
    (owner, frames)
}

/// One dynamic rigid body per owning joint, with the mass properties of every joint it carries.
fn rigid_bodies(
    world: &mut PhysicsWorld,
    h: &Humanoid,
    owner: &[usize],
    frames: &[Iso3],
) -> Vec<Option<RigidBodyHandle>> {
    let n = h.joints().len();
    let mut handles: Vec<Option<RigidBodyHandle>> = vec![None; n];
    for i in 0..n {
        if owner[i] != i {
            continue;
        }
        let mut mprops = MassProperties::default();
        for (k, jk) in h
            .joints()
            .iter()
            .enumerate()
            .filter(|(k, _)| owner[*k] == i)
        {
            mprops += mass_properties(jk.body.com, jk.body.mass, jk.body.inertia_about_com())
                .transform_by(&pose_of(frames[k]));
        }
        let rb = RigidBodyBuilder::dynamic()
            .additional_mass_properties(mprops)
            .can_sleep(false)
            .linear_damping(0.0)
            .angular_damping(0.0);
        handles[i] = Some(world.bodies.insert(rb));
    }
    handles
}

/// Each humanoid collider with the joint whose body it belongs to.
type ColliderJoints = Vec<(ColliderHandle, usize)>;

/// Each joint's shapes as massless colliders on its rigid body: per joint its body's handle, and
/// each collider with its joint.
fn colliders(
    world: &mut PhysicsWorld,
    h: &Humanoid,
    settings: &SimSettings,
    owner: &[usize],
    frames: &[Iso3],
    handles: &[Option<RigidBodyHandle>],
) -> Result<(Vec<RigidBodyHandle>, ColliderJoints)> {
    let mut bodies = Vec::with_capacity(h.joints().len());
    let mut collider_joint = Vec::new();
    for (i, j) in h.joints().iter().enumerate() {
        let handle = handles[owner[i]].ok_or_else(|| SimError::Invalid("body ownership".into()))?;
        for s in &j.body.shapes {
            let shape = match s.geometry {
                Geometry::Sphere { radius } => ColliderBuilder::ball(radius),
                Geometry::Capsule {
                    radius,
                    half_height,
                } => ColliderBuilder::capsule_y(half_height, radius),
                Geometry::Cuboid { half_extents } => {
                    ColliderBuilder::cuboid(half_extents.x, half_extents.y, half_extents.z)
                }
            };
            let local = frames[i] * s.body_from_shape;
            let c = world.colliders.insert_with_parent(
                shape
                    .position(pose_of(local))
                    .density(0.0)
                    .friction(settings.friction)
                    .restitution(0.0)
                    .collision_groups(body_group()),
                handle,
                &mut world.bodies,
            );
            collider_joint.push((c, i));
        }
        bodies.push(handle);
    }
    Ok((bodies, collider_joint))
}

/// A multibody joint from each owning joint's parent body: spherical, or revolute with its
/// limits; contacts between the two bodies off.
fn multibody_joints(
    world: &mut PhysicsWorld,
    h: &Humanoid,
    owner: &[usize],
    frames: &[Iso3],
    bodies: &[RigidBodyHandle],
) -> Result<()> {
    for (i, j) in h.joints().iter().enumerate().skip(1) {
        if owner[i] != i {
            continue;
        }
        let p = j
            .parent
            .ok_or_else(|| SimError::Invalid(format!("joint {} has no parent", j.name)))?;
        let anchor = frames[p].transform_point(j.offset);
        let joint: GenericJoint = match j.kind {
            JointKind::Spherical => SphericalJointBuilder::new()
                .local_anchor1(anchor)
                .local_anchor2(Vec3::ZERO)
                .contacts_enabled(false)
                .into(),
            JointKind::Revolute { axis, lower, upper } => {
                let mut b = RevoluteJointBuilder::new(axis)
                    .local_anchor1(anchor)
                    .local_anchor2(Vec3::ZERO)
                    .contacts_enabled(false);
                if lower.is_finite() && upper.is_finite() {
                    b = b.limits([lower, upper]);
                }
                b.into()
            }
            JointKind::Fixed | JointKind::Free => {
                return Err(SimError::Invalid(format!(
                    "joint {}: unexpected kind",
                    j.name
                )));
            }
        };
        world
            .multibody_joints
            .insert(bodies[p], bodies[i], joint, true)
            .ok_or_else(|| SimError::Invalid(format!("rapier refused joint {}", j.name)))?;
    }
    Ok(())
}

/// The multibody link id of each joint's body.
fn links(world: &PhysicsWorld, bodies: &[RigidBodyHandle]) -> Result<Vec<usize>> {
    bodies
        .iter()
        .map(|b| {
            world
                .multibody_joints
                .rigid_body_link(*b)
                .map(|link| link.id)
                .ok_or_else(|| SimError::Invalid("body not in the multibody".into()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use crate::physics::character::{PoseVelocity, SimCharacter, SimSettings};
    use crate::physics::test_support::{humanoid, walk};

    /// Without continuous collision detection nothing tunnels through the ground: a body thrown
    /// down at 30 m/s (17 cm a physics step, more than any limb is thick) from 5 cm above it
    /// ends on it, every body's origin above the ground.
    #[test]
    fn a_body_thrown_at_the_ground_stays_on_it() {
        let h = humanoid();
        let mut pose = crate::physics::projection::grounded(&h, &walk(&h).frames[0]);
        pose.root_pos.y += 0.05;
        let mut vel = PoseVelocity::zero(pose.joints.len());
        vel.root_linear = Vec3::new(0.0, -30.0, 0.0);
        let mut sim = SimCharacter::new(&h, SimSettings::default()).expect("sim");
        sim.set_state(&pose, &vel).expect("state");
        for _ in 0..30 {
            sim.step(1.0 / 180.0);
        }
        let lowest = sim
            .world_from_body()
            .iter()
            .map(|b| b.translation.y)
            .fold(f32::INFINITY, f32::min);
        assert!(
            lowest.is_finite() && lowest > -0.02,
            "lowest body at {lowest} m"
        );
    }
}

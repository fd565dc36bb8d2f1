//! The character's state: set from a pose and its velocities, read back as a pose.

use glam::{Quat, Vec3};

use crate::error::{Result, SimError};
use crate::humanoid::{Iso3, JointKind};
use crate::motion::{JointValue, Pose};

use super::SimCharacter;
use super::build::pose_of;
use super::velocity::PoseVelocity;
use super::velocity::rotation_error;

impl SimCharacter {
    /// Puts the character exactly in `pose` with velocities `vel` (the reference's, for a start or a
    /// reset): the root body is placed, joint coordinates are displaced to the pose, forward
    /// kinematics updates the links and bodies, then the generalised velocities are set.
    pub fn set_state(&mut self, pose: &Pose, vel: &PoseVelocity) -> Result<()> {
        let root_com = self.root_com;
        let root_world =
            Iso3::new(pose.root_rot, pose.root_pos) * Iso3::new(Quat::IDENTITY, root_com);
        let root = self.bodies[0];
        if let Some(rb) = self.world.bodies.get_mut(root) {
            rb.set_position(pose_of(root_world), true);
        }
        let links = self.links.clone();
        let slots = self.slots.clone();
        let kinds: Vec<JointKind> = self.humanoid.joints().iter().map(|j| j.kind).collect();
        let world = &mut self.world;
        let link = world
            .multibody_joints
            .rigid_body_link(root)
            .ok_or_else(|| SimError::Invalid("no multibody".into()))?;
        let index = link.multibody;
        let mb = world
            .multibody_joints
            .get_multibody_mut(index)
            .ok_or_else(|| SimError::Invalid("no multibody".into()))?;
        mb.forward_kinematics(&world.bodies, true);
        let ndofs = mb.ndofs();
        let mut disp = vec![0.0f32; ndofs];
        for (k, &ji) in slots.iter().enumerate() {
            let l = mb
                .link(links[ji])
                .ok_or_else(|| SimError::Invalid("missing link".into()))?;
            let at = l.assembly_id();
            match (pose.joints[k], kinds[ji]) {
                (JointValue::Rot(q), _) => {
                    let e = rotation_error(q, l.joint.joint_rot());
                    disp[at..at + 3].copy_from_slice(&e.to_array());
                }
                (JointValue::Angle(a), JointKind::Revolute { .. }) => {
                    disp[at] = a - l.joint.coords()[3]
                }
                _ => {}
            }
        }
        mb.apply_displacements(&disp);
        mb.forward_kinematics(&world.bodies, false);
        mb.update_rigid_bodies(&mut world.bodies, false);
        // Velocities: the root's at its body origin (the centre of mass), then every joint's.
        let com_world = pose.root_rot * root_com;
        let mut v = vec![0.0f32; ndofs];
        let lin = vel.root_linear + vel.root_angular.cross(com_world);
        v[0..3].copy_from_slice(&lin.to_array());
        v[3..6].copy_from_slice(&vel.root_angular.to_array());
        for (k, &ji) in slots.iter().enumerate() {
            let l = mb
                .link(links[ji])
                .ok_or_else(|| SimError::Invalid("missing link".into()))?;
            let at = l.assembly_id();
            match kinds[ji] {
                JointKind::Spherical => v[at..at + 3].copy_from_slice(&vel.joints[k].to_array()),
                JointKind::Revolute { .. } => v[at] = vel.joints[k].x,
                _ => {}
            }
        }
        mb.generalized_velocity_mut().copy_from_slice(&v);
        for b in &self.bodies {
            if let Some(rb) = world.bodies.get_mut(*b) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        Ok(())
    }

    /// The simulated pose, read back from rapier: root from the pelvis body, spherical joints as
    /// `q_parent^-1 q_child` of the body rotations, revolute joints from their coordinate.
    pub fn pose(&self) -> Pose {
        let rot = |i: usize| {
            self.world
                .bodies
                .get(self.bodies[i])
                .map_or(Quat::IDENTITY, |b| b.position().rotation)
        };
        let root = self
            .world
            .bodies
            .get(self.bodies[0])
            .map_or(rapier3d::math::Pose::IDENTITY, |b| *b.position());
        let root_pos = root.translation - root.rotation * self.root_com;
        let mb = self.multibody();
        let joints = self
            .slots
            .iter()
            .map(|&ji| match self.humanoid.joints()[ji].kind {
                JointKind::Revolute { .. } => JointValue::Angle(
                    mb.and_then(|m| m.link(self.links[ji]))
                        .map_or(0.0, |l| l.joint.coords()[3]),
                ),
                _ => {
                    let p = self.humanoid.joints()[ji].parent.unwrap_or(0);
                    JointValue::Rot((rot(p).inverse() * rot(ji)).normalize())
                }
            })
            .collect();
        Pose {
            root_pos,
            root_rot: root.rotation.normalize(),
            joints,
        }
    }

    /// Every body's world transform as rapier has it (`world_from_body`, joint frames as in
    /// [`crate::fk::forward_kinematics`]).
    pub fn world_from_body(&self) -> Vec<Iso3> {
        self.bodies
            .iter()
            .zip(&self.frames)
            .map(|(b, frame)| {
                let p = self
                    .world
                    .bodies
                    .get(*b)
                    .map_or(rapier3d::math::Pose::IDENTITY, |rb| *rb.position());
                Iso3::new(p.rotation, p.translation) * *frame
            })
            .collect()
    }

    /// Root (pelvis centre of mass) linear and angular velocity, world frame.
    pub(crate) fn root_velocity(&self) -> (Vec3, Vec3) {
        self.world
            .bodies
            .get(self.bodies[0])
            .map_or((Vec3::ZERO, Vec3::ZERO), |b| (b.linvel(), b.angvel()))
    }

    /// Rotation of the pelvis (world).
    pub(crate) fn pose_root_rot(&self) -> Quat {
        self.world
            .bodies
            .get(self.bodies[0])
            .map_or(Quat::IDENTITY, |b| b.position().rotation)
    }

    /// Root position of the pelvis centre of mass (world).
    pub(crate) fn root_com(&self) -> Vec3 {
        self.world
            .bodies
            .get(self.bodies[0])
            .map_or(Vec3::ZERO, |b| b.position().translation)
    }
}

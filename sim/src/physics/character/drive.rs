//! The joints driven: PD targets, joint torques, forces cleared before a step.

use glam::{Quat, Vec3};

use crate::humanoid::JointKind;
use crate::motion::JointValue;

use super::SimCharacter;
use super::velocity::rotation_error;

impl SimCharacter {
    /// Sets every animated joint's PD target (pose and feed-forward velocity) for the next step.
    pub(crate) fn drive_joints(&mut self, targets: &[JointValue], target_rates: &[Vec3]) {
        let Some(link) = self.world.multibody_joints.rigid_body_link(self.bodies[0]) else {
            return;
        };
        let index = link.multibody;
        let Some(mb) = self.world.multibody_joints.get_multibody_mut(index) else {
            return;
        };
        for (k, &ji) in self.slots.iter().enumerate() {
            let g = self.gains[k];
            let lead = g.kd / g.kp.max(1e-6);
            let Some(l) = mb.link_mut(self.links[ji]) else {
                continue;
            };
            let at = l.assembly_id();
            let coords = l.joint.coords();
            let n = match targets[k] {
                JointValue::Rot(q) => {
                    let e = rotation_error(q, l.joint.joint_rot());
                    for a in 0..3 {
                        l.joint.set_spring(
                            3 + a,
                            g.kp,
                            coords[3 + a] + e[a] + lead * target_rates[k][a],
                        );
                    }
                    3
                }
                JointValue::Angle(x) => {
                    l.joint.set_spring(3, g.kp, x + lead * target_rates[k].x);
                    1
                }
            };
            let damping = mb.damping_mut();
            for d in 0..n {
                damping[at + d] = g.kd;
            }
        }
    }

    /// Clears every user force and torque: call once before the forces of a physics step.
    pub(crate) fn clear_forces(&mut self) {
        for b in &self.bodies {
            if let Some(rb) = self.world.bodies.get_mut(*b) {
                rb.reset_forces(false);
                rb.reset_torques(false);
            }
        }
        self.legs_on_root = Vec3::ZERO;
    }

    /// A joint torque `tau` (world frame) for the next step: `+tau` on the parent's body, `-tau`
    /// on the joint's own (an actuator between the two, adding nothing to the body's momentum).
    /// A revolute joint takes only the component along its axis; the joint carries the rest.
    pub(crate) fn add_joint_torque(&mut self, joint: usize, tau: Vec3) {
        let Some(parent) = self.humanoid.joints().get(joint).and_then(|j| j.parent) else {
            return;
        };
        let (child, parent) = (self.bodies[joint], self.bodies[parent]);
        if child == parent || !tau.is_finite() {
            return;
        }
        let tau = match self.humanoid.joints()[joint].kind {
            JointKind::Revolute { axis, .. } => {
                let rot = self
                    .world
                    .bodies
                    .get(child)
                    .map_or(Quat::IDENTITY, |b| b.position().rotation);
                let a = (rot * self.frames[joint].rotation * axis).normalize_or_zero();
                a * tau.dot(a)
            }
            JointKind::Spherical => tau,
            _ => return,
        };
        if let Some(rb) = self.world.bodies.get_mut(parent) {
            rb.add_torque(tau, true);
        }
        if parent == self.bodies[0] {
            self.legs_on_root += tau;
        }
        if let Some(rb) = self.world.bodies.get_mut(child) {
            rb.add_torque(-tau, true);
        }
    }
}

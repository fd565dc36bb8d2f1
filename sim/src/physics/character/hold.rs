//! The weight of what is off the ground, held by the joints above it (gravity compensation).

use glam::Vec3;

use super::SimCharacter;
use crate::physics::gravity::GRAVITY;

impl SimCharacter {
    /// Every joint `j` whose subtree (its body and everything below it) touches nothing gets the
    /// torque that holds that subtree's weight about it: on the subtree `(c_j - p_j) x m_j g_up`,
    /// with `m_j` the subtree's mass, `c_j` its centre of mass, `p_j` the joint (world) and
    /// `g_up = (0, 9.81, 0)` m/s^2, the opposite on the joint's parent
    /// ([`SimCharacter::add_joint_torque`]: internal, the body's momentum unchanged).
    ///
    /// Without it a joint's PD spring holds what hangs below it by sagging below its target;
    /// with it the spring only corrects what gravity does not explain. A subtree on the ground
    /// is carried by the ground ([`crate::physics::stance`]), and in flight nothing needs
    /// holding (the body falls as a whole): call it while some body touches the ground.
    /// `touching`: the joints whose bodies touched the ground in the last physics step.
    pub(crate) fn hold_weight_off_ground(&mut self, touching: &[usize]) {
        let torques = self.holding_torques(touching);
        for (j, tau) in torques {
            self.add_joint_torque(j, -tau);
        }
    }

    /// Each joint's torque on its subtree of [`SimCharacter::hold_weight_off_ground`] (world),
    /// for the subtrees that touch nothing.
    fn holding_torques(&self, touching: &[usize]) -> Vec<(usize, Vec3)> {
        let joints = self.humanoid.joints();
        let world_from_body = self.world_from_body();
        let n = joints.len();
        let mut mass = vec![0.0f32; n];
        let mut moment = vec![Vec3::ZERO; n];
        let mut touches = vec![false; n];
        // Children come after their parents: one pass backwards sums every subtree.
        for j in (0..n).rev() {
            let body = &joints[j].body;
            mass[j] += body.mass;
            moment[j] += body.mass * world_from_body[j].transform_point(body.com);
            touches[j] |= touching.contains(&j);
            if let Some(p) = joints[j].parent {
                let (m, c) = (mass[j], moment[j]);
                mass[p] += m;
                moment[p] += c;
                touches[p] |= touches[j];
            }
        }
        let up = Vec3::new(0.0, GRAVITY, 0.0);
        (1..n)
            .filter(|&j| !touches[j] && mass[j] > 0.0)
            .map(|j| {
                let arm = moment[j] / mass[j] - world_from_body[j].translation;
                (j, arm.cross(mass[j] * up))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use crate::fk::forward_kinematics;
    use crate::legs::legs;
    use crate::motion::{JointValue, Pose};
    use crate::physics::character::{PoseVelocity, SimCharacter, SimSettings};
    use crate::physics::test_support::{humanoid, walk};

    /// The first leg's ankle in the pelvis's frame after standing on the other leg for a sixth
    /// of a second (before the body tips), the first one's knee bent so that its foot is off the
    /// ground, every joint driven to that pose; and the same ankle in the pose.
    fn raised_ankle(hold: bool) -> (Vec3, Vec3) {
        let h = humanoid();
        let leg = legs(&h)[0];
        let mut pose: Pose = walk(&h).frames[0].clone();
        pose.joints[leg.slots[1]] = JointValue::Angle(-1.2);
        let pose = crate::physics::projection::grounded(&h, &pose);
        let mut sim = SimCharacter::new(&h, SimSettings::default()).expect("sim");
        sim.set_state(&pose, &PoseVelocity::zero(pose.joints.len()))
            .expect("state");
        let rates = vec![Vec3::ZERO; pose.joints.len()];
        for _ in 0..30 {
            let touching: Vec<usize> = sim
                .ground_forces(1.0 / 180.0)
                .iter()
                .map(|g| g.joint)
                .collect();
            sim.clear_forces();
            sim.drive_joints(&pose.joints, &rates);
            if hold {
                sim.hold_weight_off_ground(&touching);
            }
            sim.step(1.0 / 180.0);
        }
        let in_pelvis =
            |w: &[crate::humanoid::Iso3]| w[0].inverse().transform_point(w[leg.ankle].translation);
        (
            in_pelvis(&sim.world_from_body()),
            in_pelvis(&forward_kinematics(&h, &pose)),
        )
    }

    #[test]
    fn a_raised_leg_held_by_its_joints_sags_less_with_its_weight_held() {
        let (held, target) = raised_ankle(true);
        let (sagged, _) = raised_ankle(false);
        // The stiff PD sags little (under a millimetre); what is left with the weight held is
        // the body's own sway, not gravity.
        let (e_held, e_sagged) = (held.y - target.y, sagged.y - target.y);
        assert!(e_sagged < -2e-4, "the PD alone sags {e_sagged} m");
        assert!(
            e_held.abs() < 0.5 * e_sagged.abs(),
            "held {e_held} m, PD alone {e_sagged} m"
        );
    }
}

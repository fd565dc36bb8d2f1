//! Swing hips in the world frame: a leg off the ground is aimed where the reference aims it in the
//! world, not where it points from a pelvis that the simulation tilted.

use glam::Quat;

use super::super::character::GroundForce;
use super::super::policy::Action;
use crate::legs::Leg;
use crate::motion::JointValue;

/// Each swing leg's hip target turned by the pelvis's orientation error,
/// `q'_hip = R_sim^-1 R_ref q_hip` (`R_sim` the simulated pelvis's rotation `world_from_pelvis`,
/// `R_ref` the root target's), so that the thigh's world orientation `R_sim q'_hip` is the
/// reference's `R_ref q_hip`, and the knee and ankle below it keep their targets. A swing leg is
/// one whose thigh, shank and foot all missed the ground in the last physics step (`ground`); a
/// stance leg keeps its target, and its hip holds the pelvis.
///
/// The hip's PD target is relative to the pelvis: a pelvis pitched a few degrees forward by the
/// stance legs' error swings the foot that much behind and lower than the reference's, and the
/// toe catches the ground before the step is out. Controlling the swing hip in the world frame
/// is SIMBICON's (Yin et al. 2007).
pub(super) fn aim_swing_hips(
    action: &mut Action,
    legs: &[Leg],
    ground: &[GroundForce],
    world_from_pelvis: Quat,
) {
    let error = world_from_pelvis.inverse() * action.root.rot;
    for leg in legs {
        let touches = ground
            .iter()
            .any(|g| g.joint == leg.hip || g.joint == leg.knee || g.joint == leg.ankle);
        if touches {
            continue;
        }
        if let Some(JointValue::Rot(q)) = action.targets.get(leg.slots[0]).copied() {
            action.targets[leg.slots[0]] = JointValue::Rot((error * q).normalize());
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::fk::forward_kinematics;
    use crate::legs::legs;
    use crate::physics::character::RootTarget;
    use crate::physics::test_support::{humanoid, walk};

    #[test]
    fn a_swing_thigh_keeps_the_references_world_orientation() {
        let h = humanoid();
        let reference = walk(&h).frames[10].clone();
        let legs = legs(&h);
        let mut action = Action {
            targets: reference.joints.clone(),
            target_rates: vec![Vec3::ZERO; reference.joints.len()],
            root: RootTarget {
                com: reference.root_pos,
                rot: reference.root_rot,
                lin_vel: Vec3::ZERO,
                ang_vel: Vec3::ZERO,
            },
        };
        // The simulated pelvis pitched 0.2 rad off its target; the first leg stands.
        let tilted = Quat::from_rotation_z(0.2) * reference.root_rot;
        let standing = GroundForce {
            joint: legs[0].ankle,
            force: Vec3::Y,
            cop: Vec3::ZERO,
        };
        aim_swing_hips(&mut action, &legs, &[standing], tilted);
        let mut simulated = reference.clone();
        simulated.root_rot = tilted;
        simulated.joints = action.targets.clone();
        let (want, got) = (
            forward_kinematics(&h, &reference),
            forward_kinematics(&h, &simulated),
        );
        let swing = legs[1].hip;
        assert!(want[swing].rotation.angle_between(got[swing].rotation) < 1e-4);
        // The standing leg's target is untouched, so its thigh turns with the pelvis.
        assert_eq!(
            action.targets[legs[0].slots[0]],
            reference.joints[legs[0].slots[0]]
        );
        let stance = legs[0].hip;
        let turned = want[stance].rotation.angle_between(got[stance].rotation);
        assert!((turned - 0.2).abs() < 1e-3, "{turned}");
        // No error, no change.
        let mut same = action.clone();
        aim_swing_hips(&mut same, &legs, &[], action.root.rot);
        for (a, b) in same.targets.iter().zip(&action.targets) {
            match (a, b) {
                (JointValue::Rot(a), JointValue::Rot(b)) => assert!(a.angle_between(*b) < 1e-5),
                _ => assert_eq!(a, b),
            }
        }
    }
}

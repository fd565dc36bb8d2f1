//! Swing legs in the world frame: a leg off the ground is aimed where the reference aims it in the
//! world, not where it points from a pelvis that the simulation tilted, and in flight its foot
//! flies at the reference's height above the ground, not at its height below the pelvis.

use glam::{Quat, Vec3};

use super::super::character::GroundForce;
use super::super::planting::solve_leg;
use super::super::policy::Action;
use crate::humanoid::{Humanoid, Iso3, JointKind};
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

/// Physics steps with no body on the ground after which the body is in flight for
/// [`reach_swing_feet`]: a stance foot's contact chatters for a step or two, a flight lasts
/// frames (docs/decisions.md, "Flight feet").
pub(super) const FLIGHT_STEPS: usize = 4;

/// [`reach_swing_feet`] acts while the reference's lowest sole point is above the contact
/// height and below this (m): with its feet near the ground, not at the top of its flight.
pub(super) const FLIGHT_LANDING: f32 = 0.15;

/// The most (m) a flight moves a swing ankle up or down ([`reach_swing_feet`]).
pub(super) const FLIGHT_LIFT_CAP: f32 = 0.1;

/// Each leg of a body in flight re-solved (two-bone inverse kinematics from the simulated hip)
/// so that its ankle sits `lift` metres higher in the world than its targets put it under the
/// simulated pelvis, its foot keeping the targets' world rotation. With `lift = clamp(y_ref -
/// y_sim, ±cap)`, how far the root target stands above the simulated pelvis
/// ([`FLIGHT_LIFT_CAP`]), the feet fly at the reference's height above the ground, not at its
/// height below the pelvis.
///
/// A body that took off lower than its reference (a weak push-off) otherwise lands early, on a
/// leg stretched for a higher pelvis, and the stiff leg throws it up (a pogo): a run's simulated
/// body flew 20 cm above its reference, half a stride out of step. With the feet where the
/// reference's are, it lands when the reference does, on a bent knee. The tracker asks for it
/// only as the body comes down near the ground (`Tracker::fly_feet`): at the top of a flight the
/// reference's feet may be higher than any body could lift its own.
pub(super) fn reach_swing_feet(
    action: &mut Action,
    h: &Humanoid,
    legs: &[Leg],
    world_from_body: &[Iso3],
    lift: f32,
) {
    if lift == 0.0 || !lift.is_finite() {
        return;
    }
    for leg in legs {
        let parent = h.joints()[leg.hip].parent;
        let Some(&world_from_parent) = parent.and_then(|p| world_from_body.get(p)) else {
            continue;
        };
        let Some((hip, knee, ankle)) = leg_targets(action, leg) else {
            continue;
        };
        let (at, foot_rot) = ankle_in_world(h, leg, &world_from_parent, hip, knee, ankle);
        let goal = at + Vec3::Y * lift;
        if let Some((hip, knee, ankle)) =
            solve_leg(h, leg, &world_from_parent, hip, knee, goal, foot_rot)
        {
            action.targets[leg.slots[0]] = JointValue::Rot(hip);
            action.targets[leg.slots[1]] = JointValue::Angle(knee);
            action.targets[leg.slots[2]] = JointValue::Rot(ankle);
        }
    }
}

/// A leg's hip, knee and ankle targets in `action`, when they have a leg's kinds.
fn leg_targets(action: &Action, leg: &Leg) -> Option<(Quat, f32, Quat)> {
    let get = |slot: usize| action.targets.get(leg.slots[slot]).copied();
    match (get(0)?, get(1)?, get(2)?) {
        (JointValue::Rot(hip), JointValue::Angle(knee), JointValue::Rot(ankle)) => {
            Some((hip, knee, ankle))
        }
        _ => None,
    }
}

/// Where the ankle of `leg` is, and the foot's world rotation, for joint values `hip`, `knee`
/// and `ankle` below a hip parent placed at `world_from_parent`.
fn ankle_in_world(
    h: &Humanoid,
    leg: &Leg,
    world_from_parent: &Iso3,
    hip: Quat,
    knee: f32,
    ankle: Quat,
) -> (Vec3, Quat) {
    let joints = h.joints();
    let knee_rot = match joints[leg.knee].kind {
        JointKind::Revolute { axis, .. } => Quat::from_axis_angle(axis, knee),
        _ => Quat::IDENTITY,
    };
    let r = world_from_parent.rotation;
    let at = world_from_parent.transform_point(joints[leg.hip].offset)
        + r * hip * (joints[leg.knee].offset + knee_rot * joints[leg.ankle].offset);
    (at, r * hip * knee_rot * ankle)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fk::forward_kinematics;
    use crate::legs::legs;
    use crate::motion::Pose;
    use crate::physics::character::RootTarget;
    use crate::physics::test_support::{humanoid, walk};

    /// An action whose targets are `reference`'s pose, at rest.
    fn action_of(reference: &Pose) -> Action {
        Action {
            targets: reference.joints.clone(),
            target_rates: vec![Vec3::ZERO; reference.joints.len()],
            root: RootTarget {
                com: reference.root_pos,
                rot: reference.root_rot,
                lin_vel: Vec3::ZERO,
                ang_vel: Vec3::ZERO,
            },
        }
    }

    #[test]
    fn a_swing_thigh_keeps_the_references_world_orientation() {
        let h = humanoid();
        let reference = walk(&h).frames[10].clone();
        let legs = legs(&h);
        let mut action = action_of(&reference);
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

    #[test]
    fn a_flying_foot_moves_by_the_lift_and_keeps_its_world_rotation() {
        let h = humanoid();
        let reference = walk(&h).frames[10].clone();
        let legs = legs(&h);
        let world_from_body = forward_kinematics(&h, &reference);
        let mut action = action_of(&reference);
        reach_swing_feet(&mut action, &h, &legs, &world_from_body, 0.06);
        let mut lifted = reference.clone();
        lifted.joints = action.targets.clone();
        let got = forward_kinematics(&h, &lifted);
        for leg in &legs {
            let (a, b) = (&world_from_body[leg.ankle], &got[leg.ankle]);
            let moved = b.translation - a.translation;
            assert!(
                (moved - Vec3::Y * 0.06).length() < 1e-3,
                "ankle moved {moved}"
            );
            assert!(a.rotation.angle_between(b.rotation) < 1e-3);
            // The hip stays where it was: only the leg below it moved.
            assert!(
                (world_from_body[leg.hip].translation - got[leg.hip].translation).length() < 1e-5
            );
        }
        // No lift, no change.
        let before = action.clone();
        reach_swing_feet(&mut action, &h, &legs, &got, 0.0);
        assert_eq!(action, before);
    }
}

//! The pose the mannequin is built in: the rest pose, with every limb that touches the body at
//! rest turned out from it (the arms of a humanoid whose hands hang against its thighs), so that
//! the smooth union does not weld a hand to a thigh.
//!
//! A limb is the subtree of a spherical joint `j` with a mirror image, on a mid-line parent
//! (hips, shoulders). It touches when a volume of the subtree below `j`'s own body comes within
//! [`CLEARANCE`] of a volume outside the subtree and its parent ([`super::volumes::Solid::gap`]).
//! Then `j` turns by steps of [`STEP`] (at most [`MAX_ABDUCTION`]) about `d x l`, `d` the limb's
//! direction (to its first child) and `l` the joint's sideways offset from its parent, which swings
//! the limb away from the mid-line, until it touches no more.

use glam::{Quat, Vec3};

use super::volumes::{BLEND, Volume, volumes};
use crate::fk::forward_kinematics;
use crate::humanoid::{Humanoid, JointKind};
use crate::motion::{JointValue, Pose};

/// The gap a limb keeps from the rest of the body in the bind pose (m): more than the smooth
/// union's blend.
pub(crate) const CLEARANCE: f32 = BLEND + 0.01;
/// Abduction step (rad, 5 degrees).
pub(crate) const STEP: f32 = 0.0873;
/// The most a limb is turned out (rad, 60 degrees).
pub(crate) const MAX_ABDUCTION: f32 = 1.05;

/// The rest pose: root at the origin, every joint at zero.
pub(crate) fn rest_pose(h: &Humanoid) -> Pose {
    let joints = h
        .motion_joints()
        .iter()
        .map(|&j| match h.joints()[j].kind {
            JointKind::Revolute { .. } => JointValue::Angle(0.0),
            _ => JointValue::Rot(Quat::IDENTITY),
        })
        .collect();
    Pose {
        root_pos: Vec3::ZERO,
        root_rot: Quat::IDENTITY,
        joints,
    }
}

/// Whether the limb at `j` touches the rest of the body in `pose` (module docs).
fn touches(h: &Humanoid, pose: &Pose, j: usize) -> bool {
    let vols: Vec<Volume> = volumes(h, &forward_kinematics(h, pose));
    let inside = h.subtree(j);
    let parent = h.joints()[j].parent;
    let limb = vols.iter().filter(|v| inside[v.joint] && v.joint != j);
    limb.into_iter().any(|a| {
        vols.iter()
            .filter(|b| !inside[b.joint] && Some(b.joint) != parent)
            .any(|b| a.solid.gap(&b.solid) < CLEARANCE)
    })
}

/// The bind pose (module docs).
pub(crate) fn bind_pose(h: &Humanoid) -> Pose {
    let mut pose = rest_pose(h);
    let joints = h.joints();
    for (k, &j) in h.motion_joints().iter().enumerate() {
        let Some(p) = joints[j].parent else { continue };
        let limb = joints[j].kind == JointKind::Spherical && h.mirror_of(j) != j;
        if !limb || h.mirror_of(p) != p {
            continue;
        }
        let Some(child) = (0..joints.len()).find(|&c| joints[c].parent == Some(j)) else {
            continue;
        };
        let d = joints[child].offset.normalize_or_zero();
        let side = Vec3::new(joints[j].offset.x, 0.0, joints[j].offset.z).normalize_or_zero();
        let axis = d.cross(side).normalize_or_zero();
        if axis == Vec3::ZERO {
            continue;
        }
        let mut angle = 0.0;
        while angle < MAX_ABDUCTION && touches(h, &pose, j) {
            angle += STEP;
            pose.joints[k] = JointValue::Rot(Quat::from_axis_angle(axis, angle));
        }
    }
    pose
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_arms_are_turned_out_and_the_legs_kept() {
        let h = crate::physics::test_support::humanoid();
        let pose = bind_pose(&h);
        let turned = |name: &str| {
            let j = h.joint_index(name).unwrap_or(usize::MAX);
            let k = h.motion_joints().iter().position(|&x| x == j);
            match k.map(|k| pose.joints[k]) {
                Some(JointValue::Rot(q)) => q.angle_between(Quat::IDENTITY),
                _ => f32::NAN,
            }
        };
        for side in ["left", "right"] {
            let arm = turned(&format!("{side}_shoulder"));
            assert!(
                arm > 0.05 && arm <= MAX_ABDUCTION + 1e-3,
                "{side} arm {arm}"
            );
            assert_eq!(turned(&format!("{side}_hip")), 0.0);
        }
        // Both arms alike, mirrored: the hands end level.
        let w = forward_kinematics(&h, &pose);
        let (l, r) = (
            w[h.joint_index("left_wrist").unwrap_or(0)].translation,
            w[h.joint_index("right_wrist").unwrap_or(0)].translation,
        );
        assert!(
            (l.y - r.y).abs() < 1e-5 && (l.z + r.z).abs() < 1e-5,
            "{l} {r}"
        );
    }
}

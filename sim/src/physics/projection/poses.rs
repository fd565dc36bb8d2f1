//! Poses the projection starts and restarts from, the posture it watches, the distance it reports.

use glam::Vec3;

use crate::fk::{forward_kinematics, lowest_point_of_pose};
use crate::humanoid::Humanoid;
use crate::motion::{JointValue, Pose};

/// `pose` moved up by `lift(y)`, `y` the height of its lowest point (unmoved without one).
fn raised(h: &Humanoid, pose: &Pose, lift: impl Fn(f32) -> f32) -> Pose {
    let mut p = pose.clone();
    if let Some((low, _)) = lowest_point_of_pose(h, &forward_kinematics(h, pose)) {
        p.root_pos.y += lift(low.y);
    }
    p
}

/// The reference pose lifted out of the ground if a part of it is under it, else as it is (a
/// reset in a jump's flight restarts in the air, where the reference is, not on the ground).
pub(super) fn lifted(h: &Humanoid, pose: &Pose) -> Pose {
    raised(h, pose, |low| (-low).max(0.0))
}

/// The reference pose moved vertically so that its lowest point touches the ground.
pub(crate) fn grounded(h: &Humanoid, pose: &Pose) -> Pose {
    raised(h, pose, |low| -low)
}

/// The head's (neck's) height above the lowest point of the body's collision shapes (m): the
/// posture, whatever the height of the body above the ground.
pub(super) fn head_above_lowest(h: &Humanoid, pose: &Pose) -> f32 {
    let world_from_body = forward_kinematics(h, pose);
    let head = h.joint_index("neck").unwrap_or(world_from_body.len() - 1);
    let low = lowest_point_of_pose(h, &world_from_body).map_or(0.0, |(p, _)| p.y);
    world_from_body[head].translation.y - low
}

/// [`head_above_lowest`] of the humanoid standing in its zero pose (every joint at rest).
pub(super) fn standing_head_height(h: &Humanoid) -> f32 {
    use crate::humanoid::JointKind;
    let joints = h
        .motion_joints()
        .iter()
        .map(|&i| match h.joints()[i].kind {
            JointKind::Revolute { .. } => JointValue::Angle(0.0),
            _ => JointValue::Rot(glam::Quat::IDENTITY),
        })
        .collect();
    let pose = Pose {
        root_pos: Vec3::ZERO,
        root_rot: glam::Quat::IDENTITY,
        joints,
    };
    head_above_lowest(h, &pose)
}

/// Mean distance (m) between the joint positions of two poses.
pub fn pose_distance(h: &Humanoid, a: &Pose, b: &Pose) -> f32 {
    let pa = forward_kinematics(h, a);
    let pb = forward_kinematics(h, b);
    pa.iter()
        .zip(&pb)
        .map(|(x, y)| (x.translation - y.translation).length())
        .sum::<f32>()
        / pa.len().max(1) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::projection::ProjectionConfig;

    /// The posture is the same at any height above the ground; the body standing in its zero pose
    /// is upright (the long reach), lying on its back it is not.
    #[test]
    fn the_posture_ignores_height_and_decides_the_reach() {
        let h = crate::physics::test_support::humanoid();
        let clip = crate::physics::test_support::walk(&h);
        let standing = standing_head_height(&h);
        assert!(standing > 1.0 && standing < 1.8, "standing {standing} m");
        let pose = grounded(&h, &clip.frames[0]);
        let mut up = pose.clone();
        up.root_pos.y += 0.45;
        let posture = head_above_lowest(&h, &pose);
        assert!((head_above_lowest(&h, &up) - posture).abs() < 1e-4);
        let cfg = ProjectionConfig::default();
        assert_eq!(
            cfg.reset_reach(posture, standing),
            cfg.upright_reset_distance
        );
        let mut lying = pose.clone();
        lying.root_rot = glam::Quat::from_rotation_z(std::f32::consts::FRAC_PI_2) * lying.root_rot;
        let flat = head_above_lowest(&h, &lying);
        assert!(
            flat < 0.5 * standing,
            "lying: head {flat} m above the lowest point"
        );
        assert_eq!(cfg.reset_reach(flat, standing), cfg.reset_distance);
    }

    /// A reset restarts a flying reference in the air and lifts a sunk one out of the ground,
    /// where the first frame is put on the ground either way.
    #[test]
    fn a_reset_keeps_the_flight_and_lifts_what_is_sunk() {
        let h = crate::physics::test_support::humanoid();
        let clip = crate::physics::test_support::walk(&h);
        let on_ground = grounded(&h, &clip.frames[0]);
        let low = |p: &Pose| {
            lowest_point_of_pose(&h, &forward_kinematics(&h, p))
                .map(|(l, _)| l.y)
                .expect("a lowest point")
        };
        assert!(low(&on_ground).abs() < 1e-4);
        for dy in [0.3f32, -0.1] {
            let mut p = on_ground.clone();
            p.root_pos.y += dy;
            let restart = lifted(&h, &p);
            let want = dy.max(0.0);
            assert!(
                (low(&restart) - want).abs() < 1e-4,
                "{dy}: lowest point {} m",
                low(&restart)
            );
            assert!(low(&grounded(&h, &p)).abs() < 1e-4);
        }
    }
}

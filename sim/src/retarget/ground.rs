//! The motion put on the ground, its rigid feet kept out of it (step 5 of the module docs).

use super::geometry::median;
use super::targets::Targets;
use crate::fk::forward_kinematics;
use crate::humanoid::{Humanoid, JointKind};
use crate::motion::{JointValue, Pose};

/// Puts the motion on the ground and its feet on it, not in it:
/// 1. the ground is the median height of the feet's lowest points in the frames where the source's
///    foot is most planted (or the lowest point of any other body over the motion, if lower), so
///    a flat foot in stance stands on it;
/// 2. a foot whose lowest point is then under the ground (a rigid box foot at toe-off or heel
///    strike, where the source's foot rolls over its toes or heel) is turned about its lateral
///    axis toward level, by the smallest fraction of the way (bisection, 20 steps) that brings its
///    lowest point up to the ground; a foot that is under the ground even when level stays so.
pub(super) fn ground_and_settle(
    h: &Humanoid,
    targets: &Targets,
    most_planted: &[Vec<usize>; 2],
    frames: &mut [Pose],
) {
    let feet = [targets.limbs[0][2], targets.limbs[1][2]];
    let lows: Vec<Vec<Option<glam::Vec3>>> = frames
        .iter()
        .map(|f| crate::fk::body_lowest_points(h, &forward_kinematics(h, f)))
        .collect();
    let mut planted: Vec<f64> = Vec::new();
    for (side, ids) in most_planted.iter().enumerate() {
        planted.extend(
            ids.iter()
                .filter_map(|&f| lows.get(f).and_then(|l| l[feet[side]]))
                .map(|p| f64::from(p.y)),
        );
    }
    let others = lows
        .iter()
        .flat_map(|l| {
            l.iter()
                .enumerate()
                .filter(|(b, _)| !feet.contains(b))
                .filter_map(|(_, p)| p.map(|p| p.y))
        })
        .fold(f32::INFINITY, f32::min);
    let mut ground = if planted.is_empty() {
        f32::INFINITY
    } else {
        median(planted) as f32
    };
    ground = ground.min(others);
    if !ground.is_finite() {
        return;
    }
    for f in frames.iter_mut() {
        f.root_pos.y -= ground;
    }
    let joints = h.joints();
    // Per foot: its joint, its slot in a pose, its shin, and its knee's hinge (lateral) axis.
    let settled: Vec<(usize, usize, usize, glam::Vec3)> = feet
        .iter()
        .enumerate()
        .filter_map(|(side, &foot)| {
            let slot = h.motion_joints().iter().position(|&j| j == foot)?;
            let shin = joints[foot].parent?;
            let axis = match joints[targets.limbs[side][1]].kind {
                JointKind::Revolute { axis, .. } => axis,
                _ => glam::Vec3::Z,
            };
            Some((foot, slot, shin, axis))
        })
        .collect();
    for f in frames.iter_mut() {
        // Turning one foot moves nothing else: one forward kinematics serves both feet.
        let w = forward_kinematics(h, f);
        for &(foot, slot, shin, axis) in &settled {
            let lowest_with = |r: glam::Quat| {
                let t = crate::humanoid::Iso3::new(r, w[foot].translation);
                joints[foot]
                    .body
                    .shapes
                    .iter()
                    .map(|s| crate::fk::lowest_point(&s.geometry, &(t * s.body_from_shape)).y)
                    .fold(f32::INFINITY, f32::min)
            };
            let r = w[foot].rotation;
            if lowest_with(r) >= 0.0 {
                continue;
            }
            // The lateral axis and the turn that levels the sole about it.
            let lateral = r * axis;
            let up = r * glam::Vec3::Y;
            let level = glam::Vec3::Y - lateral * glam::Vec3::Y.dot(lateral);
            let delta = lateral.dot(up.cross(level)).atan2(up.dot(level));
            let turned = |x: f32| glam::Quat::from_axis_angle(lateral, x * delta) * r;
            let fraction = if lowest_with(turned(1.0)) < 0.0 {
                1.0
            } else {
                let (mut lo, mut hi) = (0.0f32, 1.0f32);
                for _ in 0..20 {
                    let mid = 0.5 * (lo + hi);
                    if lowest_with(turned(mid)) < 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                hi
            };
            let local = (w[shin].rotation.inverse() * turned(fraction)).normalize();
            f.joints[slot] = JointValue::Rot(local);
        }
    }
}

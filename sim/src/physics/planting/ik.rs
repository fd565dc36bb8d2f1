//! Two-bone inverse kinematics of a leg: the hip, knee and ankle that put the ankle at a target.

use glam::{Quat, Vec3};

use crate::humanoid::{Humanoid, Iso3, JointKind};
use crate::legs::Leg;

/// Two-bone inverse kinematics of one leg.
///
/// With `v1` the knee's offset in the hip frame, `v2` the ankle's offset in the knee frame and
/// `R(theta)` the knee's rotation about its axis `n` (`v2` perpendicular to `n`), the ankle sits at
/// `|v1 + R(theta) v2|^2 = |v1|^2 + |v2|^2 + 2 (a cos theta + b sin theta)` from the hip, with
/// `a = v1 . v2`, `b = v1 . (n x v2)`. The knee angle solves that for the distance `d` to the
/// target (clamped to what the leg reaches; of the two solutions, the one within the knee's limits
/// nearest the current angle). The hip then turns by the smallest rotation that points the leg at
/// the target (so the knee's plane stays as close to the current one as possible), and the ankle
/// takes whatever rotation gives the foot the world rotation `foot_rot`.
///
/// `world_from_pelvis` places the hip's parent; `hip`, `knee` and `ankle` are the current values.
/// Returns the new `(hip, knee, ankle)`, or `None` when the leg's geometry does not allow it (a
/// knee axis not perpendicular to the shank, zero-length bones, non-finite input).
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_leg(
    h: &Humanoid,
    leg: &Leg,
    world_from_pelvis: &Iso3,
    hip: Quat,
    knee: f32,
    ankle_target: Vec3,
    foot_rot: Quat,
) -> Option<(Quat, f32, Quat)> {
    let joints = h.joints();
    let JointKind::Revolute { axis, lower, upper } = joints[leg.knee].kind else {
        return None;
    };
    let v1 = joints[leg.knee].offset;
    let v2 = joints[leg.ankle].offset;
    let (l1, l2) = (v1.length(), v2.length());
    if l1 < 1e-4 || l2 < 1e-4 || v2.dot(axis).abs() > 1e-3 * l2 {
        return None;
    }
    let hip_pos = world_from_pelvis.transform_point(joints[leg.hip].offset);
    let to_target = ankle_target - hip_pos;
    let reach = l1 + l2 - 1e-6;
    let shortest = (l1 - l2).abs() * 1.001 + 1e-4;
    let d = to_target.length().clamp(shortest, reach);
    let (a, b) = (v1.dot(v2), v1.dot(axis.cross(v2)));
    let rho = (a * a + b * b).sqrt();
    let c = ((d * d - l1 * l1 - l2 * l2) / 2.0 / rho.max(1e-9)).clamp(-1.0, 1.0);
    let phi = b.atan2(a);
    let spread = c.acos();
    let candidates = [phi + spread, phi - spread].map(crate::motion::wrap_angle);
    let nearer = |x: &f32, y: &f32| (x - knee).abs().total_cmp(&(y - knee).abs());
    let new_knee = candidates
        .into_iter()
        .filter(|x| (lower - 1e-3..=upper + 1e-3).contains(x))
        .min_by(nearer)
        .unwrap_or_else(|| {
            // Neither within the limits: the nearer one, clamped.
            let best = candidates.into_iter().min_by(nearer).unwrap_or(knee);
            best.clamp(lower, upper)
        });
    let knee_rot = Quat::from_axis_angle(axis, new_knee);
    let leg_vector = world_from_pelvis.rotation * hip * (v1 + knee_rot * v2);
    let (from, to) = (
        leg_vector.normalize_or_zero(),
        to_target.normalize_or_zero(),
    );
    let turn = if from == Vec3::ZERO || to == Vec3::ZERO {
        Quat::IDENTITY
    } else {
        Quat::from_rotation_arc(from, to)
    };
    let pelvis = world_from_pelvis.rotation;
    let new_hip = (pelvis.inverse() * turn * pelvis * hip).normalize();
    let world_from_shank = pelvis * new_hip * knee_rot;
    let new_ankle = (world_from_shank.inverse() * foot_rot).normalize();
    let ok = new_hip.is_finite() && new_knee.is_finite() && new_ankle.is_finite();
    ok.then_some((new_hip, new_knee, new_ankle))
}

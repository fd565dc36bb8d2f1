//! Velocities of a pose, finite differences of a motion, rotation errors.

use glam::{Quat, Vec3};

use crate::motion::{JointValue, Pose};

/// Velocities of a pose: the root's linear (world, of the joint origin) and angular (world)
/// velocity, and per animated joint its rate (parent-frame angular velocity for spherical joints,
/// angle rate for revolute ones, in the first component).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseVelocity {
    /// Root joint origin velocity (m/s, world).
    pub root_linear: Vec3,
    /// Root angular velocity (rad/s, world).
    pub root_angular: Vec3,
    /// Per animated joint: angular velocity in the parent frame, or `(theta_dot, 0, 0)`.
    pub joints: Vec<Vec3>,
}

impl PoseVelocity {
    /// All zero for `n` animated joints.
    pub fn zero(n: usize) -> Self {
        Self {
            root_linear: Vec3::ZERO,
            root_angular: Vec3::ZERO,
            joints: vec![Vec3::ZERO; n],
        }
    }

    /// Every velocity times `s`: `(s v_root, s w_root, s w_j)`.
    pub fn scaled(&self, s: f32) -> Self {
        Self {
            root_linear: self.root_linear * s,
            root_angular: self.root_angular * s,
            joints: self.joints.iter().map(|&w| w * s).collect(),
        }
    }
}

/// `x` scaled down to norm `max` when it is longer (`x max / |x|`); zero when not finite.
pub(crate) fn clip_norm(x: Vec3, max: f32) -> Vec3 {
    let n = x.length();
    if !x.is_finite() {
        Vec3::ZERO
    } else if n > max && n > 0.0 {
        x * (max / n)
    } else {
        x
    }
}

/// `log(a b^-1)` as a rotation vector (shortest path): the rotation that takes `b` to `a`, applied
/// on the left.
pub(crate) fn rotation_error(a: Quat, b: Quat) -> Vec3 {
    let mut d = a * b.inverse();
    if d.w < 0.0 {
        d = -d;
    }
    let (axis, angle) = d.normalize().to_axis_angle();
    if angle.is_finite() && axis.is_finite() {
        axis * angle
    } else {
        Vec3::ZERO
    }
}

/// Central finite-difference velocity of frame `t` of `frames` at `fps` (one-sided at the ends).
pub fn finite_difference_velocity(frames: &[Pose], t: usize, fps: f32) -> PoseVelocity {
    let n = frames.len();
    if n < 2 {
        return PoseVelocity::zero(frames.first().map_or(0, |f| f.joints.len()));
    }
    let (a, b) = (t.saturating_sub(1), (t + 1).min(n - 1));
    let dt = (b - a) as f32 / fps;
    let (pa, pb) = (&frames[a], &frames[b]);
    PoseVelocity {
        root_linear: (pb.root_pos - pa.root_pos) / dt,
        root_angular: rotation_error(pb.root_rot, pa.root_rot) / dt,
        joints: pa
            .joints
            .iter()
            .zip(&pb.joints)
            .map(|(x, y)| match (x, y) {
                (JointValue::Rot(qa), JointValue::Rot(qb)) => rotation_error(*qb, *qa) / dt,
                (JointValue::Angle(xa), JointValue::Angle(xb)) => {
                    Vec3::new((xb - xa) / dt, 0.0, 0.0)
                }
                _ => Vec3::ZERO,
            })
            .collect(),
    }
}

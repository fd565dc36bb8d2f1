//! Forward kinematics and the lowest points of the collision shapes.

use glam::{Quat, Vec3};

use crate::humanoid::{Geometry, Humanoid, Iso3, JointKind};
use crate::motion::{JointValue, Pose};

/// Every joint's local rotation in a pose (index = joint index): the root's world rotation for
/// the root, the quaternion of a spherical joint, `axis-angle(axis, theta)` of a revolute one,
/// identity when fixed.
pub(crate) fn local_rotations(h: &Humanoid, pose: &Pose) -> Vec<Quat> {
    let mut local = vec![Quat::IDENTITY; h.joints().len()];
    local[0] = pose.root_rot;
    for (&ji, v) in h.motion_joints().iter().zip(&pose.joints) {
        local[ji] = match (v, h.joints()[ji].kind) {
            (JointValue::Rot(q), _) => *q,
            (JointValue::Angle(a), JointKind::Revolute { axis, .. }) => {
                Quat::from_axis_angle(axis, *a)
            }
            _ => Quat::IDENTITY,
        };
    }
    local
}

/// Every body's world transform (`world_from_body`, index = joint index) for a pose:
/// `world_from_body[0] = (root_rot, root_pos)`, and for a joint `j` with parent `p`,
/// `world_from_body[j] = world_from_body[p] * T(offset_j) * R_j` where `R_j` is the joint's local
/// rotation (the quaternion of a spherical joint, `axis-angle(axis, theta)` of a revolute one,
/// identity when fixed).
pub fn forward_kinematics(h: &Humanoid, pose: &Pose) -> Vec<Iso3> {
    let local = local_rotations(h, pose);
    let mut world_from_body: Vec<Iso3> = Vec::with_capacity(h.joints().len());
    for (j, joint) in h.joints().iter().enumerate() {
        let t = match joint.parent {
            None => Iso3::new(pose.root_rot, pose.root_pos),
            Some(p) => world_from_body[p] * Iso3::new(local[j], joint.offset),
        };
        world_from_body.push(t);
    }
    world_from_body
}

/// The lowest point (smallest world Y) of a shape placed by `world_from_shape`, exactly:
/// - sphere at `c`, radius `r`: `c - r Y`;
/// - capsule with end centres `a`, `b`: the lower end centre minus `r Y` (the mid-point of the
///   segment when it lies level, so the point does not jump between ends);
/// - box with centre `c`, axes `u_i` (columns of the rotation) and half extents `e_i`:
///   height `c_y - sum_i |u_i,y| e_i`; the point is `c - sum_i s_i e_i u_i` where `s_i` is the sign
///   of `u_i,y`, softened to `u_i,y / 0.02` near zero so that a face lying level gives its centre
///   rather than an arbitrary corner (the height stays exact).
pub(crate) fn lowest_point(geometry: &Geometry, world_from_shape: &Iso3) -> Vec3 {
    let c = world_from_shape.translation;
    match *geometry {
        Geometry::Sphere { radius } => c - Vec3::Y * radius,
        Geometry::Capsule {
            radius,
            half_height,
        } => {
            let axis = world_from_shape.rotation * Vec3::Y * half_height;
            let s = (axis.y / 1e-3).clamp(-1.0, 1.0);
            let centre = c - axis * s;
            let y = c.y - axis.y.abs() - radius;
            Vec3::new(centre.x, y, centre.z)
        }
        Geometry::Cuboid { half_extents } => {
            let r = world_from_shape.rotation;
            let mut p = c;
            let mut y = c.y;
            for (u, e) in [
                (r * Vec3::X, half_extents.x),
                (r * Vec3::Y, half_extents.y),
                (r * Vec3::Z, half_extents.z),
            ] {
                p -= u * e * (u.y / 0.02).clamp(-1.0, 1.0);
                y -= u.y.abs() * e;
            }
            Vec3::new(p.x, y, p.z)
        }
    }
}

/// For each joint's body, its lowest point over all its shapes (`None` for a body without shapes).
pub fn body_lowest_points(h: &Humanoid, world_from_body: &[Iso3]) -> Vec<Option<Vec3>> {
    h.joints()
        .iter()
        .zip(world_from_body)
        .map(|(joint, wb)| {
            joint
                .body
                .shapes
                .iter()
                .map(|s| lowest_point(&s.geometry, &(*wb * s.body_from_shape)))
                .min_by(|a, b| a.y.total_cmp(&b.y))
        })
        .collect()
}

/// The lowest point of the whole character and the joint whose body holds it.
pub fn lowest_point_of_pose(h: &Humanoid, world_from_body: &[Iso3]) -> Option<(Vec3, usize)> {
    body_lowest_points(h, world_from_body)
        .into_iter()
        .enumerate()
        .filter_map(|(i, p)| p.map(|p| (p, i)))
        .min_by(|a, b| a.0.y.total_cmp(&b.0.y))
}

/// World positions of every joint (the origins of the body frames).
pub fn joint_positions(h: &Humanoid, pose: &Pose) -> Vec<Vec3> {
    forward_kinematics(h, pose)
        .iter()
        .map(|t| t.translation)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_lowest_point_is_the_lowest_corner() {
        let g = Geometry::Cuboid {
            half_extents: Vec3::new(0.1, 0.02, 0.05),
        };
        let t = Iso3::new(
            Quat::from_rotation_z(0.3) * Quat::from_rotation_x(0.2),
            Vec3::new(0.0, 1.0, 0.0),
        );
        let mut lowest = f32::INFINITY;
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let corner = t.transform_point(Vec3::new(0.1 * sx, 0.02 * sy, 0.05 * sz));
                    lowest = lowest.min(corner.y);
                }
            }
        }
        assert!((lowest_point(&g, &t).y - lowest).abs() < 1e-6);
    }

    #[test]
    fn capsule_lowest_point_by_sampling_its_surface() {
        let g = Geometry::Capsule {
            radius: 0.05,
            half_height: 0.15,
        };
        let t = Iso3::new(
            Quat::from_rotation_z(1.0) * Quat::from_rotation_y(0.4),
            Vec3::new(0.2, 0.5, -0.1),
        );
        let mut lowest = f32::INFINITY;
        for k in 0..=200 {
            let a = t.transform_point(Vec3::Y * (0.15 * (k as f32 / 100.0 - 1.0)));
            lowest = lowest.min(a.y - 0.05);
        }
        assert!((lowest_point(&g, &t).y - lowest).abs() < 1e-5);
    }
}

//! The humanoid as data: a tree of joints, each moving one rigid body made of collision shapes.
//!
//! Nothing here is specific to DeepMimic's character: the skeleton, the shapes and the masses come
//! from a file (`assets/humanoid.glb`, see [`crate::formats::asset`]), made from a URDF by [`crate::formats::urdf`].
//!
//! Conventions: metres, kilograms, radians; +Y is up, the character faces +X in its rest pose and +Z
//! is its right side. A joint's frame is its body's frame (URDF's convention: the child link's frame
//! is the joint frame).

use glam::{Mat3, Quat, Vec3};

use crate::error::{Result, SimError};

/// A rigid transform: `p_world = rotation * p_local + translation`.
///
/// Named by what it maps, as in `world_from_body`: `a_from_b * b_from_c = a_from_c`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iso3 {
    /// Rotation part.
    pub rotation: Quat,
    /// Translation part (the origin of the local frame, in the outer frame).
    pub translation: Vec3,
}

impl Iso3 {
    /// The identity transform.
    pub const IDENTITY: Self = Self {
        rotation: Quat::IDENTITY,
        translation: Vec3::ZERO,
    };

    /// A transform from its parts.
    pub fn new(rotation: Quat, translation: Vec3) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// `self * p` for a point.
    pub fn transform_point(&self, p: Vec3) -> Vec3 {
        self.rotation * p + self.translation
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Self {
        let r = self.rotation.inverse();
        Self {
            rotation: r,
            translation: -(r * self.translation),
        }
    }
}

impl std::ops::Mul for Iso3 {
    type Output = Iso3;
    /// Composition: `(a * b) p = a (b p)`.
    fn mul(self, rhs: Iso3) -> Iso3 {
        Iso3 {
            rotation: (self.rotation * rhs.rotation).normalize(),
            translation: self.rotation * rhs.translation + self.translation,
        }
    }
}

/// How a joint moves its body relative to the parent's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointKind {
    /// The root: six degrees of freedom relative to the world.
    Free,
    /// A ball joint: any rotation (a quaternion in motions).
    Spherical,
    /// A hinge about `axis` (joint frame, unit length), angle limited to `[lower, upper]` radians.
    Revolute {
        /// Hinge axis in the joint frame.
        axis: Vec3,
        /// Lower limit (rad).
        lower: f32,
        /// Upper limit (rad).
        upper: f32,
    },
    /// Welded to the parent: no degree of freedom (DeepMimic's wrists).
    Fixed,
}

impl JointKind {
    /// The name used in files: `free`, `spherical`, `revolute`, `fixed`.
    pub fn name(&self) -> &'static str {
        match self {
            JointKind::Free => "free",
            JointKind::Spherical => "spherical",
            JointKind::Revolute { .. } => "revolute",
            JointKind::Fixed => "fixed",
        }
    }
}

/// The geometry of one collision shape, in the shape's own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Geometry {
    /// A sphere about the origin.
    Sphere {
        /// Radius (m).
        radius: f32,
    },
    /// A capsule whose segment runs along the shape frame's Y axis from `-half_height` to
    /// `+half_height`.
    Capsule {
        /// Radius (m).
        radius: f32,
        /// Half the length of the inner segment (m), not counting the caps.
        half_height: f32,
    },
    /// A box centred at the origin.
    Cuboid {
        /// Half the edge lengths along X, Y, Z (m).
        half_extents: Vec3,
    },
}

impl Geometry {
    /// Volume (m^3): sphere `4/3 pi r^3`; capsule `pi r^2 2h + 4/3 pi r^3`; box `8 hx hy hz`.
    pub(crate) fn volume(&self) -> f32 {
        use std::f32::consts::PI;
        match *self {
            Geometry::Sphere { radius: r } => 4.0 / 3.0 * PI * r * r * r,
            Geometry::Capsule {
                radius: r,
                half_height: h,
            } => PI * r * r * 2.0 * h + 4.0 / 3.0 * PI * r * r * r,
            Geometry::Cuboid { half_extents: e } => 8.0 * e.x * e.y * e.z,
        }
    }

    /// Inertia tensor (kg m^2) of a solid of uniform density and mass `m` about its centre, in the
    /// shape frame (diagonal):
    /// - sphere: `I = 2/5 m r^2`;
    /// - box: `I_xx = m/3 (hy^2 + hz^2)` and cyclic;
    /// - capsule (axis Y), with the mass split by volume into a cylinder `m_c` and two hemispheres
    ///   `m_s`: `I_yy = m_c r^2/2 + 2/5 m_s r^2`,
    ///   `I_xx = I_zz = m_c (h^2/3 + r^2/4) + m_s (2/5 r^2 + h^2 + 3/4 h r)`.
    pub(crate) fn inertia(&self, m: f32) -> Vec3 {
        use std::f32::consts::PI;
        match *self {
            Geometry::Sphere { radius: r } => Vec3::splat(0.4 * m * r * r),
            Geometry::Cuboid { half_extents: e } => {
                let (x2, y2, z2) = (e.x * e.x, e.y * e.y, e.z * e.z);
                Vec3::new(
                    m / 3.0 * (y2 + z2),
                    m / 3.0 * (x2 + z2),
                    m / 3.0 * (x2 + y2),
                )
            }
            Geometry::Capsule {
                radius: r,
                half_height: h,
            } => {
                let v_c = PI * r * r * 2.0 * h;
                let v_s = 4.0 / 3.0 * PI * r * r * r;
                let m_c = m * v_c / (v_c + v_s);
                let m_s = m - m_c;
                let axial = m_c * r * r / 2.0 + 0.4 * m_s * r * r;
                let lateral =
                    m_c * (h * h / 3.0 + r * r / 4.0) + m_s * (0.4 * r * r + h * h + 0.75 * h * r);
                Vec3::new(lateral, axial, lateral)
            }
        }
    }

    /// Name used in files: `sphere`, `capsule`, `box`.
    pub fn name(&self) -> &'static str {
        match self {
            Geometry::Sphere { .. } => "sphere",
            Geometry::Capsule { .. } => "capsule",
            Geometry::Cuboid { .. } => "box",
        }
    }
}

/// One collision shape, placed in its body's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shape {
    /// What it is.
    pub geometry: Geometry,
    /// Where it is: `body_from_shape`.
    pub body_from_shape: Iso3,
}

/// The rigid body a joint moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Mass (kg).
    pub mass: f32,
    /// Centre of mass in the body frame (m).
    pub com: Vec3,
    /// Collision shapes; they also are what the viewer draws.
    pub shapes: Vec<Shape>,
}

impl Body {
    /// Inertia tensor about the centre of mass, in the body frame (kg m^2), computed from the shapes:
    /// each shape gets mass in proportion to its volume, and
    /// `I = sum_i R_i I_i R_i^T + m_i (|d_i|^2 E - d_i d_i^T)` with `d_i` the shape's centre minus the
    /// centre of mass (parallel-axis theorem). A body without shapes gets a small sphere's inertia.
    pub fn inertia_about_com(&self) -> Mat3 {
        let total: f32 = self.shapes.iter().map(|s| s.geometry.volume()).sum();
        if self.shapes.is_empty() || total <= 0.0 {
            return Mat3::from_diagonal(Vec3::splat(0.4 * self.mass * 0.01 * 0.01));
        }
        let mut inertia = Mat3::ZERO;
        for s in &self.shapes {
            let m = self.mass * s.geometry.volume() / total;
            let r = Mat3::from_quat(s.body_from_shape.rotation);
            let local = Mat3::from_diagonal(s.geometry.inertia(m));
            let d = s.body_from_shape.translation - self.com;
            let parallel = Mat3::from_diagonal(Vec3::splat(d.length_squared()))
                - Mat3::from_cols(d * d.x, d * d.y, d * d.z);
            inertia += r * local * r.transpose() + parallel * m;
        }
        inertia
    }
}

/// A joint of the skeleton and the body it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Unique name (`right_knee`); also the body's name.
    pub name: String,
    /// Index of the parent joint; `None` for the root.
    pub parent: Option<usize>,
    /// Where the joint sits in the parent's frame in the rest pose (`parent_from_joint`, translation
    /// only: joint frames are parallel to their parent's at rest).
    pub offset: Vec3,
    /// Degrees of freedom.
    pub kind: JointKind,
    /// The body this joint moves.
    pub body: Body,
}

/// A character: joints in an order where every parent precedes its children, joint 0 the free root.
#[derive(Debug, Clone, PartialEq)]
pub struct Humanoid {
    joints: Vec<Joint>,
    /// Indices of the joints that motions animate (spherical and revolute), in joint order.
    motion_joints: Vec<usize>,
    /// For every joint, the index of its left/right mirror image (itself on the mid-line).
    mirror: Vec<usize>,
}

impl Humanoid {
    /// Checks and wraps a joint list: exactly one root (joint 0, free, no parent), parents before
    /// children, unique names, positive finite masses, finite offsets, valid shapes and limits.
    pub fn new(joints: Vec<Joint>) -> Result<Self> {
        let bad = |m: String| Err(SimError::Invalid(format!("humanoid: {m}")));
        if joints.is_empty() {
            return bad("no joints".into());
        }
        for (i, j) in joints.iter().enumerate() {
            match (i, j.parent, j.kind) {
                (0, None, JointKind::Free) => {}
                (0, _, _) => return bad(format!("joint 0 ({}) must be a free root", j.name)),
                (_, None, _) => return bad(format!("joint {} has no parent", j.name)),
                (_, Some(p), _) if p >= i => {
                    return bad(format!("joint {} comes before its parent", j.name));
                }
                (_, _, JointKind::Free) => return bad(format!("joint {} is free", j.name)),
                _ => {}
            }
            if joints[..i].iter().any(|o| o.name == j.name) {
                return bad(format!("joint name {} used twice", j.name));
            }
            if !j.offset.is_finite() || !j.body.com.is_finite() {
                return bad(format!(
                    "joint {}: non-finite offset or centre of mass",
                    j.name
                ));
            }
            if !(j.body.mass.is_finite() && j.body.mass > 0.0) {
                return bad(format!("joint {}: mass must be positive", j.name));
            }
            if let JointKind::Revolute { axis, lower, upper } = j.kind
                && (!axis.is_finite()
                    || (axis.length() - 1.0).abs() > 1e-3
                    || lower.is_nan()
                    || upper.is_nan()
                    || lower > upper)
            {
                return bad(format!("joint {}: bad revolute axis or limits", j.name));
            }
            for s in &j.body.shapes {
                let ok = match s.geometry {
                    Geometry::Sphere { radius } => radius > 0.0 && radius.is_finite(),
                    Geometry::Capsule {
                        radius,
                        half_height,
                    } => radius > 0.0 && half_height >= 0.0 && (radius + half_height).is_finite(),
                    Geometry::Cuboid { half_extents } => {
                        half_extents.is_finite() && half_extents.min_element() > 0.0
                    }
                };
                if !ok || !s.body_from_shape.translation.is_finite() {
                    return bad(format!("joint {}: bad collision shape", j.name));
                }
            }
        }
        let motion_joints = joints
            .iter()
            .enumerate()
            .filter(|(_, j)| matches!(j.kind, JointKind::Spherical | JointKind::Revolute { .. }))
            .map(|(i, _)| i)
            .collect();
        let mirror = joints
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let other = if let Some(rest) = j.name.strip_prefix("left_") {
                    format!("right_{rest}")
                } else if let Some(rest) = j.name.strip_prefix("right_") {
                    format!("left_{rest}")
                } else {
                    return i;
                };
                joints.iter().position(|o| o.name == other).unwrap_or(i)
            })
            .collect();
        Ok(Self {
            joints,
            motion_joints,
            mirror,
        })
    }

    /// Which joints are `j` or below it, by joint index (parents precede their children, so one
    /// pass in order finds them).
    pub(crate) fn subtree(&self, j: usize) -> Vec<bool> {
        let mut inside = vec![false; self.joints.len()];
        if let Some(first) = inside.get_mut(j) {
            *first = true;
        }
        for (c, joint) in self.joints.iter().enumerate() {
            if let Some(p) = joint.parent {
                inside[c] = inside[c] || inside[p];
            }
        }
        inside
    }

    /// All joints, root first.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Indices (into [`Humanoid::joints`]) of the joints that motions animate, in the order motion
    /// files list them.
    pub fn motion_joints(&self) -> &[usize] {
        &self.motion_joints
    }

    /// Index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// For joint `i`, the index of its mirror image (`left_x` <-> `right_x`).
    pub fn mirror_of(&self, i: usize) -> usize {
        self.mirror[i]
    }

    /// Total mass (kg).
    pub fn total_mass(&self) -> f32 {
        self.joints.iter().map(|j| j.body.mass).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capsule_inertia_tends_to_sphere_and_rod() {
        let sphere = Geometry::Sphere { radius: 0.1 }.inertia(2.0);
        let short = Geometry::Capsule {
            radius: 0.1,
            half_height: 0.0,
        }
        .inertia(2.0);
        assert!((sphere - short).abs().max_element() < 1e-7);
        // A long thin capsule approaches a rod: I = m L^2 / 12.
        let rod = Geometry::Capsule {
            radius: 1e-3,
            half_height: 0.5,
        }
        .inertia(3.0);
        assert!((rod.x - 3.0 / 12.0).abs() < 1e-3, "{rod}");
    }

    #[test]
    fn parallel_axis_theorem() {
        let body = Body {
            mass: 1.0,
            com: Vec3::ZERO,
            shapes: vec![Shape {
                geometry: Geometry::Sphere { radius: 0.1 },
                body_from_shape: Iso3::new(Quat::IDENTITY, Vec3::new(0.0, 1.0, 0.0)),
            }],
        };
        let i = body.inertia_about_com();
        assert!((i.x_axis.x - (0.004 + 1.0)).abs() < 1e-6);
        assert!((i.y_axis.y - 0.004).abs() < 1e-6);
    }

    #[test]
    fn iso_inverse_composes_to_identity() {
        let a = Iso3::new(Quat::from_rotation_y(0.7), Vec3::new(1.0, 2.0, 3.0));
        let p = Vec3::new(0.3, -0.2, 0.9);
        let q = (a.inverse() * a).transform_point(p);
        assert!((q - p).length() < 1e-6);
    }
}

//! The mannequin's volumes: what its skin is wrapped around, each carried rigidly by one joint's
//! body, all in the world frame of the pose it is built in (`world_from_body`, the bind pose of
//! [`super::bind_pose`]).
//!
//! They are the humanoid's collision shapes (boxes with their edges rounded) and, so that the
//! surface is one body rather than beads on a wire, for every joint with a parent (but one of a
//! girdle's pair) a **bone**: a capsule from the parent joint to the joint, carried by the parent,
//! of radius
//! `f min(r_parent, r_joint)` (the largest radius of each body's shapes; `f` = [`TRUNK_BONE`] for
//! a bone into a branching joint such as the chest, [`LIMB_BONE`] otherwise); and for every body
//! whose child joints include a mirrored pair (pelvis: the hips; chest: the shoulders), a
//! **girdle** across the pair, [`GIRDLE_SPAN`] of its width, of the body's largest radius (at
//! most [`GIRDLE_RADIUS`]). Nothing depends on joint names beyond the humanoid's own mirror
//! table, so a humanoid made from another URDF gets its mannequin the same way.

use glam::Vec3;

use crate::humanoid::{Geometry, Humanoid, Iso3};

/// A bone into a joint with two or more children (the spine) is this fraction of the thinner
/// body's radius.
pub(crate) const TRUNK_BONE: f32 = 0.9;
/// Any other bone (neck, hips, shoulders' roots) is this fraction.
pub(crate) const LIMB_BONE: f32 = 0.55;
/// A girdle spans this fraction of the distance between its mirrored pair of joints.
pub(crate) const GIRDLE_SPAN: f32 = 0.7;
/// A girdle's radius at most (m).
pub(crate) const GIRDLE_RADIUS: f32 = 0.06;
/// The feet's boxes are rounded by this radius (m), their outer extents kept.
pub(crate) const BOX_ROUNDING: f32 = 0.012;

/// A solid's shape, in the rest pose's world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Solid {
    /// Centre and radius.
    Sphere(Vec3, f32),
    /// Segment ends and radius.
    Capsule(Vec3, Vec3, f32),
    /// `world_from_box`, half extents and rounding radius.
    RoundBox(Iso3, Vec3, f32),
}

/// One volume and the joint whose body carries it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Volume {
    /// The carrying joint (its body).
    pub joint: usize,
    /// The solid.
    pub solid: Solid,
}

impl Solid {
    /// Signed distance from `p` (m; negative inside):
    /// sphere `|p - c| - r`; capsule `|p - (a + clamp(s, 0, 1)(b - a))| - r` with
    /// `s = (p - a).(b - a) / |b - a|^2`; rounded box, `q = |p_box| - (e - rho)`:
    /// `|max(q, 0)| + min(max_i q_i, 0) - rho`.
    pub(crate) fn distance(&self, p: Vec3) -> f32 {
        match *self {
            Solid::Sphere(c, r) => (p - c).length() - r,
            Solid::Capsule(a, b, r) => {
                let ab = b - a;
                let s = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
                (p - (a + ab * s)).length() - r
            }
            Solid::RoundBox(world_from_box, half, rho) => {
                let local = world_from_box.inverse().transform_point(p);
                let q = local.abs() - (half - Vec3::splat(rho)).max(Vec3::ZERO);
                q.max(Vec3::ZERO).length() + q.max_element().min(0.0) - rho
            }
        }
    }

    /// The solid as a swept sphere, `(a, b, r)`: a segment and a radius inside it (a box: its
    /// longest axis and its smallest half extent).
    pub(crate) fn core(&self) -> (Vec3, Vec3, f32) {
        match *self {
            Solid::Sphere(c, r) => (c, c, r),
            Solid::Capsule(a, b, r) => (a, b, r),
            Solid::RoundBox(t, half, _) => {
                let r = half.min_element();
                let long = Vec3::AXES[half.max_position()] * (half.max_element() - r);
                let axis = t.rotation * long;
                (t.translation - axis, t.translation + axis, r)
            }
        }
    }

    /// An estimate of the gap between two solids (m; negative where they overlap): the
    /// least distance from `other` to 17 points along this one's core, less its radius.
    pub(crate) fn gap(&self, other: &Solid) -> f32 {
        let (a, b, r) = self.core();
        (0..=16)
            .map(|i| other.distance(a.lerp(b, i as f32 / 16.0)) - r)
            .fold(f32::INFINITY, f32::min)
    }

    /// A box around the solid (min, max corners).
    pub(crate) fn bounds(&self) -> (Vec3, Vec3) {
        match *self {
            Solid::Sphere(c, r) => (c - Vec3::splat(r), c + Vec3::splat(r)),
            Solid::Capsule(a, b, r) => (a.min(b) - Vec3::splat(r), a.max(b) + Vec3::splat(r)),
            Solid::RoundBox(t, half, _) => {
                let reach = Vec3::splat(half.length());
                (t.translation - reach, t.translation + reach)
            }
        }
    }
}

/// The largest radius of a body's shapes (a box: its smallest half extent), 0 without shapes.
fn body_radius(h: &Humanoid, j: usize) -> f32 {
    h.joints()[j]
        .body
        .shapes
        .iter()
        .map(|s| match s.geometry {
            Geometry::Sphere { radius } | Geometry::Capsule { radius, .. } => radius,
            Geometry::Cuboid { half_extents } => half_extents.min_element(),
        })
        .fold(0.0, f32::max)
}

/// The collision shapes as solids.
fn shape_volumes(h: &Humanoid, world_from_body: &[Iso3]) -> Vec<Volume> {
    let mut out = Vec::new();
    for (j, joint) in h.joints().iter().enumerate() {
        for s in &joint.body.shapes {
            let w = world_from_body[j] * s.body_from_shape;
            let solid = match s.geometry {
                Geometry::Sphere { radius } => Solid::Sphere(w.translation, radius),
                Geometry::Capsule {
                    radius,
                    half_height,
                } => {
                    let axis = w.rotation * Vec3::Y * half_height;
                    Solid::Capsule(w.translation - axis, w.translation + axis, radius)
                }
                Geometry::Cuboid { half_extents } => {
                    let rho = BOX_ROUNDING.min(half_extents.min_element());
                    Solid::RoundBox(w, half_extents, rho)
                }
            };
            out.push(Volume { joint: j, solid });
        }
    }
    out
}

/// Whether `j` is one of a mirrored pair of siblings, which a girdle joins to their parent
/// instead of a bone.
fn girdled(h: &Humanoid, j: usize) -> bool {
    let m = h.mirror_of(j);
    m != j && h.joints()[m].parent == h.joints()[j].parent
}

/// The bones and girdles of the module docs.
fn bridge_volumes(h: &Humanoid, world_from_body: &[Iso3]) -> Vec<Volume> {
    let rest: Vec<Vec3> = world_from_body.iter().map(|w| w.translation).collect();
    let joints = h.joints();
    let children = |p: usize| -> Vec<usize> {
        (0..joints.len())
            .filter(|&c| joints[c].parent == Some(p))
            .collect()
    };
    let mut out = Vec::new();
    for (j, joint) in joints.iter().enumerate() {
        let Some(p) = joint.parent else { continue };
        if girdled(h, j) {
            continue;
        }
        let f = if children(j).len() >= 2 {
            TRUNK_BONE
        } else {
            LIMB_BONE
        };
        let r = f * body_radius(h, p).min(body_radius(h, j));
        if r > 0.0 && (rest[j] - rest[p]).length() > 1e-4 {
            let solid = Solid::Capsule(rest[p], rest[j], r);
            out.push(Volume { joint: p, solid });
        }
    }
    for p in 0..joints.len() {
        let kids = children(p);
        let pair = kids
            .iter()
            .find(|&&c| h.mirror_of(c) != c && kids.contains(&h.mirror_of(c)));
        let (Some(&a), r) = (pair, body_radius(h, p).min(GIRDLE_RADIUS)) else {
            continue;
        };
        let (pa, pb) = (rest[a], rest[h.mirror_of(a)]);
        let mid = (pa + pb) / 2.0;
        let half = (pb - pa) * (GIRDLE_SPAN / 2.0);
        if r > 0.0 {
            let solid = Solid::Capsule(mid - half, mid + half, r);
            out.push(Volume { joint: p, solid });
        }
    }
    out
}

/// The mannequin's volumes in a pose (see the module docs): the shapes, then the bones and
/// girdles.
pub(crate) fn volumes(h: &Humanoid, world_from_body: &[Iso3]) -> Vec<Volume> {
    let mut v = shape_volumes(h, world_from_body);
    v.extend(bridge_volumes(h, world_from_body));
    v
}

/// The blend radius of [`smooth_union`] (m): two volumes closer than this are joined by a
/// fillet, which adds at most a quarter of it to the surface.
pub(crate) const BLEND: f32 = 0.03;

/// Polynomial smooth minimum of two distances (Quilez): with `h = max(k - |a - b|, 0) / k`,
/// `smin(a, b) = min(a, b) - h^2 k / 4`; it equals `min` where the volumes are further apart
/// than `k`.
pub(crate) fn smooth_union(a: f32, b: f32, k: f32) -> f32 {
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k / 4.0
}

/// The skin's signed distance: the smooth union of every volume's, in order.
pub(crate) fn skin_distance(volumes: &[Volume], p: Vec3) -> f32 {
    volumes
        .iter()
        .map(|v| v.solid.distance(p))
        .fold(f32::INFINITY, |acc, d| {
            if acc.is_finite() {
                smooth_union(acc, d, BLEND)
            } else {
                d
            }
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_of_the_solids() {
        let s = Solid::Sphere(Vec3::ZERO, 1.0);
        assert!((s.distance(Vec3::new(2.0, 0.0, 0.0)) - 1.0).abs() < 1e-6);
        let c = Solid::Capsule(Vec3::ZERO, Vec3::Y, 0.5);
        assert!((c.distance(Vec3::new(1.0, 0.5, 0.0)) - 0.5).abs() < 1e-6);
        assert!((c.distance(Vec3::new(0.0, 2.0, 0.0)) - 0.5).abs() < 1e-6);
        let b = Solid::RoundBox(Iso3::IDENTITY, Vec3::new(1.0, 0.5, 0.5), 0.1);
        assert!((b.distance(Vec3::new(2.0, 0.0, 0.0)) - 1.0).abs() < 1e-6);
        assert!((b.distance(Vec3::ZERO) + 0.5).abs() < 1e-6);
        // smin is min far apart and below both where they meet.
        assert_eq!(smooth_union(0.0, 1.0, 0.03), 0.0);
        assert!((smooth_union(0.0, 0.0, 0.03) + 0.0075).abs() < 1e-6);
    }
}

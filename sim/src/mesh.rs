//! Triangle meshes of the collision shapes, for the asset file and for drawing.

use glam::Vec3;

use crate::humanoid::Geometry;

/// An indexed triangle mesh with per-vertex normals (counter-clockwise front faces).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions in the shape frame (m).
    pub positions: Vec<[f32; 3]>,
    /// Unit outward normals, one per vertex.
    pub normals: Vec<[f32; 3]>,
    /// Three indices per triangle.
    pub indices: Vec<u32>,
}

/// Segments around a sphere's or capsule's axis (of [`TriMesh::of`]).
const SEGMENTS: u32 = 20;
/// Rings from the equator to a pole (of [`TriMesh::of`]).
const RINGS: u32 = 8;

impl TriMesh {
    /// Tessellates a shape: spheres and capsules as latitude/longitude grids (the capsule's two
    /// hemispheres pulled apart by its segment along Y), boxes as 6 faces of 4 vertices.
    pub fn of(geometry: &Geometry) -> Self {
        Self::with_detail(geometry, SEGMENTS, RINGS)
    }

    /// [`TriMesh::of`] with `segments` around the axis and `rings` from the equator to each
    /// pole (at least 3 and 1): `2 segments (2 rings + 1)` triangles a capsule, `4 segments
    /// rings` a sphere. The viewer draws coarser meshes than the asset file holds.
    pub fn with_detail(geometry: &Geometry, segments: u32, rings: u32) -> Self {
        let (segments, rings) = (segments.max(3), rings.max(1));
        match *geometry {
            Geometry::Sphere { radius } => Self::capsule(radius, 0.0, segments, rings),
            Geometry::Capsule {
                radius,
                half_height,
            } => Self::capsule(radius, half_height, segments, rings),
            Geometry::Cuboid { half_extents } => Self::cuboid(half_extents),
        }
    }

    fn capsule(radius: f32, half_height: f32, segments: u32, rings: u32) -> Self {
        use std::f32::consts::{FRAC_PI_2, TAU};
        let mut m = TriMesh::default();
        // Latitudes from the top pole to the bottom pole; for a capsule the equator appears twice
        // (once per cap) so that the cylinder in between is a band of its own.
        let mut lats: Vec<(f32, f32)> = Vec::new(); // (latitude, y shift)
        for r in 0..=rings {
            lats.push((FRAC_PI_2 * (1.0 - r as f32 / rings as f32), half_height));
        }
        // A sphere needs the equator once.
        let first = if half_height > 0.0 { 0 } else { 1 };
        for r in first..=rings {
            lats.push((-FRAC_PI_2 * (r as f32 / rings as f32), -half_height));
        }
        for &(lat, shift) in &lats {
            for s in 0..=segments {
                let lon = TAU * s as f32 / segments as f32;
                let n = Vec3::new(lat.cos() * lon.cos(), lat.sin(), -lat.cos() * lon.sin());
                m.positions.push((n * radius + Vec3::Y * shift).to_array());
                m.normals.push(n.to_array());
            }
        }
        let row = segments + 1;
        for r in 0..(lats.len() as u32 - 1) {
            for s in 0..segments {
                let (a, b) = (r * row + s, (r + 1) * row + s);
                m.indices.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
            }
        }
        m
    }

    fn cuboid(h: Vec3) -> Self {
        let mut m = TriMesh::default();
        for axis in 0..3 {
            for sign in [1.0f32, -1.0] {
                let mut n = Vec3::ZERO;
                n[axis] = sign;
                // Two tangents u, v with u x v = n.
                let u = Vec3::from(match axis {
                    0 => [0.0, 1.0, 0.0],
                    1 => [0.0, 0.0, 1.0],
                    _ => [1.0, 0.0, 0.0],
                }) * sign;
                let v = n.cross(u);
                let base = m.positions.len() as u32;
                for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    m.positions.push(((n + u * a + v * b) * h).to_array());
                    m.normals.push(n.to_array());
                }
                m.indices
                    .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
            }
        }
        m
    }

    /// Component-wise minimum and maximum of the positions.
    pub fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for p in &self.positions {
            lo = lo.min(Vec3::from(*p));
            hi = hi.max(Vec3::from(*p));
        }
        (lo.to_array(), hi.to_array())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle's winding agrees with the outward normals.
    fn assert_outward(m: &TriMesh) {
        for t in m.indices.chunks(3) {
            let p = |i: u32| Vec3::from(m.positions[i as usize]);
            let face = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
            let n: Vec3 = t.iter().map(|&i| Vec3::from(m.normals[i as usize])).sum();
            assert!(
                face.length() < 1e-9 || face.dot(n) > 0.0,
                "inward triangle {t:?}"
            );
        }
    }

    #[test]
    fn meshes_face_outward_and_fit_their_shapes() {
        let shapes = [
            Geometry::Sphere { radius: 0.1 },
            Geometry::Capsule {
                radius: 0.05,
                half_height: 0.15,
            },
            Geometry::Cuboid {
                half_extents: Vec3::new(0.1, 0.02, 0.05),
            },
        ];
        for (g, detail) in shapes
            .into_iter()
            .flat_map(|g| [(g, None), (g, Some((12, 4)))])
        {
            let m = match detail {
                None => TriMesh::of(&g),
                Some((segments, rings)) => {
                    let m = TriMesh::with_detail(&g, segments, rings);
                    let triangles = match g {
                        Geometry::Sphere { .. } => 4 * segments * rings,
                        Geometry::Capsule { .. } => 2 * segments * (2 * rings + 1),
                        Geometry::Cuboid { .. } => 12,
                    };
                    assert_eq!(m.indices.len() as u32, 3 * triangles, "{g:?}");
                    m
                }
            };
            assert_outward(&m);
            let (lo, hi) = m.bounds();
            let expect = match g {
                Geometry::Sphere { radius } => Vec3::splat(radius),
                Geometry::Capsule {
                    radius,
                    half_height,
                } => Vec3::new(radius, radius + half_height, radius),
                Geometry::Cuboid { half_extents } => half_extents,
            };
            assert!(
                (Vec3::from(hi) - expect).abs().max_element() < 1e-6,
                "{g:?}"
            );
            assert!(
                (Vec3::from(lo) + expect).abs().max_element() < 1e-6,
                "{g:?}"
            );
        }
    }
}

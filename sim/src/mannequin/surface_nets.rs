//! Naive surface nets (Gibson 1998): the zero level set of a signed distance, sampled on a grid, as
//! a closed triangle mesh.
//!
//! One vertex per grid cell whose corners change sign, at the mean of the points where the
//! distance crosses zero along the cell's edges (linear interpolation), then pulled onto the
//! surface by two Newton steps `p <- p - d(p) grad d / |grad d|^2`, each kept inside its cell (so
//! that two cells' vertices never meet and fold the surface); one quad per grid edge that
//! changes sign, joining the four cells around it, wound so that its normal points from inside
//! to outside, split along its shorter diagonal. The grid is padded by two cells, so every
//! crossing edge has its four cells and the mesh is closed. Normals are `grad d` (central
//! differences), so they are smooth across the triangles.

use glam::Vec3;

use crate::mesh::TriMesh;

/// A sampled distance field over a box.
struct Grid {
    origin: Vec3,
    cell: f32,
    /// Points per axis.
    n: [usize; 3],
    values: Vec<f32>,
}

impl Grid {
    fn sample(lo: Vec3, hi: Vec3, cell: f32, d: &impl Fn(Vec3) -> f32) -> Self {
        let origin = lo - Vec3::splat(2.0 * cell);
        let span = hi - lo + Vec3::splat(4.0 * cell);
        let n = [0, 1, 2].map(|a| (span[a] / cell).ceil() as usize + 1);
        let mut values = Vec::with_capacity(n[0] * n[1] * n[2]);
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    values.push(d(origin + Vec3::new(i as f32, j as f32, k as f32) * cell));
                }
            }
        }
        Self {
            origin,
            cell,
            n,
            values,
        }
    }

    fn index(&self, p: [usize; 3]) -> usize {
        p[0] + self.n[0] * (p[1] + self.n[1] * p[2])
    }

    fn at(&self, p: [usize; 3]) -> f32 {
        self.values[self.index(p)]
    }

    fn point(&self, p: [usize; 3]) -> Vec3 {
        self.origin + Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) * self.cell
    }
}

/// Gradient of `d` at `p` by central differences of step `h`.
pub(crate) fn gradient(d: &impl Fn(Vec3) -> f32, p: Vec3, h: f32) -> Vec3 {
    Vec3::new(
        d(p + Vec3::X * h) - d(p - Vec3::X * h),
        d(p + Vec3::Y * h) - d(p - Vec3::Y * h),
        d(p + Vec3::Z * h) - d(p - Vec3::Z * h),
    ) / (2.0 * h)
}

/// The cell's vertex: the mean zero crossing of its 12 edges, `None` without a sign change.
fn cell_vertex(g: &Grid, c: [usize; 3]) -> Option<Vec3> {
    let corner = |b: usize| [c[0] + (b & 1), c[1] + ((b >> 1) & 1), c[2] + ((b >> 2) & 1)];
    let (mut sum, mut count) = (Vec3::ZERO, 0);
    for a in 0..8usize {
        for axis in 0..3 {
            let b = a | (1 << axis);
            if b == a {
                continue;
            }
            let (pa, pb) = (corner(a), corner(b));
            let (da, db) = (g.at(pa), g.at(pb));
            if (da < 0.0) != (db < 0.0) {
                let s = da / (da - db);
                sum += g.point(pa).lerp(g.point(pb), s);
                count += 1;
            }
        }
    }
    (count > 0).then(|| sum / count as f32)
}

/// The zero level set of `d` inside the box `lo..hi` (which must hold the whole surface) on a
/// grid of `cell` metres (see the module docs).
pub(crate) fn surface_nets(d: &impl Fn(Vec3) -> f32, lo: Vec3, hi: Vec3, cell: f32) -> TriMesh {
    let g = Grid::sample(lo, hi, cell, d);
    let cells = [g.n[0] - 1, g.n[1] - 1, g.n[2] - 1];
    let cell_index = |c: [usize; 3]| c[0] + cells[0] * (c[1] + cells[1] * c[2]);
    let mut vertex_of = vec![u32::MAX; cells[0] * cells[1] * cells[2]];
    let mut mesh = TriMesh::default();
    for k in 0..cells[2] {
        for j in 0..cells[1] {
            for i in 0..cells[0] {
                let Some(mut p) = cell_vertex(&g, [i, j, k]) else {
                    continue;
                };
                let lo = g.point([i, j, k]);
                for _ in 0..2 {
                    let n = gradient(d, p, cell * 0.05);
                    p -= n * d(p) / n.length_squared().max(1e-12);
                    p = p.clamp(lo, lo + Vec3::splat(cell));
                }
                let n = gradient(d, p, cell * 0.05).normalize_or(Vec3::Y);
                vertex_of[cell_index([i, j, k])] = mesh.positions.len() as u32;
                mesh.positions.push(p.to_array());
                mesh.normals.push(n.to_array());
            }
        }
    }
    for k in 1..cells[2] {
        for j in 1..cells[1] {
            for i in 1..cells[0] {
                quads_at(&g, &mut mesh, [i, j, k], |c| vertex_of[cell_index(c)]);
            }
        }
    }
    mesh
}

/// The quads of the three grid edges leaving point `p` in +x, +y, +z (module docs).
fn quads_at(g: &Grid, mesh: &mut TriMesh, p: [usize; 3], vertex: impl Fn([usize; 3]) -> u32) {
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        let mut q = p;
        q[a] += 1;
        if q[a] >= g.n[a] {
            continue;
        }
        let (d0, d1) = (g.at(p), g.at(q));
        if (d0 < 0.0) == (d1 < 0.0) {
            continue;
        }
        let shifted = |db: usize, dc: usize| {
            let mut s = p;
            s[b] -= db;
            s[c] -= dc;
            vertex(s)
        };
        // Counter-clockwise seen from +a (b x c = a): (-b,-c), (0,-c), (0,0), (-b,0).
        let mut quad = [shifted(1, 1), shifted(0, 1), shifted(0, 0), shifted(1, 0)];
        if quad.contains(&u32::MAX) {
            continue;
        }
        if d0 >= 0.0 {
            quad.reverse();
        }
        let at = |i: u32| Vec3::from(mesh.positions[i as usize]);
        let diagonal_02 = at(quad[0]).distance_squared(at(quad[2]));
        let diagonal_13 = at(quad[1]).distance_squared(at(quad[3]));
        let tris = if diagonal_02 <= diagonal_13 {
            [quad[0], quad[1], quad[2], quad[0], quad[2], quad[3]]
        } else {
            [quad[0], quad[1], quad[3], quad[1], quad[2], quad[3]]
        };
        mesh.indices.extend_from_slice(&tris);
    }
}

/// How many edges of `m` lack their reverse (0: closed and consistently wound).
#[cfg(test)]
pub(super) fn open_edges(m: &TriMesh) -> usize {
    let mut edges: std::collections::HashMap<(u32, u32), i32> = Default::default();
    for t in m.indices.chunks(3) {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
        }
    }
    edges.values().filter(|&&v| v != 0).count()
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn a_sphere_is_closed_round_and_outward() {
        let d = |p: Vec3| p.length() - 0.1;
        let m = surface_nets(&d, Vec3::splat(-0.1), Vec3::splat(0.1), 0.01);
        assert!(m.indices.len() / 3 > 500);
        assert_eq!(open_edges(&m), 0);
        for (p, n) in m.positions.iter().zip(&m.normals) {
            let p = Vec3::from(*p);
            assert!((p.length() - 0.1).abs() < 1e-4, "off the sphere: {p}");
            assert!(Vec3::from(*n).dot(p.normalize()) > 0.99);
        }
        // Outward winding: the signed volume is the sphere's.
        let volume: f32 = m
            .indices
            .chunks(3)
            .map(|t| {
                let v = |i: u32| Vec3::from(m.positions[i as usize]);
                v(t[0]).dot(v(t[1]).cross(v(t[2]))) / 6.0
            })
            .sum();
        let exact = 4.0 / 3.0 * std::f32::consts::PI * 1e-3;
        assert!((volume / exact - 1.0).abs() < 0.03, "volume {volume}");
    }
}

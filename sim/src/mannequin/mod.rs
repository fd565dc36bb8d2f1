//! The mannequin: a smooth skinned surface on the humanoid's own skeleton, for pictures and
//! exports (the physics keeps the collision shapes).
//!
//! Built in four stages, one file each: the pose it is built in ([`bind_pose`]: the rest pose
//! with the arms turned out from the thighs), the volumes it wraps there ([`volumes`]: the
//! shapes, a bone capsule per joint, girdles across mirrored pairs), their smooth union meshed by
//! surface nets ([`surface_nets`], cell [`CELL`]), and the skin weights ([`weights`]: at most 4
//! joints a vertex, from the distances to each body's volumes). Posed by linear blend skinning:
//!
//! `v' = sum_i w_i M_{j_i} v`, `M_j = world_from_body_j(pose) * body_from_world_j(bind)`,
//!
//! the same sum the viewer's vertex shader and a glTF viewer compute (`body_from_world_j(bind)`
//! are a glTF skin's inverse bind matrices).

pub mod bind_pose;
mod surface_nets;
mod volumes;
mod weights;

use glam::{Mat4, Vec3};

use crate::error::{Result, SimError};
use crate::fk::forward_kinematics;
use crate::humanoid::{Humanoid, Iso3};
use crate::mesh::TriMesh;
use crate::motion::Pose;

pub use weights::INFLUENCES;

/// The surface nets' grid cell (m); it gives the bundled humanoid about 17 k triangles.
pub(crate) const CELL: f32 = 0.015;
/// The viewer's coarser grid (m): about 3.6 k triangles, which a CPU renderer draws several
/// times a frame (a body per view); docs/decisions.md, "The mannequin".
pub const VIEW_CELL: f32 = 0.032;
/// The most triangles a mannequin may have.
pub(crate) const MAX_TRIANGLES: usize = 20_000;

/// A skinned mesh in its bind pose (positions and normals in that pose's world frame, the root
/// at the origin) with, per vertex, [`INFLUENCES`] joints and weights summing to 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Mannequin {
    /// The surface in the bind pose.
    pub mesh: TriMesh,
    /// Per vertex, the joints (humanoid joint indices) that move it.
    pub joints: Vec<[u16; INFLUENCES]>,
    /// Per vertex, their weights (unused slots 0).
    pub weights: Vec<[f32; INFLUENCES]>,
    /// Every body's `world_from_body` in the bind pose.
    pub bind: Vec<Iso3>,
}

impl Mannequin {
    /// The mannequin of `h` (module docs). Deterministic: the same humanoid gives the same
    /// mesh, bit for bit. Fails for a humanoid without shapes or one whose surface needs more
    /// than [`MAX_TRIANGLES`].
    pub fn build(h: &Humanoid) -> Result<Self> {
        Self::build_with_cell(h, CELL)
    }

    /// [`Mannequin::build`] on a grid of `cell` metres (coarser: fewer triangles, for a renderer
    /// that pays per triangle, [`VIEW_CELL`]).
    pub fn build_with_cell(h: &Humanoid, cell: f32) -> Result<Self> {
        let bind = forward_kinematics(h, &bind_pose::bind_pose(h));
        let vols = volumes::volumes(h, &bind);
        if vols.is_empty() {
            return Err(SimError::Invalid(
                "mannequin: the humanoid has no shapes".into(),
            ));
        }
        let (lo, hi) = vols.iter().map(|v| v.solid.bounds()).fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), (a, b)| (lo.min(a), hi.max(b)),
        );
        let d = |p: Vec3| volumes::skin_distance(&vols, p);
        let mesh = surface_nets::surface_nets(&d, lo, hi, cell.max(0.002));
        let triangles = mesh.indices.len() / 3;
        if triangles > MAX_TRIANGLES {
            return Err(SimError::Invalid(format!(
                "mannequin: {triangles} triangles, more than {MAX_TRIANGLES}"
            )));
        }
        let n = h.joints().len();
        let (joints, weights) = mesh
            .positions
            .iter()
            .map(|p| weights::skin_weights(&vols, n, Vec3::from(*p)))
            .unzip();
        Ok(Self {
            mesh,
            joints,
            weights,
            bind,
        })
    }

    /// The skinning matrices of a pose, `M_j = world_from_body_j(pose) * body_from_world_j(bind)`.
    pub fn skinning(&self, h: &Humanoid, pose: &Pose) -> Vec<Mat4> {
        forward_kinematics(h, pose)
            .iter()
            .zip(self.inverse_binds())
            .map(|(w, inv)| Mat4::from_rotation_translation(w.rotation, w.translation) * inv)
            .collect()
    }

    /// The inverse bind matrices of a glTF skin, `body_from_world_j(bind)`.
    pub fn inverse_binds(&self) -> Vec<Mat4> {
        self.bind
            .iter()
            .map(|w| {
                let b = w.inverse();
                Mat4::from_rotation_translation(b.rotation, b.translation)
            })
            .collect()
    }

    /// The vertices posed by `matrices` ([`Mannequin::skinning`]): `v' = sum_i w_i M_{j_i} v`.
    pub fn skinned(&self, matrices: &[Mat4]) -> Vec<Vec3> {
        self.mesh
            .positions
            .iter()
            .zip(self.joints.iter().zip(&self.weights))
            .map(|(p, (js, ws))| {
                let p = Vec3::from(*p);
                js.iter()
                    .zip(ws)
                    .filter(|(_, w)| **w > 0.0)
                    .map(|(&j, &w)| {
                        let m = matrices
                            .get(usize::from(j))
                            .copied()
                            .unwrap_or(Mat4::IDENTITY);
                        m.transform_point3(p) * w
                    })
                    .sum()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests;

//! Skin weights from distances to the bones' volumes.
//!
//! For a vertex `p` at rest and each joint `j` that carries volumes, `d_j = max(min_v d_v(p), 0)`
//! (the distance to the nearest of its volumes, [`super::volumes`]); the weights are
//! `w_j ∝ exp(-(d_j - min_k d_k) / sigma)` with `sigma` = [`FALLOFF`], the four largest kept,
//! those under [`MIN_WEIGHT`] of the sum dropped, and the rest normalised to sum to 1. A vertex
//! on one volume far from any other follows that body rigidly; within a few `sigma` of two
//! bodies' volumes (around a joint) it blends across them, so the skin bends instead of tearing.

use glam::Vec3;

use super::volumes::Volume;

/// The distance over which a second body's weight falls by `e` (m).
pub(crate) const FALLOFF: f32 = 0.01;
/// Weights below this fraction of the total are dropped.
pub(crate) const MIN_WEIGHT: f32 = 0.02;
/// Influences per vertex (glTF's `JOINTS_0`/`WEIGHTS_0`).
pub const INFLUENCES: usize = 4;

/// The joints and weights of a vertex at `p` (module docs); unused slots have weight 0 and
/// joint 0. `joints` is the humanoid's joint count.
pub(crate) fn skin_weights(
    volumes: &[Volume],
    joints: usize,
    p: Vec3,
) -> ([u16; INFLUENCES], [f32; INFLUENCES]) {
    let mut nearest = vec![f32::INFINITY; joints];
    for v in volumes {
        let d = v.solid.distance(p).max(0.0);
        nearest[v.joint] = nearest[v.joint].min(d);
    }
    let closest = nearest.iter().copied().fold(f32::INFINITY, f32::min);
    let mut ranked: Vec<(usize, f32)> = nearest
        .iter()
        .enumerate()
        .filter(|(_, d)| d.is_finite())
        .map(|(j, &d)| (j, (-(d - closest) / FALLOFF).exp()))
        .collect();
    // Largest first; ties by joint index, so the result does not depend on the sort.
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    ranked.truncate(INFLUENCES);
    let total: f32 = ranked.iter().map(|r| r.1).sum();
    ranked.retain(|r| r.1 >= MIN_WEIGHT * total);
    let kept: f32 = ranked.iter().map(|r| r.1).sum();
    let (mut ids, mut ws) = ([0u16; INFLUENCES], [0f32; INFLUENCES]);
    for (k, (j, w)) in ranked.into_iter().enumerate() {
        ids[k] = j as u16;
        ws[k] = w / kept;
    }
    (ids, ws)
}

#[cfg(test)]
mod tests {
    use super::super::volumes::Solid;
    use super::*;

    #[test]
    fn one_body_far_from_the_others_is_followed_alone_and_a_joint_blends() {
        let volumes = [
            Volume {
                joint: 0,
                solid: Solid::Capsule(Vec3::ZERO, Vec3::Y, 0.05),
            },
            Volume {
                joint: 2,
                solid: Solid::Capsule(Vec3::Y, Vec3::Y * 2.0, 0.05),
            },
        ];
        let (ids, ws) = skin_weights(&volumes, 3, Vec3::new(0.05, 0.3, 0.0));
        assert_eq!((ids[0], ws[0]), (0, 1.0));
        assert_eq!(ws[1..], [0.0; 3]);
        let (ids, ws) = skin_weights(&volumes, 3, Vec3::new(0.05, 1.0, 0.0));
        assert_eq!(ids[..2], [0, 2]);
        assert!((ws[0] - 0.5).abs() < 1e-6 && (ws[1] - 0.5).abs() < 1e-6);
        assert!((ws.iter().sum::<f32>() - 1.0).abs() < 1e-6);
    }
}

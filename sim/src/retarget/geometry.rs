//! The small vector helpers of the solver: aligning frames, safe directions, medians.

use glam::{DMat3, DQuat, DVec3};

/// The rotation `R` with `R a_l = a_w` exactly and `R b_l` as close to `b_w` as a rotation allows:
/// `R = F(a_w, b_w) F(a_l, b_l)^T`, `F` the Gram-Schmidt frame of the two vectors.
pub(super) fn align(a_l: DVec3, a_w: DVec3, b_l: DVec3, b_w: DVec3) -> DQuat {
    DQuat::from_mat3(&(frame(a_w, b_w) * frame(a_l, b_l).transpose())).normalize()
}

/// The orthonormal frame with `a` as first axis and `b`'s part perpendicular to it as second.
fn frame(a: DVec3, b: DVec3) -> DMat3 {
    let x = a.normalize();
    let y = (b - x * b.dot(x))
        .try_normalize()
        .unwrap_or_else(|| x.any_orthonormal_vector());
    DMat3::from_cols(x, y, x.cross(y))
}

/// `v` normalised, or `fallback` where `v` has no length.
pub(super) fn dir(v: DVec3, fallback: DVec3) -> DVec3 {
    v.try_normalize().unwrap_or(fallback)
}

/// The part of `v` perpendicular to unit `d`.
pub(super) fn perp(v: DVec3, d: DVec3) -> DVec3 {
    v - d * v.dot(d)
}

pub(super) fn dv(v: glam::Vec3) -> DVec3 {
    v.as_dvec3()
}

/// The upper median (the element at `len / 2` once sorted); 0 for no values.
pub(super) fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

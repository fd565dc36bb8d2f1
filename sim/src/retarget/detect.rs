//! What the file does not say: which way is up, the length unit, the leg scale.

use glam::DVec3;

use super::geometry::median;
use super::source_points::{ANKLE, HIP, KNEE, NECK, Points, SIDE};
use super::targets::Targets;
use super::{Units, UpAxis};
use crate::humanoid::Humanoid;

/// The neck's place relative to the ankles' midpoint.
fn rise(p: &Points) -> DVec3 {
    p[NECK] - (p[SIDE[0] + ANKLE] + p[SIDE[1] + ANKLE]) * 0.5
}

/// Up: the axis (Y or Z) along which the neck sits above the ankles on average over the frames.
pub(super) fn detect_up(raw: &[Points]) -> Result<UpAxis, String> {
    let mean = raw.iter().map(rise).sum::<DVec3>() / raw.len() as f64;
    let a = mean.abs();
    if a.y >= a.x && a.y >= a.z && mean.y > 0.0 {
        Ok(UpAxis::Y)
    } else if a.z >= a.x && a.z >= a.y && mean.z > 0.0 {
        Ok(UpAxis::Z)
    } else {
        Err(format!(
            "cannot tell which way is up (the neck is at {:.3?} from the ankles on average): give --up y or z",
            mean.to_array()
        ))
    }
}

/// The body's height in file units: 1.254 (the humanoid's ratio) x the median neck height
/// above the ankles.
pub(super) fn body_height(raw: &[Points], up: UpAxis) -> f64 {
    1.254 * median(raw.iter().map(|p| up.to_y_up(rise(p)).y).collect())
}

/// The unit for which the body is 0.5-3 m tall (metres, centimetres or millimetres).
pub(super) fn detect_units(height_raw: f64) -> Result<Units, String> {
    if (0.5..=3.0).contains(&height_raw) {
        Ok(Units::M)
    } else if (50.0..=300.0).contains(&height_raw) {
        Ok(Units::Cm)
    } else if (500.0..=3000.0).contains(&height_raw) {
        Ok(Units::Mm)
    } else {
        Err(format!(
            "cannot tell the units from a body height of {height_raw:.3}: give --units cm or m"
        ))
    }
}

/// The points brought to metres (`s` metres per unit) and +Y up.
pub(super) fn to_metres_y_up(mut pos: Vec<Points>, up: UpAxis, s: f64) -> Vec<Points> {
    for q in pos.iter_mut().flatten() {
        *q = up.to_y_up(*q) * s;
    }
    pos
}

/// The leg scale: the humanoid's thigh + shin over the source's median (both sides' mean).
pub(super) fn leg_scale(h: &Humanoid, targets: &Targets, pos: &[Points]) -> Result<f64, String> {
    let joints = h.joints();
    let h_leg = targets
        .limbs
        .iter()
        .map(|l| f64::from(joints[l[1]].offset.length() + joints[l[2]].offset.length()))
        .sum::<f64>()
        / 2.0;
    let src_leg = median(
        pos.iter()
            .map(|p| {
                SIDE.iter()
                    .map(|&b| {
                        (p[b + KNEE] - p[b + HIP]).length() + (p[b + ANKLE] - p[b + KNEE]).length()
                    })
                    .sum::<f64>()
                    / 2.0
            })
            .collect(),
    );
    if src_leg < 1e-3 {
        return Err("the source's legs have no length".into());
    }
    Ok(h_leg / src_leg)
}

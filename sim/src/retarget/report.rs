//! How well the feet were carried over: the source's and the retargeted foot points, and their
//! foot slide.

use glam::DVec3;

use super::source_points::{ANKLE, Points, SIDE, SLOTS, TOE};
use super::targets::Targets;
use crate::fk::forward_kinematics;
use crate::humanoid::Humanoid;
use crate::motion::Motion;

/// Per frame and foot, the source's foot joints (ankle, toe where there is one), scaled by the
/// leg scale.
pub(super) fn source_feet(pos: &[Points], has: &[bool; SLOTS], scale: f64) -> Vec<[Vec<DVec3>; 2]> {
    pos.iter()
        .map(|p| {
            [0, 1].map(|side| {
                let b = SIDE[side];
                let mut v = vec![p[b + ANKLE] * scale];
                if has[b + TOE] {
                    v.push(p[b + TOE] * scale);
                }
                v
            })
        })
        .collect()
}

/// The same points on the retargeted motion: its ankles, and a toe at the source's (scaled)
/// ankle-to-toe offset from each.
pub(super) fn retargeted_feet(
    h: &Humanoid,
    targets: &Targets,
    motion: &Motion,
    pos: &[Points],
    has: &[bool; SLOTS],
    scale: f64,
) -> Vec<[Vec<DVec3>; 2]> {
    motion
        .frames
        .iter()
        .zip(pos)
        .map(|(f, p)| {
            let w = forward_kinematics(h, f);
            [0, 1].map(|side| {
                let b = SIDE[side];
                let ankle = w[targets.limbs[side][2]].translation.as_dvec3();
                let mut v = vec![ankle];
                if has[b + TOE] {
                    v.push(ankle + (p[b + TOE] - p[b + ANKLE]) * scale);
                }
                v
            })
        })
        .collect()
}

/// Foot slide of foot points (per frame, per foot, a few points; metres, +Y up), in mm per frame:
/// a foot is in contact in a frame when its lowest point is within 3 cm of the ground (the 2nd
/// percentile of all frames' lowest foot points); per frame pair, the mean over the feet in
/// contact in both of the horizontal displacement of the point that was lowest; the mean over
/// frame pairs (0 for pairs without contact), like the skate metric.
pub(super) fn foot_slide_mm(feet: &[[Vec<DVec3>; 2]]) -> f64 {
    let lowest = |pts: &Vec<DVec3>| {
        pts.iter()
            .enumerate()
            .min_by(|a, b| a.1.y.total_cmp(&b.1.y))
            .map(|(i, p)| (i, *p))
    };
    let mut all: Vec<f64> = feet
        .iter()
        .flat_map(|f| f.iter().filter_map(lowest).map(|l| l.1.y))
        .collect();
    if all.is_empty() || feet.len() < 2 {
        return 0.0;
    }
    all.sort_by(f64::total_cmp);
    let ground = all[all.len() / 50];
    let mut total = 0.0;
    for w in feet.windows(2) {
        let mut sum = 0.0;
        let mut count = 0;
        for (before, after) in w[0].iter().zip(&w[1]) {
            let (Some((i, a)), Some((_, b))) = (lowest(before), lowest(after)) else {
                continue;
            };
            if a.y - ground < 0.03 && b.y - ground < 0.03 {
                let d = after[i] - a;
                sum += DVec3::new(d.x, 0.0, d.z).length();
                count += 1;
            }
        }
        if count > 0 {
            total += sum / f64::from(count);
        }
    }
    total / (feet.len() - 1) as f64 * 1000.0
}

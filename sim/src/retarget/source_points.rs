//! The source's points that the solver uses (slots), at the output frame rate.

use glam::DVec3;

use super::RETARGET_FPS;
use super::map::ResolvedMap;
use crate::formats::bvh_source::SourceMotion;

// Slots of the source points the solver uses.
pub(super) const ROOT: usize = 0;
pub(super) const CHEST: usize = 1;
pub(super) const NECK: usize = 2;
pub(super) const HEAD: usize = 3;
/// Per side: hip, knee, ankle, toe, shoulder, elbow, hand (right at 4.., left at 11..).
pub(super) const HIP: usize = 0;
pub(super) const KNEE: usize = 1;
pub(super) const ANKLE: usize = 2;
pub(super) const TOE: usize = 3;
pub(super) const SHOULDER: usize = 4;
pub(super) const ELBOW: usize = 5;
pub(super) const HAND: usize = 6;
pub(super) const SIDE: [usize; 2] = [4, 11];
pub(super) const SLOTS: usize = 18;

/// One frame's points, one per slot.
pub(super) type Points = [DVec3; SLOTS];

/// The child of source joint `j` with the longest rest offset (a toe, a hand, a head), if any.
fn farthest_child(src: &SourceMotion, j: usize) -> Option<usize> {
    src.children(j)
        .filter(|&c| src.joints[c].offset.length() > 1e-9)
        .max_by(|&a, &b| {
            src.joints[a]
                .offset
                .length()
                .total_cmp(&src.joints[b].offset.length())
        })
}

/// The source joint index of each slot (None where the file has nothing for it).
pub(super) fn slot_joints(src: &SourceMotion, m: &ResolvedMap) -> [Option<usize>; SLOTS] {
    let mut s = [None; SLOTS];
    s[ROOT] = m.at("root");
    s[CHEST] = m.at("chest");
    s[NECK] = m.at("neck");
    s[HEAD] = m.last("neck").and_then(|n| farthest_child(src, n));
    for (side, base) in ["right", "left"].iter().zip(SIDE) {
        s[base + HIP] = m.at(&format!("{side}_hip"));
        s[base + KNEE] = m.at(&format!("{side}_knee"));
        s[base + ANKLE] = m.at(&format!("{side}_ankle"));
        s[base + TOE] = s[base + ANKLE].and_then(|a| farthest_child(src, a));
        s[base + SHOULDER] = m.at(&format!("{side}_shoulder"));
        s[base + ELBOW] = m.at(&format!("{side}_elbow"));
        s[base + HAND] = m
            .at(&format!("{side}_wrist"))
            .or_else(|| s[base + ELBOW].and_then(|e| farthest_child(src, e)));
    }
    s
}

/// The slots' world positions at the output times (`RETARGET_FPS`), in file units and axes:
/// source frames interpolated linearly, each source frame's kinematics computed once.
pub(super) fn resample(src: &SourceMotion, slots: &[Option<usize>; SLOTS]) -> Vec<Points> {
    let duration = (src.frames - 1) as f64 * src.frame_time;
    let n = (duration * RETARGET_FPS + 0.05).floor() as usize + 1;
    let mut raw: Vec<Points> = Vec::with_capacity(n);
    let pick = |f: usize| {
        let w = src.world_positions(f);
        let mut p = [DVec3::ZERO; SLOTS];
        for (k, s) in slots.iter().enumerate() {
            if let Some(i) = s {
                p[k] = w[*i];
            }
        }
        p
    };
    let mut cache: Option<(usize, Points, Points)> = None;
    for k in 0..n {
        let x = k as f64 / RETARGET_FPS * src.fps();
        let i = (x.floor() as usize).min(src.frames - 1);
        let j = (i + 1).min(src.frames - 1);
        let a = x - i as f64;
        let (pi, pj) = match cache {
            Some((ci, pi, pj)) if ci == i => (pi, pj),
            _ => {
                let pi = pick(i);
                let pj = if j == i { pi } else { pick(j) };
                cache = Some((i, pi, pj));
                (pi, pj)
            }
        };
        let mut p = [DVec3::ZERO; SLOTS];
        for s in 0..SLOTS {
            p[s] = pi[s].lerp(pj[s], a.clamp(0.0, 1.0));
        }
        raw.push(p);
    }
    raw
}

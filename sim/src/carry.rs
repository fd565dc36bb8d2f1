//! The legs carry the root: a generated motion's planar root velocity replaced by the one its
//! standing feet imply, so that a body cannot move faster than its legs step (the glide of
//! [`crate::physics::glide`]).
//!
//! The codec's features are redundant: the root's planar velocity (features 1, 2) is given beside
//! the legs' rotations, and a denoiser trained on a plain MSE does not tie the two. Here the
//! velocity is read off the legs instead, per frame pair `(t, t+1)`:
//!
//! - the **standing legs** `S_t`: where the motion carries contact labels (a codec-2 model's), the
//!   legs with a sole point labelled standing at `t`; otherwise the leg whose lowest sole point is
//!   lowest, if below [`CarrySettings::stand_height`], and with it every other leg as low whose
//!   foot moves with it (`|s_j - s_anchor| fps <` [`CarrySettings::stand_speed`]);
//! - with `s_i` the horizontal displacement from `t` to `t+1` of leg `i`'s lowest sole point as a
//!   material point of its foot, the root's planar displacement becomes
//!   `d'_t = d_t - mean_{i in S_t} s_i`: the standing feet do not slide;
//! - with no leg standing the body is in flight and keeps the horizontal velocity it had,
//!   `d'_t = mean` of the last [`CarrySettings::coast_frames`] carried displacements (a ballistic
//!   body's horizontal velocity is constant); before any stance, `d'_t = d_t`;
//! - a body not on its feet (pelvis less than [`CarrySettings::upright`] leg lengths above its
//!   lowest foot, or another joint less than [`CarrySettings::others_above`]: a crawl, a roll, a
//!   cartwheel, kneeling, lying) keeps `d'_t = d_t`: hands, knees or back carry it.
//!
//! The new features are `v'_t = R_y(-h_t) d'_t fps` (the codec's, [`crate::codec`]); the height,
//! heading rate, tilt, joints and contact labels are unchanged, and so is every pose relative to
//! its root. This is the kinematic half of foot-skate clean-up (Kovar et al. 2002) applied to the
//! root rather than to the legs: the legs are what the model drew, the root goes where they take
//! it.

use glam::{Quat, Vec3};

use crate::codec::{Features, Placement, decode};
use crate::contact::{POINTS_PER_FOOT, sole_points};
use crate::error::Result;
use crate::fk::forward_kinematics;
use crate::humanoid::{Humanoid, Iso3};
use crate::legs::legs;
use crate::motion::{Motion, heading_of};

/// How [`carry_root`] decides which legs stand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarrySettings {
    /// A leg stands (without contact labels) when its lowest sole point is below this (m).
    pub stand_height: f32,
    /// ... and, beside the lowest leg, when its foot moves with that one's slower than this (m/s).
    pub stand_speed: f32,
    /// The body is on its feet when its pelvis is this many leg lengths above its lowest foot...
    pub upright: f32,
    /// ... and every other joint (hands, knees, head) this many.
    pub others_above: f32,
    /// A flight keeps the mean of this many last carried displacements.
    pub coast_frames: usize,
}

impl Default for CarrySettings {
    fn default() -> Self {
        Self {
            stand_height: 0.05,
            stand_speed: 0.5,
            upright: 0.5,
            others_above: 0.25,
            coast_frames: 3,
        }
    }
}

/// What [`carry_root`] did, over the frame pairs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CarryReport {
    /// Pairs with a leg standing (the root carried by it).
    pub stance_pairs: usize,
    /// Pairs in flight (the root coasting).
    pub flight_pairs: usize,
    /// Pairs not on the feet, or before any stance (the model's velocity kept).
    pub kept_pairs: usize,
    /// Mean planar root speed before and after (m/s).
    pub speed_before: f32,
    /// See `speed_before`.
    pub speed_after: f32,
}

/// One frame's feet: each leg's lowest sole point (world) and where that body point is at the
/// next frame; the pelvis's height above the lowest foot, and the lowest other joint's.
struct Feet {
    lows: Vec<Vec3>,
    nexts: Vec<Vec3>,
    clearance: f32,
    others_clearance: f32,
}

/// `features` (of a codec 1 or 2 model, de-normalised) with their planar root velocity carried by
/// the legs (see the module docs); fails as [`decode`] does.
pub fn carry_root(
    h: &Humanoid,
    features: &Features,
    settings: &CarrySettings,
) -> Result<(Features, CarryReport)> {
    let motion = decode(h, features, Placement::default())?;
    let Some(leg_length) = legs(h).first().map(|l| l.length(h)) else {
        return Ok((features.clone(), CarryReport::default()));
    };
    let feet = feet_of(h, &motion);
    let n = motion.frames.len();
    let mut out = features.clone();
    let mut carrier = Carrier {
        settings,
        leg_length,
        recent: Vec::new(),
        report: CarryReport::default(),
    };
    let (mut before, mut after) = (0.0f64, 0.0f64);
    for (t, w) in motion.frames.windows(2).enumerate() {
        let d = planar(w[1].root_pos - w[0].root_pos);
        let carried = carrier.pair(&motion, &feet[t], t, d);
        before += f64::from(d.length() * motion.fps);
        after += f64::from(carried.unwrap_or(d).length() * motion.fps);
        let Some(carried) = carried else {
            continue;
        };
        let unturn = Quat::from_rotation_y(-heading_of(w[0].root_rot));
        let v = unturn * (carried * motion.fps);
        set_velocity(&mut out, t, v);
        if t + 2 == n {
            // The last frame repeats the velocity of the one before it (the codec's rule).
            set_velocity(&mut out, t + 1, v);
        }
    }
    let mut report = carrier.report;
    let pairs = n.saturating_sub(1).max(1) as f64;
    report.speed_before = (before / pairs) as f32;
    report.speed_after = (after / pairs) as f32;
    Ok((out, report))
}

/// The frame pairs' carried displacements, in order.
struct Carrier<'a> {
    settings: &'a CarrySettings,
    leg_length: f32,
    /// The last carried displacements of a stance, for a flight to keep.
    recent: Vec<Vec3>,
    report: CarryReport,
}

impl Carrier<'_> {
    /// The carried displacement of pair `(t, t+1)` whose model displacement is `d`: `d - slip`
    /// standing, the recent mean in flight; `None` (the model's own numbers kept) off the feet
    /// or before any stance.
    fn pair(&mut self, motion: &Motion, feet: &Feet, t: usize, d: Vec3) -> Option<Vec3> {
        let s = self.settings;
        let on_feet = feet.clearance >= s.upright * self.leg_length
            && feet.others_clearance >= s.others_above * self.leg_length;
        let carried = if !on_feet {
            self.recent.clear();
            None
        } else if let Some(slip) = standing_slip(motion, feet, t, s) {
            self.report.stance_pairs += 1;
            self.recent.push(d - slip);
            if self.recent.len() > s.coast_frames.max(1) {
                self.recent.remove(0);
            }
            Some(d - slip)
        } else if self.recent.is_empty() {
            None
        } else {
            self.report.flight_pairs += 1;
            Some(self.recent.iter().sum::<Vec3>() / self.recent.len() as f32)
        };
        if carried.is_none() {
            self.report.kept_pairs += 1;
        }
        carried
    }
}

/// The mean slip `mean_{i in S_t} s_i` of the legs standing from `t` to `t+1`, `None` when none
/// stands.
fn standing_slip(motion: &Motion, feet: &Feet, t: usize, s: &CarrySettings) -> Option<Vec3> {
    let slips: Vec<Vec3> = feet
        .lows
        .iter()
        .zip(&feet.nexts)
        .map(|(a, b)| planar(*b - *a))
        .collect();
    let standing: Vec<usize> = match motion.meta.contacts.as_ref().filter(|c| c.points > 0) {
        Some(c) => (0..feet.lows.len())
            .filter(|&i| {
                c.frame(t)
                    .iter()
                    .skip(i * POINTS_PER_FOOT)
                    .take(POINTS_PER_FOOT)
                    .any(|&b| b)
            })
            .collect(),
        None => {
            let anchor =
                (0..feet.lows.len()).min_by(|&a, &b| feet.lows[a].y.total_cmp(&feet.lows[b].y))?;
            if feet.lows[anchor].y >= s.stand_height {
                return None;
            }
            (0..feet.lows.len())
                .filter(|&j| {
                    j == anchor
                        || (feet.lows[j].y < s.stand_height
                            && (slips[j] - slips[anchor]).length() * motion.fps < s.stand_speed)
                })
                .collect()
        }
    };
    (!standing.is_empty())
        .then(|| standing.iter().map(|&i| slips[i]).sum::<Vec3>() / standing.len() as f32)
}

/// Every frame's [`Feet`]; the last frame's next points are its own.
fn feet_of(h: &Humanoid, motion: &Motion) -> Vec<Feet> {
    let points = sole_points(h);
    let worlds: Vec<Vec<Iso3>> = motion
        .frames
        .iter()
        .map(|f| forward_kinematics(h, f))
        .collect();
    let at = |t: usize, k: usize| worlds[t][points[k].joint].transform_point(points[k].body_point);
    let others = not_feet(h);
    (0..motion.frames.len())
        .map(|t| {
            let next = (t + 1).min(motion.frames.len() - 1);
            let lowest_of_leg = |first: usize| {
                (first..first + POINTS_PER_FOOT)
                    .min_by(|&a, &b| at(t, a).y.total_cmp(&at(t, b).y))
                    .unwrap_or(first)
            };
            let ks: Vec<usize> = (0..points.len())
                .step_by(POINTS_PER_FOOT)
                .map(lowest_of_leg)
                .collect();
            let lows: Vec<Vec3> = ks.iter().map(|&k| at(t, k)).collect();
            let nexts: Vec<Vec3> = ks.iter().map(|&k| at(next, k)).collect();
            let lowest = lows.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
            let lowest_other = others
                .iter()
                .map(|&j| worlds[t][j].translation.y)
                .fold(f32::INFINITY, f32::min);
            Feet {
                lows,
                nexts,
                clearance: motion.frames[t].root_pos.y - lowest,
                others_clearance: lowest_other - lowest,
            }
        })
        .collect()
}

/// The joints that are neither an ankle nor below one, the root's excepted: what else may carry
/// the body (hands, elbows, knees, the head).
fn not_feet(h: &Humanoid) -> Vec<usize> {
    let mut in_a_foot = vec![false; h.joints().len()];
    for leg in legs(h) {
        for (f, inside) in in_a_foot.iter_mut().zip(h.subtree(leg.ankle)) {
            *f |= inside;
        }
    }
    (1..h.joints().len()).filter(|&j| !in_a_foot[j]).collect()
}

fn planar(v: Vec3) -> Vec3 {
    Vec3::new(v.x, 0.0, v.z)
}

/// Writes frame `t`'s planar root velocity features (1: forward, 2: right).
fn set_velocity(f: &mut Features, t: usize, v: Vec3) {
    let row = t * f.dim;
    f.data[row + 1] = v.x;
    f.data[row + 2] = v.z;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::encode;
    use crate::physics::glide::glide;
    use crate::physics::test_support::{humanoid, root, walk};

    /// `m` carried, its stance read off its feet (without the contact labels that encoding
    /// computes).
    fn carried(h: &Humanoid, m: &Motion) -> (Motion, CarryReport) {
        let (f, start) = encode(h, m).expect("encode");
        let f = without_labels(h, f);
        let (c, report) = carry_root(h, &f, &CarrySettings::default()).expect("carry");
        (decode(h, &c, start).expect("decode"), report)
    }

    fn path_speed(m: &Motion) -> f32 {
        let d: f32 = m
            .frames
            .windows(2)
            .map(|w| planar(w[1].root_pos - w[0].root_pos).length())
            .sum();
        d * m.fps / (m.frames.len() - 1) as f32
    }

    /// Codec-1 features: without the contact labels.
    fn without_labels(h: &Humanoid, mut f: Features) -> Features {
        let v1 = crate::codec::feature_dim_v1(h);
        f.data = f
            .data
            .chunks(f.dim)
            .flat_map(|r| r[..v1].to_vec())
            .collect();
        f.dim = v1;
        f
    }

    #[test]
    fn a_real_walk_keeps_its_path() {
        let h = humanoid();
        let real = walk(&h);
        let (c, report) = carried(&h, &real);
        assert!(report.stance_pairs > real.frames.len() / 2, "{report:?}");
        let (a, b) = (path_speed(&real), path_speed(&c));
        assert!((b / a - 1.0).abs() < 0.1, "speed {a} -> {b}");
        let last = |m: &Motion| m.frames.last().map_or(Vec3::ZERO, |f| f.root_pos);
        let apart = planar(last(&c) - last(&real)).length();
        let walked = a * real.frames.len() as f32 / real.fps;
        assert!(apart < 0.15 * walked, "{apart} m apart after {walked} m");
    }

    #[test]
    fn a_gliding_walk_is_carried_at_its_legs_speed() {
        let h = humanoid();
        let real = walk(&h);
        // The root pushed forward 1 m/s more than its legs step: both feet slide with it.
        let mut pushed = real.clone();
        for (t, f) in pushed.frames.iter_mut().enumerate() {
            f.root_pos.x += t as f32 / real.fps;
        }
        let slid = glide(&h, &pushed).glide_mm.unwrap_or(f32::NAN);
        let (c, _) = carried(&h, &pushed);
        let now = glide(&h, &c).glide_mm.unwrap_or(f32::NAN);
        let real_glide = glide(&h, &real).glide_mm.unwrap_or(f32::NAN);
        assert!(
            slid > 25.0 && now < real_glide + 1.5,
            "glide {slid} -> {now} (real {real_glide})"
        );
        let (a, b) = (path_speed(&real), path_speed(&c));
        assert!(
            (b / a - 1.0).abs() < 0.1,
            "carried at {b} m/s, the legs step {a}"
        );
    }

    #[test]
    fn a_body_standing_still_does_not_drift() {
        let h = humanoid();
        let mut still = walk(&h);
        let first = still.frames[0].clone();
        for (t, f) in still.frames.iter_mut().enumerate() {
            *f = first.clone();
            f.root_pos.z += 0.5 * t as f32 / still.fps;
        }
        let (c, report) = carried(&h, &still);
        assert_eq!(report.stance_pairs, still.frames.len() - 1);
        let drift = planar(c.frames[c.frames.len() - 1].root_pos - c.frames[0].root_pos);
        assert!(drift.length() < 1e-3, "drifted {drift}");
    }

    #[test]
    fn a_flight_coasts_and_a_crawl_keeps_its_velocity() {
        let h = humanoid();
        let read = |name: &str| {
            crate::formats::read_motion(&root().join(format!("assets/clips/{name}.json")), &h)
                .expect("clip")
                .motion
        };
        // The run's flights: the body keeps its last stance velocity, so the path stays near the
        // captured one.
        let run = read("run");
        let (c, report) = carried(&h, &run);
        assert!(
            report.flight_pairs > 0 && report.stance_pairs > 0,
            "{report:?}"
        );
        let (a, b) = (path_speed(&run), path_speed(&c));
        assert!((b / a - 1.0).abs() < 0.15, "run {a} -> {b} m/s");
        // A crawl is carried by hands and knees: nothing changes.
        let crawl = read("crawl");
        let (c, report) = carried(&h, &crawl);
        assert!(
            report.kept_pairs > crawl.frames.len() * 9 / 10,
            "{report:?}"
        );
        let n = crawl.frames.len() - 1;
        let moved = planar(c.frames[n].root_pos - crawl.frames[n].root_pos);
        assert!(moved.length() < 0.05, "the crawl moved {moved}");
    }

    #[test]
    fn a_cartwheel_on_its_hands_keeps_its_velocity() {
        let h = humanoid();
        let wheel = crate::formats::read_motion(&root().join("assets/clips/cartwheel.json"), &h)
            .expect("clip")
            .motion;
        // The frames where a hand is near the ground are off the feet: the model's velocity kept.
        let (_, report) = carried(&h, &wheel);
        let others = CarrySettings {
            others_above: 0.0,
            ..Default::default()
        };
        let (f, _) = encode(&h, &wheel).expect("encode");
        let (_, feet_only) = carry_root(&h, &without_labels(&h, f), &others).expect("carry");
        assert!(
            report.kept_pairs > feet_only.kept_pairs + wheel.frames.len() / 10,
            "{report:?}"
        );
    }

    #[test]
    fn contact_labels_decide_which_legs_stand() {
        let h = humanoid();
        let real = walk(&h);
        let (f, _) = encode(&h, &real).expect("encode");
        // Every label off: no leg stands, and the body keeps the model's velocity throughout.
        let mut off = f.clone();
        let first = crate::codec::feature_dim_v1(&h);
        for row in off.data.chunks_mut(off.dim) {
            row[first..].iter_mut().for_each(|c| *c = 0.0);
        }
        let (c, report) = carry_root(&h, &off, &CarrySettings::default()).expect("carry");
        assert_eq!(report.kept_pairs, real.frames.len() - 1, "{report:?}");
        let most = c
            .data
            .iter()
            .zip(&off.data)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert_eq!(most, 0.0, "changed by {most}");
        // The labels the walk's kinematics give: the path kept, as without labels.
        let (c, report) = carry_root(&h, &f, &CarrySettings::default()).expect("carry");
        assert!(report.stance_pairs > real.frames.len() / 2, "{report:?}");
        let c = decode(&h, &c, Placement::of(&real.frames[0])).expect("decode");
        let (a, b) = (path_speed(&real), path_speed(&c));
        assert!((b / a - 1.0).abs() < 0.1, "speed {a} -> {b}");
    }
}

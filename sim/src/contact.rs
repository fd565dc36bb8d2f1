//! Foot contact labels: which part of which foot stands on the ground in each frame of a motion.
//!
//! Every leg ([`crate::legs`]) has two sole points, fixed in its foot's body: the **heel** and the
//! **toe**, the bottom corners of the foot's box at its two ends along its length (for a foot
//! without a box, both are the foot's lowest point at rest). A point is in contact in frame `t`
//! when it is low and slow, as HumanML3D's four contact bits are:
//!
//! `c_t = [y_t < CONTACT_HEIGHT] and [|(p_{t+1} - p_t)_xz| fps < CONTACT_SPEED]`,
//!
//! `p_t` the point's world position, the last frame taking the velocity of the one before. The
//! thresholds were chosen on the data set's own kinematics (`docs/decisions.md`): real stance
//! feet sit within 2 cm of the ground and slide 2-4 mm a frame, swing feet rise and move at 1-4
//! m/s. The codec ([`crate::codec`]) carries the labels as features, so that the denoiser predicts
//! them, and foot planting plants where they say a foot stands.

use glam::Vec3;

use crate::fk::{forward_kinematics, lowest_point};
pub use crate::foot_contacts::{FootContacts, POINTS_PER_FOOT};
use crate::humanoid::{Humanoid, Iso3};
use crate::legs::{Leg, legs};
use crate::motion::{Motion, Pose};

/// A sole point in contact is lower than this above the ground (m).
pub(crate) const CONTACT_HEIGHT: f32 = 0.05;
/// ... and slides slower than this horizontally (m/s).
pub(crate) const CONTACT_SPEED: f32 = 0.5;

/// A sole point of a foot: the ankle joint whose body carries it and where it is in that body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolePoint {
    /// The ankle joint (its body is the foot).
    pub joint: usize,
    /// The point in the foot's body frame (m).
    pub body_point: Vec3,
    /// `heel` or `toe`.
    pub part: &'static str,
}

/// The sole points of every leg, in leg order (the legs in joint order), heel then toe.
pub fn sole_points(h: &Humanoid) -> Vec<SolePoint> {
    legs(h)
        .iter()
        .flat_map(|leg| {
            let [heel, toe] = heel_and_toe(h, leg);
            [
                SolePoint {
                    joint: leg.ankle,
                    body_point: heel,
                    part: "heel",
                },
                SolePoint {
                    joint: leg.ankle,
                    body_point: toe,
                    part: "toe",
                },
            ]
        })
        .collect()
}

/// The heel and toe of `leg`'s foot: the middles of its sole's short edges
/// ([`crate::legs::Sole`]). Without a box, both are the foot body's lowest point at rest.
fn heel_and_toe(h: &Humanoid, leg: &Leg) -> [Vec3; 2] {
    if let Some(s) = leg.sole {
        return [
            s.center - s.along * s.half_length,
            s.center + s.along * s.half_length,
        ];
    }
    let lowest = h.joints()[leg.ankle]
        .body
        .shapes
        .iter()
        .map(|s| lowest_point(&s.geometry, &s.body_from_shape))
        .min_by(|a, b| a.y.total_cmp(&b.y))
        .unwrap_or(Vec3::ZERO);
    [lowest, lowest]
}

/// World positions of the sole points in a pose.
pub fn sole_positions(h: &Humanoid, points: &[SolePoint], pose: &Pose) -> Vec<Vec3> {
    let world_from_body: Vec<Iso3> = forward_kinematics(h, pose);
    points
        .iter()
        .map(|p| world_from_body[p.joint].transform_point(p.body_point))
        .collect()
}

/// The contact labels of a motion: `frames x points` (see the module docs), 1 for contact, 0
/// for none, row-major.
pub fn contact_labels(h: &Humanoid, m: &Motion) -> Vec<f32> {
    let points = sole_points(h);
    let positions: Vec<Vec<Vec3>> = m
        .frames
        .iter()
        .map(|f| sole_positions(h, &points, f))
        .collect();
    let n = positions.len();
    let mut out = Vec::with_capacity(n * points.len());
    for t in 0..n {
        let (a, b) = match (t + 1 < n, t > 0) {
            (true, _) => (t, t + 1),
            (false, true) => (t - 1, t),
            (false, false) => (t, t),
        };
        for ((now, from), to) in positions[t].iter().zip(&positions[a]).zip(&positions[b]) {
            let d = *to - *from;
            let speed = (d.x * d.x + d.z * d.z).sqrt() * m.fps;
            let low = now.y < CONTACT_HEIGHT;
            out.push(f32::from(u8::from(low && speed < CONTACT_SPEED)));
        }
    }
    out
}

//! Framing: cameras that keep every body of a view inside it, at every frame.
//!
//! A view's bodies (its motion, and the ghost drawn inside it) are framed from the camera's yaw
//! and pitch: the target is the mean of their roots at the frame, horizontally, at
//! [`super::camera::TARGET_HEIGHT`]; the reach `r` is the largest distance from that target of any of their
//! joints plus [`BODY_MARGIN`] (the shapes around the joints), over **every frame** of the motion,
//! so that the distance does not breathe as the limbs swing and a loop back to frame 0 only moves
//! the target. The sphere of radius `r` fits a perspective view of half-angle `a` (the narrower of
//! the vertical 22.5 degrees and the horizontal `atan(tan 22.5 deg * aspect)`) from
//! `d = FIT_SLACK r / sin a`. Views that are compared side by side share the largest of their
//! distances ([`shared`]), so that they show the bodies at one scale, each centred on its own.

use glam::Vec3;
use sim::Humanoid;
use sim::fk::joint_positions;
use sim::motion::{Motion, Pose};

use super::Camera;
use super::camera::{FOV_Y, root_target};

/// What the shapes reach beyond the joints (m): the head's sphere, the feet's boxes.
pub const BODY_MARGIN: f32 = 0.15;
/// The sphere's distance over the least that fits it: some room around the bodies.
pub const FIT_SLACK: f32 = 1.15;
/// The closest a framing camera comes (m).
pub const MIN_DISTANCE: f32 = 1.5;
/// Half the vertical field of view of [`Camera::clip_from_world`] (rad).
pub const HALF_FOV: f32 = FOV_Y / 2.0;

/// Fixed camera angles: world-fixed, so they never drift (the character faces +X at rest).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Angle {
    /// From the front right, a little above (the default camera's angle).
    ThreeQuarter,
    /// From the character's right (+Z), level.
    Side,
    /// From in front (+X), level.
    Front,
}

impl Angle {
    /// Every angle, in the viewer's order.
    pub const ALL: [Angle; 3] = [Angle::ThreeQuarter, Angle::Side, Angle::Front];

    /// `(yaw, pitch)` (rad).
    pub fn yaw_pitch(self) -> (f32, f32) {
        match self {
            Angle::ThreeQuarter => {
                let c = Camera::default();
                (c.yaw, c.pitch)
            }
            Angle::Side => (0.0, 0.08),
            Angle::Front => (std::f32::consts::FRAC_PI_2, 0.08),
        }
    }

    /// The name a person reads.
    pub fn label(self) -> &'static str {
        match self {
            Angle::ThreeQuarter => "three-quarter",
            Angle::Side => "side",
            Angle::Front => "front",
        }
    }
}

/// The half-angle that a view of `aspect` (width / height) holds in both directions.
fn half_angle(aspect: f32) -> f32 {
    HALF_FOV.min((HALF_FOV.tan() * aspect.max(0.1)).atan())
}

/// Where a view's bodies at one frame are framed from: [`root_target`] of their roots.
pub fn target(poses: &[&Pose]) -> Option<Vec3> {
    let roots: Vec<Vec3> = poses.iter().map(|p| p.root_pos).collect();
    root_target(&roots)
}

/// The pose of `m` at `frame` (its last past the end).
pub fn pose_at(m: &Motion, frame: usize) -> Option<&Pose> {
    m.frames.get(frame.min(m.frames.len().saturating_sub(1)))
}

/// The reach of a view's bodies (module docs): over every frame, the largest distance of a joint
/// from that frame's [`target`], plus [`BODY_MARGIN`]. Non-finite joints are skipped.
pub fn reach(h: &Humanoid, motions: &[&Motion]) -> f32 {
    let frames = motions.iter().map(|m| m.frames.len()).max().unwrap_or(0);
    let mut r: f32 = 0.0;
    for f in 0..frames {
        let poses: Vec<&Pose> = motions.iter().filter_map(|m| pose_at(m, f)).collect();
        let Some(t) = target(&poses) else { continue };
        for p in &poses {
            for j in joint_positions(h, p) {
                let d = j.distance(t);
                if d.is_finite() {
                    r = r.max(d);
                }
            }
        }
    }
    (r + BODY_MARGIN).min(100.0)
}

/// The distance from which a sphere of radius `reach` fills a view of `aspect` ([`FIT_SLACK`]
/// of the least; at least [`MIN_DISTANCE`]).
pub fn distance(reach: f32, aspect: f32) -> f32 {
    (FIT_SLACK * reach / half_angle(aspect).sin()).max(MIN_DISTANCE)
}

/// A view framed: `base`'s angles, aimed at `target` from `distance`.
pub fn framed(base: &Camera, target: Vec3, distance: f32) -> Camera {
    Camera {
        target,
        distance,
        ..*base
    }
}

/// The distance that views compared side by side share: the largest of theirs.
pub fn shared(distances: impl IntoIterator<Item = f32>) -> f32 {
    distances.into_iter().fold(MIN_DISTANCE, f32::max)
}

/// The first joint of `pose` that the camera does not show within `margin` of its view's
/// edges (clip-space `|x|, |y| < margin`, in front of the eye): its position and clip `(x, y)`
/// (the tests' measure of "in view").
#[cfg(test)]
pub(crate) fn outside(
    h: &Humanoid,
    cam: &Camera,
    aspect: f32,
    pose: &Pose,
    margin: f32,
) -> Option<(Vec3, f32, f32)> {
    let clip_from_world = cam.clip_from_world(aspect);
    joint_positions(h, pose).into_iter().find_map(|j| {
        let c = clip_from_world * j.extend(1.0);
        let (x, y) = (c.x / c.w, c.y / c.w);
        let shown = c.w > 0.0 && x.abs() < margin && y.abs() < margin;
        (!shown).then_some((j, x, y))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn humanoid() -> Humanoid {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        sim::formats::asset::load_humanoid(&root.join("assets/humanoid.glb"))
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// Every joint of `m` at `frame` projects inside the view, with room for the shapes.
    fn inside(h: &Humanoid, cam: &Camera, aspect: f32, m: &Motion, frame: usize) {
        let Some(p) = pose_at(m, frame) else { return };
        let out = outside(h, cam, aspect, p, 0.95);
        assert_eq!(out, None, "frame {frame}: a joint outside the view");
    }

    #[test]
    fn a_lagging_body_and_a_loop_stay_in_view_from_every_angle() {
        let h = humanoid();
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let walk = sim::formats::read_motion(&root.join("assets/clips/walk.json"), &h)
            .unwrap_or_else(|e| panic!("{e}"))
            .motion;
        // A second body 1 m behind and drifting further: the physics body of a gliding sample.
        let mut behind = walk.clone();
        for (t, f) in behind.frames.iter_mut().enumerate() {
            f.root_pos.x -= 1.0 + t as f32 * 0.01;
        }
        for aspect in [1.0, 0.6, 2.0] {
            for angle in Angle::ALL {
                let (yaw, pitch) = angle.yaw_pitch();
                let base = Camera {
                    yaw,
                    pitch,
                    ..Camera::default()
                };
                let d = distance(reach(&h, &[&walk, &behind]), aspect);
                for frame in 0..walk.frames.len() + 3 {
                    let f = frame % walk.frames.len();
                    let poses: Vec<&Pose> = [&walk, &behind]
                        .iter()
                        .filter_map(|m| pose_at(m, f))
                        .collect();
                    let t = target(&poses).unwrap_or(Vec3::ZERO);
                    let cam = framed(&base, t, d);
                    inside(&h, &cam, aspect, &walk, f);
                    inside(&h, &cam, aspect, &behind, f);
                }
            }
        }
        assert_eq!(target(&[]), None);
        assert_eq!(shared([2.0, 5.0, 3.0]), 5.0);
        assert_eq!(shared([]), MIN_DISTANCE);
    }
}

//! Motions: a frame rate and, per frame, the root's position and rotation and every animated
//! joint's local rotation. Their JSON file (format `physdiff-motion`) is in
//! [`crate::formats::json`].

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};
use crate::humanoid::{Humanoid, JointKind};

/// The lowest frame rate a motion may have (frames per second).
pub(crate) const MIN_FPS: f32 = 1.0;
/// The highest frame rate a motion may have.
pub(crate) const MAX_FPS: f32 = 1000.0;
/// The most frames a motion may have: 20 minutes at 30 fps (a file of it is about 25 MB of
/// JSON; the motion about 15 MB in memory).
pub const MAX_FRAMES: usize = 36_000;

/// The local rotation of one animated joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointValue {
    /// A spherical joint's rotation (unit quaternion), child frame relative to parent frame.
    Rot(Quat),
    /// A revolute joint's angle (rad) about its axis.
    Angle(f32),
}

/// One frame of a motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    /// Root (pelvis joint) position in the world (m, +Y up).
    pub root_pos: Vec3,
    /// Root rotation in the world (unit quaternion).
    pub root_rot: Quat,
    /// One value per [`Humanoid::motion_joints`], in that order.
    pub joints: Vec<JointValue>,
}

/// Where a motion came from and what it shows; optional in files.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MotionMeta {
    /// A short name (`walk`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The action class (`turn_left`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub class: Option<String>,
    /// Provenance: the file or the program that made it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// Which feet stand in each frame, where a model said so (a motion decoded from its
    /// features); `None` for captured motions and files, whose contacts foot planting reads off
    /// their kinematics. Not written to files.
    #[serde(skip)]
    pub contacts: Option<crate::foot_contacts::FootContacts>,
}

/// A motion of the humanoid: frames sampled uniformly at `fps`.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// Frames per second.
    pub fps: f32,
    /// The motion is one cycle of a periodic motion (DeepMimic's `"Loop": "wrap"`).
    pub looping: bool,
    /// The frames, at least one.
    pub frames: Vec<Pose>,
    /// Name, class, provenance.
    pub meta: MotionMeta,
}

/// Heading of a rotation: the angle of its twist about world +Y in the swing-twist decomposition,
/// `h = 2 atan2(q_y, q_w)`, wrapped to `(-pi, pi]`. Singular only for half turns about a horizontal
/// axis (upside down), where it may jump.
pub fn heading_of(q: Quat) -> f32 {
    wrap_angle(2.0 * q.y.atan2(q.w))
}

/// `a` wrapped to `(-pi, pi]`.
pub fn wrap_angle(a: f32) -> f32 {
    use std::f32::consts::{PI, TAU};
    let r = (a + PI).rem_euclid(TAU) - PI;
    if r <= -PI { r + TAU } else { r }
}

/// `q` negated if that brings it closer to `prev` (`q` and `-q` are the same rotation).
pub(crate) fn continuous(q: Quat, prev: Quat) -> Quat {
    if q.dot(prev) < 0.0 { -q } else { q }
}

impl JointValue {
    /// The interpolation of two values of one joint, `t` in `[0, 1]`: an angle linearly, `a + (b -
    /// a) t`, a rotation by shortest-path slerp, `slerp(a, b, t)` normalised; `None` when the two
    /// are of different kinds.
    pub fn lerp(&self, other: &JointValue, t: f32) -> Option<JointValue> {
        match (self, other) {
            (JointValue::Rot(a), JointValue::Rot(b)) => {
                Some(JointValue::Rot(a.slerp(*b, t).normalize()))
            }
            (JointValue::Angle(a), JointValue::Angle(b)) => {
                Some(JointValue::Angle(a + (b - a) * t))
            }
            _ => None,
        }
    }

    fn is_finite(&self) -> bool {
        match self {
            JointValue::Rot(q) => q.is_finite(),
            JointValue::Angle(a) => a.is_finite(),
        }
    }
}

impl Pose {
    /// The interpolation of two poses: positions and angles linearly, quaternions by shortest-path
    /// slerp, `t` in `[0, 1]`.
    pub fn lerp(&self, other: &Pose, t: f32) -> Pose {
        Pose {
            root_pos: self.root_pos.lerp(other.root_pos, t),
            root_rot: self.root_rot.slerp(other.root_rot, t).normalize(),
            joints: self
                .joints
                .iter()
                .zip(&other.joints)
                .map(|(a, b)| a.lerp(b, t).unwrap_or(*a))
                .collect(),
        }
    }

    /// The pose mirrored through the humanoid's mid-plane `z = 0` (its right axis is +Z), left and
    /// right joints swapped. With `M = diag(1, 1, -1)`: positions `p -> M p`; rotations
    /// `R -> M R M`, which for a quaternion is `(w, x, y, z) -> (w, -x, -y, z)`; a revolute angle
    /// keeps its sign when the mirror joint's axis is `-M a` and flips it when the axis is `M a`.
    pub fn mirrored(&self, h: &Humanoid) -> Result<Pose> {
        let mq = |q: Quat| Quat::from_xyzw(-q.x, -q.y, q.z, q.w);
        let slots = h.motion_joints();
        let mut joints = self.joints.clone();
        for (k, &ji) in slots.iter().enumerate() {
            let mi = h.mirror_of(ji);
            let Some(mk) = slots.iter().position(|&s| s == mi) else {
                return Err(SimError::Invalid(format!(
                    "joint {} has no animated mirror",
                    h.joints()[ji].name
                )));
            };
            joints[mk] = match (self.joints[k], h.joints()[ji].kind, h.joints()[mi].kind) {
                (JointValue::Rot(q), _, _) => JointValue::Rot(mq(q)),
                (
                    JointValue::Angle(a),
                    JointKind::Revolute { axis, .. },
                    JointKind::Revolute { axis: maxis, .. },
                ) => {
                    let image = Vec3::new(-axis.x, -axis.y, axis.z);
                    if (image - maxis).length() < 1e-4 {
                        JointValue::Angle(a)
                    } else if (image + maxis).length() < 1e-4 {
                        JointValue::Angle(-a)
                    } else {
                        return Err(SimError::Invalid(format!(
                            "joints {} and {} are not mirror images",
                            h.joints()[ji].name,
                            h.joints()[mi].name
                        )));
                    }
                }
                (v, _, _) => v,
            };
        }
        Ok(Pose {
            root_pos: Vec3::new(self.root_pos.x, self.root_pos.y, -self.root_pos.z),
            root_rot: mq(self.root_rot),
            joints,
        })
    }
}

impl Motion {
    /// Duration (s) from the first frame to the last.
    pub fn duration(&self) -> f32 {
        (self.frames.len().saturating_sub(1)) as f32 / self.fps
    }

    /// Checks that the motion fits `h` and holds only finite numbers and unit quaternions; one line
    /// naming the first offending frame otherwise.
    pub fn validate(&self, h: &Humanoid) -> Result<()> {
        if !(MIN_FPS..=MAX_FPS).contains(&self.fps) {
            return Err(SimError::Invalid(format!(
                "fps must be {MIN_FPS} to {MAX_FPS}, got {}",
                self.fps
            )));
        }
        if self.frames.is_empty() {
            return Err(SimError::Invalid("motion has no frames".into()));
        }
        if self.frames.len() > MAX_FRAMES {
            return Err(SimError::Invalid(format!(
                "{} frames, more than the {MAX_FRAMES} a motion may have",
                self.frames.len()
            )));
        }
        let slots = h.motion_joints();
        for (i, f) in self.frames.iter().enumerate() {
            if f.joints.len() != slots.len() {
                return Err(SimError::Invalid(format!(
                    "frame {i}: {} joint values, the humanoid animates {}",
                    f.joints.len(),
                    slots.len()
                )));
            }
            if !f.root_pos.is_finite()
                || !f.root_rot.is_finite()
                || !f.joints.iter().all(JointValue::is_finite)
            {
                return Err(SimError::Invalid(format!(
                    "frame {i}: NaN or infinite value"
                )));
            }
            for (v, &ji) in f.joints.iter().zip(slots) {
                let ok = matches!(
                    (v, h.joints()[ji].kind),
                    (JointValue::Rot(_), JointKind::Spherical)
                        | (JointValue::Angle(_), JointKind::Revolute { .. })
                );
                if !ok {
                    return Err(SimError::Invalid(format!(
                        "frame {i}: joint {} has the wrong kind of value",
                        h.joints()[ji].name
                    )));
                }
            }
        }
        Ok(())
    }

    /// Negates quaternions where needed so that every channel is sign-continuous from frame to
    /// frame (`q` and `-q` are the same rotation; interpolation and the codec need continuity).
    pub(crate) fn make_sign_continuous(&mut self) {
        make_sign_continuous(&mut self.frames);
    }

    /// The motion mirrored left/right (see [`Pose::mirrored`]); the class is mirrored by swapping
    /// `left` and `right` in its name.
    pub fn mirrored(&self, h: &Humanoid) -> Result<Motion> {
        let frames = self
            .frames
            .iter()
            .map(|p| p.mirrored(h))
            .collect::<Result<_>>()?;
        let meta = MotionMeta {
            name: self.meta.name.as_ref().map(|n| format!("{n}_mirrored")),
            class: self.meta.class.as_deref().map(mirror_class),
            source: self.meta.source.clone(),
            contacts: None,
        };
        Ok(Motion {
            fps: self.fps,
            looping: self.looping,
            frames,
            meta,
        })
    }

    /// The motion resampled at `fps` by interpolating between frames ([`Pose::lerp`]), from time 0
    /// to the last frame's time. Contact labels are kept only at the same frame rate.
    pub fn resampled(&self, fps: f32) -> Motion {
        let n = (self.duration() * fps + 0.05).floor() as usize + 1;
        let frames = (0..n)
            .map(|k| {
                let x = k as f32 / fps * self.fps;
                let i = (x.floor() as usize).min(self.frames.len() - 1);
                let j = (i + 1).min(self.frames.len() - 1);
                self.frames[i].lerp(&self.frames[j], x - i as f32)
            })
            .collect();
        let same_rate = fps == self.fps && n == self.frames.len();
        Motion {
            fps,
            looping: self.looping,
            frames,
            meta: MotionMeta {
                contacts: self.meta.contacts.clone().filter(|_| same_rate),
                ..self.meta.clone()
            },
        }
    }
}

/// Sign continuity over a frame sequence (see [`Motion::make_sign_continuous`]).
pub(crate) fn make_sign_continuous(frames: &mut [Pose]) {
    for i in 1..frames.len() {
        let (before, after) = frames.split_at_mut(i);
        let (prev, cur) = (&before[i - 1], &mut after[0]);
        cur.root_rot = continuous(cur.root_rot, prev.root_rot);
        for (v, p) in cur.joints.iter_mut().zip(&prev.joints) {
            if let (JointValue::Rot(q), JointValue::Rot(pq)) = (v, p) {
                *q = continuous(*q, *pq);
            }
        }
    }
}

/// `left` and `right` swapped in a class name (`turn_left` -> `turn_right`).
pub fn mirror_class(class: &str) -> String {
    class
        .replace("left", "\u{0}")
        .replace("right", "left")
        .replace('\u{0}', "right")
}

//! DeepMimic's motion clips (`humanoid3d_*.txt`: JSON with `"Loop"` and `"Frames"`).
//!
//! A frame is `[dt, root_pos xyz, root_quat wxyz, chest q, neck q, right_hip q, right_knee angle,
//! right_ankle q, right_shoulder q, right_elbow angle, left_hip q, left_knee angle, left_ankle q,
//! left_shoulder q, left_elbow angle]`: 44 numbers, metres and radians, Y up. Field 0 is the time
//! from this frame to the next (the last frame's is ignored), so a clip lasts `sum(dt[..n-1])`.
//! On import, quaternions are normalised (kick's right hip has |q| = 0.58) and made sign-continuous
//! (most roots flip sign between frames); frame times honour every frame's own `dt` (roll's frame 5
//! lasts twice as long).

use std::path::Path;

use glam::{Quat, Vec2, Vec3};
use serde_json::Value;

use super::json::unit_quat_wxyz;
use crate::error::{Result, SimError};
use crate::humanoid::{Humanoid, JointKind};
use crate::motion::{
    JointValue, MAX_FRAMES, Motion, MotionMeta, Pose, continuous, heading_of, make_sign_continuous,
};

/// The longest clip read (s): [`MAX_FRAMES`] frames once resampled to 30 fps.
pub const MAX_DURATION_S: f64 = (MAX_FRAMES - 1) as f64 / 30.0;

/// DeepMimic's joint order after the root, each with its number of values.
pub(crate) const DEEPMIMIC_JOINTS: [(&str, usize); 12] = [
    ("chest", 4),
    ("neck", 4),
    ("right_hip", 4),
    ("right_knee", 1),
    ("right_ankle", 4),
    ("right_shoulder", 4),
    ("right_elbow", 1),
    ("left_hip", 4),
    ("left_knee", 1),
    ("left_ankle", 4),
    ("left_shoulder", 4),
    ("left_elbow", 1),
];

/// Numbers in one DeepMimic frame: dt, root position, root rotation, the joints.
pub(crate) const DEEPMIMIC_COLUMNS: usize = 1 + 3 + 4 + 4 * 8 + 4;

/// A clip as keyframes at their own times.
#[derive(Debug, Clone, PartialEq)]
pub struct DeepMimicClip {
    /// `"Loop": "wrap"`: the clip is one cycle; its last frame meets the next cycle's first.
    pub looping: bool,
    /// Frame times (s), starting at 0, non-decreasing.
    pub times: Vec<f32>,
    /// The keyframes, normalised and sign-continuous.
    pub poses: Vec<Pose>,
    /// How many quaternions had to be normalised by more than 1 % (reported by `info`).
    pub renormalised: usize,
}

/// Reads a DeepMimic clip for humanoid `h` (which must have DeepMimic's joint names and kinds).
pub fn read_deepmimic(path: &Path, h: &Humanoid) -> Result<DeepMimicClip> {
    let text = super::limited::read_text_limited(path, super::limited::MAX_MOTION_FILE_BYTES)?;
    parse_deepmimic(&text, h).map_err(|m| SimError::format(path, m))
}

/// Parses the text of a DeepMimic clip; errors are one line without the file name.
pub(crate) fn parse_deepmimic(
    text: &str,
    h: &Humanoid,
) -> std::result::Result<DeepMimicClip, String> {
    let root: Value = serde_json::from_str(text)
        .map_err(|e| format!("not a DeepMimic clip (invalid JSON: {e})"))?;
    let looping = match root.get("Loop").map(|v| v.as_str()) {
        None => false,
        Some(Some("wrap")) => true,
        Some(Some("none")) => false,
        Some(other) => {
            return Err(format!(
                "\"Loop\" must be \"wrap\" or \"none\", got {other:?}"
            ));
        }
    };
    let frames = root
        .get("Frames")
        .and_then(Value::as_array)
        .ok_or("not a DeepMimic clip (no \"Frames\" array)")?;
    if frames.is_empty() {
        return Err("\"Frames\" is empty".into());
    }
    if frames.len() > MAX_FRAMES {
        return Err(format!(
            "{} keyframes, more than the {MAX_FRAMES} a motion may have",
            frames.len()
        ));
    }
    let slots = h.motion_joints();
    let slot_of = deepmimic_slots(h)?;
    let mut times = Vec::with_capacity(frames.len());
    let mut poses = Vec::with_capacity(frames.len());
    let mut renormalised = 0;
    let mut t = 0.0f64;
    for (i, f) in frames.iter().enumerate() {
        let row = f
            .as_array()
            .ok_or_else(|| format!("frame {i} is not an array"))?;
        if row.len() != DEEPMIMIC_COLUMNS {
            return Err(format!(
                "frame {i} has {} columns, expected {DEEPMIMIC_COLUMNS}",
                row.len()
            ));
        }
        let v: Vec<f64> = row
            .iter()
            .enumerate()
            .map(|(c, x)| {
                x.as_f64()
                    .filter(|x| x.abs() <= f32::MAX as f64)
                    .ok_or_else(|| format!("frame {i}, column {c}: not a finite 32-bit number"))
            })
            .collect::<std::result::Result<_, _>>()?;
        if v[0] < 0.0 {
            return Err(format!("frame {i}: negative dt {}", v[0]));
        }
        times.push(t as f32);
        if i + 1 < frames.len() {
            t += v[0];
        }
        let mut quat = |k: usize, what: &str| -> std::result::Result<Quat, String> {
            let q = [
                v[k] as f32,
                v[k + 1] as f32,
                v[k + 2] as f32,
                v[k + 3] as f32,
            ];
            let n = q.iter().map(|x| x * x).sum::<f32>().sqrt();
            if (n - 1.0).abs() > 0.01 {
                renormalised += 1;
            }
            unit_quat_wxyz(q).map_err(|e| format!("frame {i}: {what}: {e}"))
        };
        let root_pos = Vec3::new(v[1] as f32, v[2] as f32, v[3] as f32);
        let root_rot = quat(4, "root rotation")?;
        let mut joints = vec![JointValue::Angle(0.0); slots.len()];
        let mut c = 8;
        for ((name, n), &k) in DEEPMIMIC_JOINTS.iter().zip(&slot_of) {
            joints[k] = if *n == 4 {
                JointValue::Rot(quat(c, name)?)
            } else {
                JointValue::Angle(v[c] as f32)
            };
            c += n;
        }
        poses.push(Pose {
            root_pos,
            root_rot,
            joints,
        });
    }
    if frames.len() > 1 && t <= 0.0 {
        return Err("the clip's frame durations add up to zero".into());
    }
    // (1e-6 s: the sum of 1/30 s keyframes drifts by far less.)
    if t > MAX_DURATION_S + 1e-6 {
        return Err(format!(
            "the clip lasts {t} s, more than {MAX_DURATION_S} s ({MAX_FRAMES} frames at 30 fps)"
        ));
    }
    make_sign_continuous(&mut poses);
    Ok(DeepMimicClip {
        looping,
        times,
        poses,
        renormalised,
    })
}

/// Where each DeepMimic joint goes among the humanoid's animated joints (its slot in a pose), or
/// why the humanoid cannot take DeepMimic's clips.
fn deepmimic_slots(h: &Humanoid) -> std::result::Result<Vec<usize>, String> {
    let slots = h.motion_joints();
    let mut slot_of = Vec::new();
    for (name, n) in DEEPMIMIC_JOINTS {
        let ji = h
            .joint_index(name)
            .ok_or_else(|| format!("the humanoid has no joint {name}"))?;
        let k = slots
            .iter()
            .position(|&s| s == ji)
            .ok_or_else(|| format!("joint {name} is not animated"))?;
        let kind_ok = matches!(
            (n, h.joints()[ji].kind),
            (4, JointKind::Spherical) | (1, JointKind::Revolute { .. })
        );
        if !kind_ok {
            return Err(format!("joint {name} has a different type in the humanoid"));
        }
        slot_of.push(k);
    }
    if slots.len() != DEEPMIMIC_JOINTS.len() {
        return Err(format!(
            "the humanoid animates {} joints, DeepMimic clips {}",
            slots.len(),
            DEEPMIMIC_JOINTS.len()
        ));
    }
    Ok(slot_of)
}

/// The planar placement of a pose: the root's ground position and heading ([`heading_of`]).
fn placement(p: &Pose) -> (Vec2, f32) {
    (
        Vec2::new(p.root_pos.x, p.root_pos.z),
        heading_of(p.root_rot),
    )
}

/// Applies the planar rigid motion "rotate by `yaw` about Y around `pivot`, then shift by `shift`"
/// to a pose's root.
fn moved(p: &Pose, pivot: Vec2, yaw: f32, shift: Vec2) -> Pose {
    let r = Quat::from_rotation_y(yaw);
    let rel = r * Vec3::new(p.root_pos.x - pivot.x, 0.0, p.root_pos.z - pivot.y);
    Pose {
        root_pos: Vec3::new(
            pivot.x + shift.x + rel.x,
            p.root_pos.y,
            pivot.y + shift.y + rel.z,
        ),
        root_rot: (r * p.root_rot).normalize(),
        joints: p.joints.clone(),
    }
}

impl DeepMimicClip {
    /// Duration (s): the last frame's time.
    pub fn duration(&self) -> f32 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The pose at time `t` (clamped to the clip), interpolated between the keyframes around it.
    pub fn sample(&self, t: f32) -> Pose {
        let t = t.clamp(0.0, self.duration());
        let i = self.times.partition_point(|&x| x <= t).saturating_sub(1);
        let j = (i + 1).min(self.poses.len() - 1);
        let span = self.times[j] - self.times[i];
        let a = if span > 0.0 {
            ((t - self.times[i]) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        self.poses[i].lerp(&self.poses[j], a)
    }

    /// One pass of the clip resampled at `fps` (slerp between keyframes), frames at `k / fps` for
    /// every `k / fps <= duration`.
    pub fn to_motion(&self, fps: f32, meta: MotionMeta) -> Motion {
        let n = (self.duration() * fps + 0.05).floor() as usize + 1;
        let frames = (0..n).map(|k| self.sample(k as f32 / fps)).collect();
        Motion {
            fps,
            looping: self.looping,
            frames,
            meta,
        }
    }

    /// A looping clip played for `seconds` at `fps`. Cycle `c` is the clip moved by `c` times the
    /// planar rigid motion that takes the first frame's root placement to the last frame's
    /// (translation only unless `carry_yaw`: walk's 7 degree seam is gait phase, a turn's is the
    /// turn), and the last `blend` seconds of every cycle are blended into the start of the next
    /// (`pose + w (next - end)`, `w` a smoothstep from 0 to 1), because DeepMimic's seams do not
    /// close (walk: 72 mm at the right ankle).
    pub fn looped(
        &self,
        fps: f32,
        seconds: f32,
        carry_yaw: bool,
        blend: f32,
        meta: MotionMeta,
    ) -> Motion {
        let period = self.duration();
        let first = &self.poses[0];
        let last = &self.poses[self.poses.len() - 1];
        let (p0, h0) = placement(first);
        let (p1, h1) = placement(last);
        let yaw = if carry_yaw {
            crate::motion::wrap_angle(h1 - h0)
        } else {
            0.0
        };
        // The next cycle's first frame, as seen from the end of this cycle.
        let next = moved(first, p0, yaw, p1 - p0);
        let blend = blend.clamp(0.0, period * 0.5);
        let n = (seconds * fps + 0.05).floor() as usize + 1;
        let mut frames = Vec::with_capacity(n);
        for k in 0..n {
            let t = k as f32 / fps;
            let (cycle, tau) = if period > 0.0 {
                ((t / period).floor(), t - (t / period).floor() * period)
            } else {
                (0.0, 0.0)
            };
            let mut pose = self.sample(tau);
            if blend > 0.0 && tau > period - blend {
                let x = (tau - (period - blend)) / blend;
                pose = blend_toward(&pose, last, &next, x * x * (3.0 - 2.0 * x));
            }
            // The cycle's planar rigid motion, applied `cycle` times.
            for _ in 0..cycle as usize {
                pose = moved(&pose, p0, yaw, p1 - p0);
            }
            frames.push(pose);
        }
        make_sign_continuous(&mut frames);
        Motion {
            fps,
            looping: false,
            frames,
            meta,
        }
    }
}

/// `pose` plus `w` times the difference between `to` and `from` (root position, root rotation and
/// every joint), the rotations composed on the left: `slerp(I, q_to q_from^-1, w) q`.
fn blend_toward(pose: &Pose, from: &Pose, to: &Pose, w: f32) -> Pose {
    let rot = |q: Quat, a: Quat, b: Quat| {
        (Quat::IDENTITY.slerp(continuous(b, a) * a.inverse(), w) * q).normalize()
    };
    Pose {
        root_pos: pose.root_pos + (to.root_pos - from.root_pos) * w,
        root_rot: rot(pose.root_rot, from.root_rot, to.root_rot),
        joints: pose
            .joints
            .iter()
            .zip(from.joints.iter().zip(&to.joints))
            .map(|(v, (a, b))| match (v, a, b) {
                (JointValue::Rot(q), JointValue::Rot(a), JointValue::Rot(b)) => {
                    JointValue::Rot(rot(*q, *a, *b))
                }
                (JointValue::Angle(x), JointValue::Angle(a), JointValue::Angle(b)) => {
                    JointValue::Angle(x + (b - a) * w)
                }
                (v, _, _) => *v,
            })
            .collect(),
    }
}

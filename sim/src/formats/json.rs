//! The project's own JSON motion file (format `physdiff-motion`, version 1): the frame rate, the
//! joint order, per frame the root position (m, +Y up), the root rotation as a `w, x, y, z`
//! quaternion and every animated joint's local rotation (documented in docs/formats.md).

use std::path::Path;

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::atomic::write_atomic;
use crate::error::{Result, SimError};
use crate::humanoid::{Humanoid, JointKind};
use crate::motion::{JointValue, Motion, MotionMeta, Pose};
/// The `format` string of motion files.
pub(crate) const MOTION_FORMAT: &str = "physdiff-motion";
/// The version written and read.
pub(crate) const MOTION_VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointDecl {
    name: String,
    #[serde(rename = "type")]
    kind: String,
}

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum JsonValue {
    Quat([f32; 4]),
    Angle(f32),
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonFrame {
    root_pos: [f32; 3],
    root_rot: [f32; 4],
    joints: Vec<JsonValue>,
}

#[derive(Serialize, Deserialize)]
struct JsonMotion {
    format: String,
    version: u32,
    fps: f32,
    #[serde(rename = "loop", default)]
    looping: bool,
    #[serde(default)]
    units: Option<String>,
    #[serde(default)]
    quaternion_order: Option<String>,
    #[serde(flatten)]
    meta: MotionMeta,
    joints: Vec<JointDecl>,
    frames: Vec<JsonFrame>,
}

const UNITS: &str = "metres and radians; +Y up; the character faces +X, +Z is its right";

fn quat_wxyz(q: [f32; 4]) -> Quat {
    Quat::from_xyzw(q[1], q[2], q[3], q[0])
}

/// A unit quaternion from `w, x, y, z`, or an error if it is not finite or (nearly) zero.
pub(crate) fn unit_quat_wxyz(q: [f32; 4]) -> std::result::Result<Quat, String> {
    let q = quat_wxyz(q);
    let n = q.length();
    if !n.is_finite() {
        return Err("quaternion with NaN or infinite values".into());
    }
    if n < 1e-6 {
        return Err("zero quaternion".into());
    }
    Ok(q / n)
}

impl Motion {
    /// The motion as the project's JSON motion file.
    pub fn to_json(&self, h: &Humanoid) -> Result<String> {
        self.validate(h)?;
        let joints = h
            .motion_joints()
            .iter()
            .map(|&i| JointDecl {
                name: h.joints()[i].name.clone(),
                kind: h.joints()[i].kind.name().into(),
            })
            .collect();
        let frames = self
            .frames
            .iter()
            .map(|f| JsonFrame {
                root_pos: f.root_pos.to_array(),
                root_rot: [f.root_rot.w, f.root_rot.x, f.root_rot.y, f.root_rot.z],
                joints: f
                    .joints
                    .iter()
                    .map(|v| match v {
                        JointValue::Rot(q) => JsonValue::Quat([q.w, q.x, q.y, q.z]),
                        JointValue::Angle(a) => JsonValue::Angle(*a),
                    })
                    .collect(),
            })
            .collect();
        let file = JsonMotion {
            format: MOTION_FORMAT.into(),
            version: MOTION_VERSION,
            fps: self.fps,
            looping: self.looping,
            units: Some(UNITS.into()),
            quaternion_order: Some("wxyz".into()),
            meta: self.meta.clone(),
            joints,
            frames,
        };
        serde_json::to_string(&file).map_err(|e| SimError::Invalid(format!("JSON: {e}")))
    }

    /// Parses a JSON motion file for humanoid `h`: joints may come in any order but each animated
    /// joint of `h` must appear exactly once with its type; quaternions are normalised and made
    /// sign-continuous.
    pub fn from_json(text: &str, h: &Humanoid) -> std::result::Result<Motion, String> {
        let file: JsonMotion =
            serde_json::from_str(text).map_err(|e| format!("not a physdiff motion file: {e}"))?;
        if file.format != MOTION_FORMAT {
            return Err(format!(
                "format is {:?}, expected {MOTION_FORMAT:?}",
                file.format
            ));
        }
        if file.version != MOTION_VERSION {
            return Err(format!(
                "version {} is not supported (expected {MOTION_VERSION})",
                file.version
            ));
        }
        if let Some(order) = &file.quaternion_order
            && order != "wxyz"
        {
            return Err(format!(
                "quaternion_order {order:?} is not supported (expected \"wxyz\")"
            ));
        }
        let slots = h.motion_joints();
        // For each declared joint, the slot it fills.
        let mut slot_of = Vec::with_capacity(file.joints.len());
        for d in &file.joints {
            let Some(ji) = h.joint_index(&d.name) else {
                let names: Vec<&str> = slots.iter().map(|&i| h.joints()[i].name.as_str()).collect();
                return Err(format!(
                    "unknown joint {:?} (the humanoid animates: {})",
                    d.name,
                    names.join(", ")
                ));
            };
            let Some(k) = slots.iter().position(|&s| s == ji) else {
                return Err(format!(
                    "joint {:?} is not animated (it is {})",
                    d.name,
                    h.joints()[ji].kind.name()
                ));
            };
            if d.kind != h.joints()[ji].kind.name() {
                return Err(format!(
                    "joint {:?} is declared {} but is {}",
                    d.name,
                    d.kind,
                    h.joints()[ji].kind.name()
                ));
            }
            if slot_of.contains(&k) {
                return Err(format!("joint {:?} is listed twice", d.name));
            }
            slot_of.push(k);
        }
        if slot_of.len() != slots.len() {
            let missing: Vec<&str> = (0..slots.len())
                .filter(|k| !slot_of.contains(k))
                .map(|k| h.joints()[slots[k]].name.as_str())
                .collect();
            return Err(format!("joints missing: {}", missing.join(", ")));
        }
        let mut frames = Vec::with_capacity(file.frames.len());
        for (i, f) in file.frames.iter().enumerate() {
            if f.joints.len() != slots.len() {
                return Err(format!(
                    "frame {i}: {} joint values for {} joints",
                    f.joints.len(),
                    slots.len()
                ));
            }
            let root_pos = Vec3::from(f.root_pos);
            if !root_pos.is_finite() {
                return Err(format!("frame {i}: root_pos is not finite"));
            }
            let root_rot =
                unit_quat_wxyz(f.root_rot).map_err(|e| format!("frame {i}: root_rot: {e}"))?;
            let mut joints = vec![JointValue::Angle(0.0); slots.len()];
            for (v, &k) in f.joints.iter().zip(&slot_of) {
                let name = &h.joints()[slots[k]].name;
                joints[k] = match (v, h.joints()[slots[k]].kind) {
                    (JsonValue::Quat(q), JointKind::Spherical) => JointValue::Rot(
                        unit_quat_wxyz(*q).map_err(|e| format!("frame {i}: joint {name}: {e}"))?,
                    ),
                    (JsonValue::Angle(a), JointKind::Revolute { .. }) if a.is_finite() => {
                        JointValue::Angle(*a)
                    }
                    (JsonValue::Angle(_), JointKind::Revolute { .. }) => {
                        return Err(format!("frame {i}: joint {name}: angle is not finite"));
                    }
                    _ => return Err(format!("frame {i}: joint {name}: wrong kind of value")),
                };
            }
            frames.push(Pose {
                root_pos,
                root_rot,
                joints,
            });
        }
        let mut m = Motion {
            fps: file.fps,
            looping: file.looping,
            frames,
            meta: file.meta,
        };
        m.validate(h).map_err(|e| e.to_string())?;
        m.make_sign_continuous();
        Ok(m)
    }

    /// Writes the motion as JSON to `path` (atomically).
    pub fn save_json(&self, h: &Humanoid, path: &Path) -> Result<()> {
        write_atomic(path, self.to_json(h)?.as_bytes())
    }
}

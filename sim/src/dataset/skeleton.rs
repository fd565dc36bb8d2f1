//! The skeleton tables that the training side's kinematics reads (`training/kinematics.py`), and
//! the Rust forward kinematics of some of the data set's frames that a test holds it to.
//!
//! `skeleton.json`: per joint its name, parent, offset (m), kind, hinge axis and the first of its
//! numbers in a feature row (`null` for a joint the motions do not animate); the sole points of
//! the contact labels ([`crate::contact::sole_points`]) with their joint and body point; the
//! feature layout's root slots and the first contact label. `fk_check.npy` (float32, `K x L x
//! (joints + sole points) x 3`) holds the world positions of every joint and sole point in the
//! first `L` frames of `K` sequences, decoded from the origin as the sampler decodes
//! ([`crate::codec::decode`] with the default placement); `fk_check.json` names the sequences.

use std::path::Path;

use serde_json::json;

use crate::codec::{Features, Placement, contact_count, decode, feature_dim};
use crate::contact::{sole_points, sole_positions};
use crate::error::{Result, SimError};
use crate::fk::joint_positions;
use crate::formats::write_atomic;
use crate::humanoid::{Humanoid, JointKind};

use super::{Dataset, le_f32, npy_bytes};

/// Sequences checked in `fk_check.npy`.
const CHECKED_SEQUENCES: usize = 8;
/// Frames checked per sequence.
const CHECKED_FRAMES: usize = 60;

/// The skeleton tables as JSON (see the module docs).
pub(crate) fn skeleton_tables(h: &Humanoid) -> serde_json::Value {
    let mut slot = 10;
    let mut joints = Vec::with_capacity(h.joints().len());
    for (i, j) in h.joints().iter().enumerate() {
        let animated = h.motion_joints().contains(&i);
        let (kind, axis, width) = match j.kind {
            JointKind::Free => ("free", [0.0; 3], 0),
            JointKind::Spherical => ("spherical", [0.0; 3], 6),
            JointKind::Revolute { axis, .. } => ("revolute", axis.to_array(), 1),
            JointKind::Fixed => ("fixed", [0.0; 3], 0),
        };
        let first = (animated && width > 0).then_some(slot);
        if first.is_some() {
            slot += width;
        }
        joints.push(json!({
            "name": j.name,
            "parent": j.parent,
            "offset": j.offset.to_array(),
            "kind": kind,
            "axis": axis,
            "feature": first,
        }));
    }
    let soles: Vec<serde_json::Value> = sole_points(h)
        .iter()
        .map(|p| json!({"joint": p.joint, "part": p.part, "body_point": p.body_point.to_array()}))
        .collect();
    json!({
        "format": "physdiff-skeleton",
        "joints": joints,
        "sole_points": soles,
        "features": {
            "dim": feature_dim(h),
            "root_height": 0,
            "root_velocity_xz": [1, 2],
            "heading_rate": 3,
            "root_tilt_6d": 4,
            "first_contact": feature_dim(h) - contact_count(h),
        },
    })
}

/// Writes `skeleton.json`, `fk_check.npy` and `fk_check.json` into `dir` (see the module docs):
/// the checked sequences are spread evenly over the data set, each its first frames.
pub(crate) fn write_skeleton(dir: &Path, h: &Humanoid, data: &Dataset) -> Result<()> {
    let text = serde_json::to_string_pretty(&skeleton_tables(h))
        .map_err(|e| SimError::Invalid(format!("JSON: {e}")))?;
    write_atomic(&dir.join("skeleton.json"), text.as_bytes())?;
    let points = sole_points(h);
    let per_frame = h.joints().len() + points.len();
    let long: Vec<usize> = (0..data.sequences.len())
        .filter(|&i| data.sequences[i].frames >= CHECKED_FRAMES)
        .collect();
    let step = (long.len() / CHECKED_SEQUENCES).max(1);
    let picked: Vec<usize> = long
        .iter()
        .step_by(step)
        .take(CHECKED_SEQUENCES)
        .copied()
        .collect();
    let mut offsets = Vec::with_capacity(data.sequences.len());
    let mut o = 0;
    for s in &data.sequences {
        offsets.push(o);
        o += s.frames;
    }
    let mut positions = Vec::with_capacity(picked.len() * CHECKED_FRAMES * per_frame * 3);
    for &i in &picked {
        let rows = &data.features[offsets[i] * data.dim..(offsets[i] + CHECKED_FRAMES) * data.dim];
        let f = Features {
            dim: data.dim,
            fps: data.fps,
            data: rows.to_vec(),
        };
        let m = decode(h, &f, Placement::default())?;
        for pose in &m.frames {
            for p in joint_positions(h, pose)
                .into_iter()
                .chain(sole_positions(h, &points, pose))
            {
                positions.extend_from_slice(&p.to_array());
            }
        }
    }
    let shape = [picked.len(), CHECKED_FRAMES, per_frame, 3];
    write_atomic(
        &dir.join("fk_check.npy"),
        &npy_bytes("<f4", &shape, &le_f32(&positions)),
    )?;
    let meta = json!({"sequences": picked, "frames": CHECKED_FRAMES,
        "points": "every joint in order, then the sole points"});
    write_atomic(&dir.join("fk_check.json"), meta.to_string().as_bytes())
}

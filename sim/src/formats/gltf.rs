//! The glTF 2.0 (`.glb`) export of motions: the character's skeleton as in `assets/humanoid.glb`
//! (one node per joint) and one animation whose channels are, per frame at the
//! motion's rate, the root node's translation and rotation and every animated joint node's
//! rotation (local, child from parent). Several motions go into one file as several characters,
//! `spacing` metres apart along +Z (the character's right), all animated by the one animation, so
//! any viewer plays them together. Each character is drawn by the mannequin, skinned to its joint
//! nodes ([`super::skin`]), so Blender imports an armature whose mesh deforms with it (a humanoid
//! whose mannequin cannot be built keeps its shapes' meshes instead).

use std::path::Path;

use glam::{Quat, Vec3};
use gltf::json;
use json::validation::Checked::Valid;

use super::asset::{push_character, push_materials};
use super::atomic::write_atomic;
use super::glb::{GlbBuilder, extras};
use super::skin::push_mannequin;
use crate::error::{Result, SimError};
use crate::fk::local_rotations;
use crate::humanoid::{Humanoid, JointKind};
use crate::mannequin::Mannequin;
use crate::motion::Motion;

/// animated by one animation (see the module docs). All motions must share one frame rate.
pub fn motions_to_glb(h: &Humanoid, motions: &[(&str, &Motion)], spacing: f32) -> Result<Vec<u8>> {
    let Some((_, first)) = motions.first() else {
        return Err(SimError::Invalid("nothing to export".into()));
    };
    for (name, m) in motions {
        m.validate(h)?;
        if m.fps != first.fps {
            return Err(SimError::Invalid(format!(
                "{name}: {} fps, the first motion has {} fps",
                m.fps, first.fps
            )));
        }
    }
    let mut b = GlbBuilder::new("physdiff motion exporter");
    let mannequin = Mannequin::build(h).ok();
    let materials = mannequin.is_none().then(|| push_materials(&mut b));
    let frames = motions
        .iter()
        .map(|(_, m)| m.frames.len())
        .max()
        .unwrap_or(1);
    let times: Vec<f32> = (0..frames).map(|i| i as f32 / first.fps).collect();
    let input = b.push_f32(&times, json::accessor::Type::Scalar, true, None);
    let mut channels = Vec::new();
    let mut samplers = Vec::new();
    let mut roots = Vec::new();
    let mut add = |b: &mut GlbBuilder,
                   node: json::Index<json::Node>,
                   data: Vec<f32>,
                   property: json::animation::Property| {
        let type_ = if property == json::animation::Property::Rotation {
            json::accessor::Type::Vec4
        } else {
            json::accessor::Type::Vec3
        };
        let output = b.push_f32(&data, type_, false, None);
        samplers.push(json::animation::Sampler {
            extensions: None,
            extras: None,
            input,
            interpolation: Valid(json::animation::Interpolation::Linear),
            output,
        });
        channels.push(json::animation::Channel {
            sampler: json::Index::new(samplers.len() as u32 - 1),
            target: json::animation::Target {
                extensions: None,
                extras: None,
                node,
                path: Valid(property),
            },
            extensions: None,
            extras: None,
        });
    };
    for (c, (name, m)) in motions.iter().enumerate() {
        let prefix = if motions.len() > 1 {
            format!("{name}/")
        } else {
            String::new()
        };
        // With a mannequin the shapes' meshes are left out: they lie on its surface and would
        // show through it in any viewer.
        let nodes = push_character(&mut b, h, materials.as_ref(), &prefix);
        if let Some(m) = &mannequin {
            roots.push(push_mannequin(
                &mut b,
                m,
                &nodes,
                &format!("{prefix}mannequin"),
            ));
        }
        let shift = Vec3::Z * spacing * c as f32;
        let (translation, rotations) = tracks(h, m, frames, nodes.len(), shift);
        add(
            &mut b,
            nodes[0],
            translation,
            json::animation::Property::Translation,
        );
        for (j, r) in rotations.into_iter().enumerate() {
            if j == 0
                || matches!(
                    h.joints()[j].kind,
                    JointKind::Spherical | JointKind::Revolute { .. }
                )
            {
                add(&mut b, nodes[j], r, json::animation::Property::Rotation);
            }
        }
        b.root.nodes[nodes[0].value()].extras = extras(&serde_json::json!({
            "physdiff": { "motion": name, "class": m.meta.class, "fps": m.fps, "frames": m.frames.len() }
        }));
        roots.push(nodes[0]);
    }
    b.root.push(json::Animation {
        extensions: None,
        extras: None,
        channels,
        name: Some(
            motions
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join("+"),
        ),
        samplers,
    });
    let scene = b.root.push(json::Scene {
        extensions: None,
        extras: None,
        name: Some("physdiff".into()),
        nodes: roots,
    });
    b.root.scene = Some(scene);
    b.finish()
}

/// The root's translation track (shifted by `shift`) and every joint's local rotation track of
/// `m` over `frames` frames (past its end a shorter motion holds its last frame), each rotation
/// track sign-continuous so that glTF's linear interpolation takes the shortest path.
fn tracks(
    h: &Humanoid,
    m: &Motion,
    frames: usize,
    joints: usize,
    shift: Vec3,
) -> (Vec<f32>, Vec<Vec<f32>>) {
    let pose = |i: usize| &m.frames[i.min(m.frames.len() - 1)];
    let mut rotations: Vec<Vec<f32>> = vec![Vec::with_capacity(frames * 4); joints];
    let mut translation = Vec::with_capacity(frames * 3);
    for i in 0..frames {
        let p = pose(i);
        translation.extend_from_slice(&(p.root_pos + shift).to_array());
        for (j, q) in local_rotations(h, p).into_iter().enumerate() {
            let track = &mut rotations[j];
            let q = match track.len().checked_sub(4) {
                Some(k) if Quat::from_slice(&track[k..]).dot(q) < 0.0 => -q,
                _ => q,
            };
            track.extend_from_slice(&q.to_array());
        }
    }
    (translation, rotations)
}

/// Writes the motions as `.glb` to `path` (atomically).
pub(crate) fn save_glb(
    h: &Humanoid,
    motions: &[(&str, &Motion)],
    spacing: f32,
    path: &Path,
) -> Result<()> {
    write_atomic(path, &motions_to_glb(h, motions, spacing)?)
}

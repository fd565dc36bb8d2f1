//! The legs of a humanoid: every hip, knee and ankle chain, found by name and joint kind. Foot
//! planting solves them, the stance carries the root's wrench through them, and the contact
//! labels ([`crate::contact`]) are read off their feet.

use glam::Vec3;

use crate::humanoid::{Geometry, Humanoid, JointKind};

/// A leg: joint indices and their slots in [`crate::motion::Pose::joints`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Leg {
    /// Hip (spherical) joint index.
    pub hip: usize,
    /// Knee (revolute) joint index.
    pub knee: usize,
    /// Ankle (spherical) joint index.
    pub ankle: usize,
    /// Slots of hip, knee and ankle in [`Pose::joints`].
    pub slots: [usize; 3],
    /// The sole of its foot, where the foot's body has a box.
    pub sole: Option<Sole>,
}

/// The sole of a foot: the bottom face of the foot body's first box, in that body's frame (the
/// world's at rest). The heel and toe ([`crate::contact`]) are the middles of its two short
/// edges; the ground's centre of pressure under the foot lies inside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sole {
    /// The middle of the bottom face (m, body frame).
    pub center: Vec3,
    /// Heel to toe (unit, body frame; toward body +X).
    pub along: Vec3,
    /// The other horizontal axis of the box (unit, body frame).
    pub across: Vec3,
    /// Half the sole's length (m).
    pub half_length: f32,
    /// Half its width (m).
    pub half_width: f32,
}

impl Leg {
    /// The stretched leg, hip to ankle: `|knee offset| + |ankle offset|` (m).
    pub fn length(&self, h: &Humanoid) -> f32 {
        h.joints()[self.knee].offset.length() + h.joints()[self.ankle].offset.length()
    }
}

/// The legs of a humanoid: every `X_hip` / `X_knee` / `X_ankle` chain (`X` any prefix) with a
/// spherical hip, a revolute knee and a spherical ankle, each the parent of the next.
pub(crate) fn legs(h: &Humanoid) -> Vec<Leg> {
    let joints = h.joints();
    let slot = |j: usize| h.motion_joints().iter().position(|&m| m == j);
    joints
        .iter()
        .enumerate()
        .filter_map(|(ankle, a)| {
            let prefix = a.name.strip_suffix("ankle")?;
            let knee = a.parent?;
            let hip = joints[knee].parent?;
            let names_match = joints[knee].name == format!("{prefix}knee")
                && joints[hip].name == format!("{prefix}hip");
            let kinds_match = matches!(joints[hip].kind, JointKind::Spherical)
                && matches!(joints[knee].kind, JointKind::Revolute { .. })
                && matches!(a.kind, JointKind::Spherical);
            if !(names_match && kinds_match) {
                return None;
            }
            Some(Leg {
                hip,
                knee,
                ankle,
                slots: [slot(hip)?, slot(knee)?, slot(ankle)?],
                sole: sole(h, ankle),
            })
        })
        .collect()
}

/// The sole of joint `ankle`'s body ([`Sole`]): of its first box, the axis nearest vertical is
/// the sole's normal and the longer of the other two its length. `None` without a box.
fn sole(h: &Humanoid, ankle: usize) -> Option<Sole> {
    let body = &h.joints()[ankle].body;
    let (body_from_shape, e) = body.shapes.iter().find_map(|s| match s.geometry {
        Geometry::Cuboid { half_extents } => Some((s.body_from_shape, half_extents)),
        _ => None,
    })?;
    let r = body_from_shape.rotation;
    let axes = [(r * Vec3::X, e.x), (r * Vec3::Y, e.y), (r * Vec3::Z, e.z)];
    let up = (0..3)
        .max_by(|&a, &b| axes[a].0.y.abs().total_cmp(&axes[b].0.y.abs()))
        .unwrap_or(1);
    let others = match up {
        0 => [1, 2],
        1 => [0, 2],
        _ => [0, 1],
    };
    let (along, across) = if axes[others[0]].1 >= axes[others[1]].1 {
        (others[0], others[1])
    } else {
        (others[1], others[0])
    };
    let (u, eu) = axes[up];
    let (a, ea) = axes[along];
    let (c, ec) = axes[across];
    Some(Sole {
        center: body_from_shape.translation - u * eu * u.y.signum(),
        // The toe is the end toward body +X (the humanoid's feet face +X at rest).
        along: if a.x >= 0.0 { a } else { -a },
        across: c,
        half_length: ea,
        half_width: ec,
    })
}

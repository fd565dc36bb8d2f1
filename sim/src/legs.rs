//! The legs of a humanoid: every hip, knee and ankle chain, found by name and joint kind. Foot
//! planting solves them, the stance carries the root's wrench through them, and the contact
//! labels ([`crate::contact`]) are read off their feet.

use crate::humanoid::{Humanoid, JointKind};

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
            })
        })
        .collect()
}

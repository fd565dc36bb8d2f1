//! The humanoid joints the solver animates, found by name.

use crate::humanoid::{Humanoid, JointKind};

/// The humanoid joints the solver animates, by name.
pub(super) struct Targets {
    pub(super) chest: usize,
    pub(super) neck: usize,
    /// Per side (right, left): hip, knee, ankle, shoulder, elbow.
    pub(super) limbs: [[usize; 5]; 2],
}

impl Targets {
    /// The joints by name; one line where the humanoid lacks one, animates a joint no rule
    /// covers, or has a knee or elbow that is not a hinge.
    pub(super) fn find(h: &Humanoid) -> Result<Targets, String> {
        let j = |n: &str| {
            h.joint_index(n)
                .ok_or_else(|| format!("the humanoid has no joint {n:?} to retarget onto"))
        };
        let limb = |side: &str| -> Result<[usize; 5], String> {
            Ok([
                j(&format!("{side}_hip"))?,
                j(&format!("{side}_knee"))?,
                j(&format!("{side}_ankle"))?,
                j(&format!("{side}_shoulder"))?,
                j(&format!("{side}_elbow"))?,
            ])
        };
        let t = Targets {
            chest: j("chest")?,
            neck: j("neck")?,
            limbs: [limb("right")?, limb("left")?],
        };
        t.check(h)?;
        Ok(t)
    }

    fn check(&self, h: &Humanoid) -> Result<(), String> {
        let mut known = vec![self.chest, self.neck];
        known.extend(self.limbs.iter().flatten());
        for &m in h.motion_joints() {
            if !known.contains(&m) {
                return Err(format!(
                    "the humanoid's joint {:?} has no retargeting rule",
                    h.joints()[m].name
                ));
            }
        }
        for l in &self.limbs {
            for &hinge in &[l[1], l[4]] {
                if !matches!(h.joints()[hinge].kind, JointKind::Revolute { .. }) {
                    return Err(format!(
                        "the humanoid's {} is not a hinge",
                        h.joints()[hinge].name
                    ));
                }
            }
        }
        Ok(())
    }
}

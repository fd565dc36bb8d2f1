//! What the ground does: its forces on the bodies touching it, and how many touch it.

use glam::Vec3;

use super::SimCharacter;

/// The ground's force on one body in the last physics step ([`SimCharacter::ground_forces`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundForce {
    /// The joint whose body it is.
    pub joint: usize,
    /// Contact force on the body (N, world).
    pub force: Vec3,
    /// Centre of pressure (world, m).
    pub cop: Vec3,
}

impl SimCharacter {
    /// What the ground did in the last step, per joint whose body touched it: the contact force
    /// on the body (world, N: normal impulses along the normal plus the friction impulses, over
    /// `dt`) and its centre of pressure (the contact points weighted by their normal impulse).
    pub(crate) fn ground_forces(&self, dt: f32) -> Vec<GroundForce> {
        let mut out: Vec<GroundForce> = Vec::new();
        if dt <= 0.0 {
            return out;
        }
        for pair in self.world.narrow_phase.contact_pairs_with(self.ground) {
            let (other, ground_first) = if pair.collider1 == self.ground {
                (pair.collider2, true)
            } else {
                (pair.collider1, false)
            };
            let Some(&(_, joint)) = self.collider_joint.iter().find(|(c, _)| *c == other) else {
                continue;
            };
            let Some(col) = self.world.colliders.get(other) else {
                continue;
            };
            let pos = col.position();
            let (mut force, mut cop, mut weight) = (Vec3::ZERO, Vec3::ZERO, 0.0f32);
            for m in pair.solver_manifolds() {
                // The normal points from collider 1 to collider 2; the body is pushed away from
                // the ground, and friction on it is the opposite of what the ground gets.
                let n = if ground_first {
                    m.data.normal
                } else {
                    -m.data.normal
                };
                for p in &m.points {
                    let local = if ground_first { p.local_p2 } else { p.local_p1 };
                    let imp = p.data.impulse.max(0.0);
                    let t = p.data.warmstart_tangent_world;
                    let t = if ground_first { -t } else { t };
                    force += n * imp + t;
                    cop += pos.transform_point(local) * imp;
                    weight += imp;
                }
            }
            if weight <= 0.0 {
                continue;
            }
            let f = force / dt;
            let c = cop / weight;
            if !(f.is_finite() && c.is_finite()) {
                continue;
            }
            match out.iter_mut().find(|g| g.joint == joint) {
                Some(g) => {
                    let w = g.force.y.max(0.0) + f.y.max(0.0);
                    if w > 0.0 {
                        g.cop = (g.cop * g.force.y.max(0.0) + c * f.y.max(0.0)) / w;
                    }
                    g.force += f;
                }
                None => out.push(GroundForce {
                    joint,
                    force: f,
                    cop: c,
                }),
            }
        }
        out.sort_by_key(|g| g.joint);
        out
    }

    /// Number of humanoid colliders touching the ground now.
    pub(crate) fn ground_contacts(&self) -> usize {
        self.world
            .narrow_phase
            .contact_pairs_with(self.ground)
            .filter(|p| p.has_any_active_contact())
            .count()
    }
}

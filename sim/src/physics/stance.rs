//! The stance legs carry the root tracker's wrench through the ground (virtual model control,
//! Pratt et al. 2001; Coros et al. 2010): a force `f` that the ground should push on the body
//! through a stance foot is realised by joint torques along the leg, the Jacobian transpose of
//! the chain from the foot's centre of pressure `p_c` to the pelvis,
//!
//! `tau_j = (p_c - p_j) x f + m`  for every joint `j` of the leg (ankle, knee, hip),
//!
//! applied `+tau_j` on the joint's parent body and `-tau_j` on its own, where `m` is a moment
//! the foot passes to the ground (its centre of pressure moving inside the sole, friction about
//! the normal). With the foot held by its contacts, the pelvis then receives the force `f` and
//! the moment `(p_c - c) x f + m` about its centre of mass `c`: what a ground reaction `f` at
//! `p_c` would give it (the leg's own inertia ignored, as in a static Jacobian transpose). Only
//! the ground pushes: each foot's share is kept inside a cone that is narrower than friction's,
//! `|f_h| <= mu_s (N + f_y)` with `N` the foot's normal force of the last step, and it never
//! unloads a foot by more than a fraction of `N`. What the legs cannot carry is left to the
//! residual ([`crate::physics::character::SimCharacter::apply_residual`]).

use glam::Vec3;

use super::character::{GroundForce, SimCharacter, clip_norm};
use crate::legs::Leg;

/// How much of the wanted wrench the stance legs may carry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StanceSettings {
    /// Whether the legs carry anything (false: the residual carries the whole wrench, as before).
    pub enabled: bool,
    /// Friction coefficient the legs may use, below the contact's own (0.9).
    pub friction_use: f32,
    /// The most a foot is unloaded, as a fraction of its normal force.
    pub unload: f32,
    /// The most a foot pushes down beyond its normal force, as a multiple of the body weight.
    pub push: f32,
    /// Half the length of the sole (m) over which the centre of pressure may move: the moment a
    /// foot passes to the ground about a horizontal axis is at most `N` times it.
    pub sole_half: f32,
    /// The moment about the normal a foot passes to the ground, at most `mu N` times this (m).
    pub twist_arm: f32,
    /// A foot is in stance when its normal force is at least this fraction of the body weight.
    pub min_load: f32,
}

impl Default for StanceSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            friction_use: 0.6,
            unload: 0.5,
            push: 1.0,
            sole_half: 0.03,
            twist_arm: 0.03,
            min_load: 0.05,
        }
    }
}

/// What the legs took of a wanted wrench, and how.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct StanceShare {
    /// The force the legs deliver to the pelvis (N, world).
    pub force: Vec3,
    /// The moments `m` the feet pass to the ground, summed (N m, world): what the legs take of
    /// the wanted torque. The moment `(p_c - c) x f` of their forces is not counted: it is the
    /// physics of pushing through a foot, which the body feels and the tracker's feedback
    /// answers, not something the residual should cancel (docs/decisions.md, "Stance moment").
    pub torque: Vec3,
    /// Per stance foot: its ankle joint and the force asked of the ground there.
    pub feet: Vec<(usize, Vec3)>,
}

/// The legs whose foot is in stance: its ground force in `contacts` (the last step's) carries at
/// least [`StanceSettings::min_load`] of the body's `weight` (N), with that force.
pub(crate) fn stance_feet<'a>(
    legs: &'a [Leg],
    contacts: &'a [GroundForce],
    weight: f32,
    s: &StanceSettings,
) -> impl Iterator<Item = (&'a Leg, &'a GroundForce)> {
    let min = s.min_load * weight;
    legs.iter().filter_map(move |leg| {
        let g = contacts.iter().find(|g| g.joint == leg.ankle)?;
        (g.force.y >= min).then_some((leg, g))
    })
}

/// Shares the wanted `force` and `torque` (about the pelvis' centre of mass `com`) among the
/// stance feet in `contacts` (the last step's ground forces) in proportion to their normal
/// force, keeps each share inside its cone (module docs), and applies the leg torques on `sim`.
/// Returns what the legs deliver.
pub(crate) fn carry(
    sim: &mut SimCharacter,
    legs: &[Leg],
    contacts: &[GroundForce],
    com: Vec3,
    force: Vec3,
    torque: Vec3,
    s: &StanceSettings,
) -> StanceShare {
    let mut share = StanceShare::default();
    if !s.enabled || !force.is_finite() || !torque.is_finite() {
        return share;
    }
    let weight = sim.mass() * super::gravity::GRAVITY;
    let stance: Vec<(&Leg, &GroundForce)> = stance_feet(legs, contacts, weight, s).collect();
    let total: f32 = stance.iter().map(|(_, g)| g.force.y).sum();
    if stance.is_empty() || total <= 0.0 {
        return share;
    }
    let positions: Vec<Vec3> = sim
        .world_from_body()
        .iter()
        .map(|t| t.translation)
        .collect();
    for (leg, g) in stance {
        let n = g.force.y;
        let w = n / total;
        let mut f = force * w;
        f.y = f.y.clamp(-s.unload * n, s.push * weight);
        let h = clip_norm(
            Vec3::new(f.x, 0.0, f.z),
            s.friction_use * (n + f.y).max(0.0),
        );
        f = Vec3::new(h.x, f.y, h.z);
        // The moment still wanted from this foot once its force's own moment is counted.
        let own = (g.cop - com).cross(f);
        let want = torque * w - own;
        let load = (n + f.y).max(0.0);
        let tilt = clip_norm(Vec3::new(want.x, 0.0, want.z), load * s.sole_half);
        let twist = want.y.clamp(
            -s.friction_use * load * s.twist_arm,
            s.friction_use * load * s.twist_arm,
        );
        let m = Vec3::new(tilt.x, twist, tilt.z);
        for j in [leg.ankle, leg.knee, leg.hip] {
            let tau = (g.cop - positions[j]).cross(f) + m;
            sim.add_joint_torque(j, tau);
        }
        share.force += f;
        share.torque += m;
        share.feet.push((leg.ankle, f));
    }
    share
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::legs::legs;
    use crate::physics::character::{PoseVelocity, SimSettings, finite_difference_velocity};

    fn standing() -> (SimCharacter, Vec<Leg>) {
        let h = crate::physics::test_support::humanoid();
        let clip = crate::physics::test_support::walk(&h);
        let pose = crate::physics::projection::grounded(&h, &clip.frames[0]);
        let mut sim = SimCharacter::new(&h, SimSettings::default()).expect("sim");
        let vel = finite_difference_velocity(&clip.frames, 0, 30.0);
        sim.set_state(&pose, &PoseVelocity::zero(vel.joints.len()))
            .expect("state");
        // Held in the pose by its joints for a sixth of a second, standing on the ground.
        let rates = vec![Vec3::ZERO; pose.joints.len()];
        for _ in 0..30 {
            sim.clear_forces();
            sim.drive_joints(&pose.joints, &rates);
            sim.step(1.0 / 180.0);
        }
        (sim, legs(&h))
    }

    #[test]
    fn feet_share_a_push_inside_their_friction_cones() {
        let (mut sim, legs) = standing();
        let ground = sim.ground_forces(1.0 / 180.0);
        let weight = sim.mass() * crate::physics::gravity::GRAVITY;
        let load: f32 = ground.iter().map(|g| g.force.y).sum();
        assert!(load > 0.5 * weight, "standing: the ground carries {load} N");
        let s = StanceSettings::default();
        let com = sim.root_com();
        // Far more than friction allows: every foot's share is clipped to its cone.
        let push = Vec3::new(2.0 * weight, -2.0 * weight, 0.0);
        let share = carry(&mut sim, &legs, &ground, com, push, Vec3::ZERO, &s);
        assert!(!share.feet.is_empty());
        for (ankle, f) in &share.feet {
            let n = ground
                .iter()
                .find(|g| g.joint == *ankle)
                .map_or(0.0, |g| g.force.y);
            assert!(f.y >= -s.unload * n - 1e-3, "unloads by {} of {n}", f.y);
            let h = Vec3::new(f.x, 0.0, f.z).length();
            assert!(
                h <= s.friction_use * (n + f.y) + 1e-3,
                "{h} N beyond the cone"
            );
        }
        let sum: Vec3 = share.feet.iter().map(|(_, f)| *f).sum();
        assert!((sum - share.force).length() < 1e-3);
        assert!(share.force.x > 0.0 && share.force.x < push.x);
        // Off: nothing carried, nothing applied.
        let off = StanceSettings {
            enabled: false,
            ..s
        };
        let none = carry(&mut sim, &legs, &ground, com, push, Vec3::ZERO, &off);
        assert_eq!(none, StanceShare::default());
        // No contact, no share.
        assert!(
            carry(&mut sim, &legs, &[], com, push, Vec3::ZERO, &s)
                .feet
                .is_empty()
        );
    }
}

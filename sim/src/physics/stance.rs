//! The stance legs carry the root tracker's wrench through the ground (virtual model control,
//! Pratt et al. 2001; Coros et al. 2010): a force `f_i` that the ground should push on the body
//! through stance foot `i` is realised by joint torques along the leg, the Jacobian transpose of
//! the chain from the foot's centre of pressure `p_i` to the pelvis,
//!
//! `tau_j = (p_i - p_j) x f_i + m_i`  for every joint `j` of the leg (ankle, knee, hip),
//!
//! applied `+tau_j` on the joint's parent body and `-tau_j` on its own, where `m_i` is a moment
//! the foot passes to the ground: its centre of pressure moving inside the sole (a tilt), and
//! friction about the normal (a twist). With the foot held by its contacts, the pelvis then
//! receives the force `f_i` and the moment `(p_i - c) x f_i + m_i` about its centre of mass `c`:
//! what a ground reaction `f_i` at `p_i` would give it (the leg's own inertia ignored, as in a
//! static Jacobian transpose). Any other body on the ground (a hand through the elbow, shoulder
//! and spine; a knee; the back) carries the same way through its chain ([`Limb`]), as a point:
//! a force, `m_i = 0`.
//!
//! The feet's forces and moments are chosen together, so that the wanted wrench `(F, T)` is met
//! as a whole (the force's moment included) in the least-squares sense,
//!
//! `min |sum_i f_i - F|^2 / (m g)^2 + |sum_i ((p_i - c) x f_i + m_i) - T|^2 / (m g l)^2
//!      + eps^2 sum_i (|f_i|^2 / N_i^2 + |m_i|^2 / (N_i a)^2)`,
//!
//! `l` the lever ([`StanceSettings::lever`]) that weighs a moment against a force, `N_i` the
//! foot's normal force of the last step (a loaded foot carries more), `a` the sole's mean half
//! extent. Then only the ground pushes: each foot's force is kept inside a cone narrower than
//! friction's, `|f_h| <= mu_s (N_i + f_y)`, it never unloads a foot by more than a fraction of
//! `N_i`, its centre of pressure stays inside the sole and its twist within friction.
//!
//! What the ground cannot give of the moment's pitch and roll, the upper body lends the pelvis
//! up to a cap ([`lend_moment`], the hip strategy of balance: an internal torque between the
//! pelvis and the trunk). What is left goes to the residual
//! ([`crate::physics::character::SimCharacter::apply_residual`]): `(F - sum f_i, T - sum ((p_i -
//! c) x f_i + m_i) - tau_trunk)`, exactly.

use glam::Vec3;

use super::character::{GroundForce, SimCharacter, clip_norm};
use crate::humanoid::{Humanoid, Iso3};
use crate::legs::{Leg, Sole};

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
    /// How far toward the sole's edges the centre of pressure may move, as a fraction of the
    /// distance from the sole's middle (1: to the edges, where the foot starts to tip).
    pub sole_use: f32,
    /// For a foot without a box (no sole known): how far the centre of pressure may move from
    /// where it is, along each horizontal axis (m).
    pub sole_half: f32,
    /// The moment about the normal a foot passes to the ground, at most `mu N` times this (m).
    pub twist_arm: f32,
    /// The lever `l` (m) that weighs the wrench's moment against its force: a moment error of
    /// `l` times a force error counts as much as that force error (module docs).
    pub lever: f32,
    /// A foot is in stance when its normal force is at least this fraction of the body weight.
    pub min_load: f32,
    /// Whether a body other than a foot that touches the ground (a hand, a knee, the back)
    /// carries too, through its chain of joints to the pelvis, as a point: a force, no moment.
    pub other_bodies: bool,
    /// The most of the pitch and roll moment the ground cannot give that the upper body lends
    /// the pelvis ([`lend_moment`]), as a multiple of `m g` times a metre (0: none).
    pub trunk_moment: f32,
    /// Whether every joint whose subtree touches nothing holds that subtree's weight
    /// (gravity compensation, [`crate::physics::SimCharacter`]'s `hold_weight_off_ground`), so
    /// that a swing leg's PD spring does not sag below its target.
    pub hold_weight: bool,
}

impl Default for StanceSettings {
    fn default() -> Self {
        Self {
            enabled: true,
            friction_use: 0.6,
            unload: 0.5,
            push: 3.0,
            sole_use: 0.9,
            sole_half: 0.03,
            twist_arm: 0.05,
            lever: 1.3,
            min_load: 0.05,
            other_bodies: true,
            trunk_moment: 0.2,
            hold_weight: true,
        }
    }
}

/// The least squares' weight `eps` on the feet's forces and moments (module docs): small, so
/// that it only shares the wrench among the feet by their load and keeps the solve regular.
const REGULARISATION: f32 = 0.05;

/// What the legs took of a wanted wrench, and how.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct StanceShare {
    /// The force the legs deliver to the pelvis (N, world).
    pub force: Vec3,
    /// The moment the legs deliver to the pelvis about its centre of mass (N m, world): their
    /// forces' moments `(p_i - c) x f_i` and the moments `m_i` the feet pass to the ground.
    pub torque: Vec3,
    /// Per stance foot: its ankle joint and the force asked of the ground there.
    pub feet: Vec<(usize, Vec3)>,
}

/// A body that may touch the ground and the joints through which a force on it reaches the
/// pelvis: a leg's foot (its ankle, knee and hip, its sole) or any other body (a hand through
/// the elbow, shoulder and spine; a knee; the back), which touches as a point.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Limb {
    /// The joint whose body touches the ground.
    pub contact: usize,
    /// The joints from that body up to the pelvis, its own first (the pelvis's child last).
    pub chain: Vec<usize>,
    /// Whether it is a leg's foot: it passes a moment to the ground (its centre of pressure
    /// moving inside `sole`, its twist within friction); any other body passes none.
    pub foot: bool,
    /// The foot's sole, where its body has a box.
    pub sole: Option<Sole>,
}

/// Every body but the pelvis as a [`Limb`]: the legs' feet with their soles, and every other
/// joint (a fixed joint in a chain passes nothing: [`SimCharacter::add_joint_torque`]).
pub(crate) fn limbs(h: &Humanoid, legs: &[Leg]) -> Vec<Limb> {
    let joints = h.joints();
    let chain = |j: usize| {
        let mut out = vec![j];
        let mut at = joints[j].parent;
        while let Some(p) = at.filter(|&p| p != 0) {
            out.push(p);
            at = joints[p].parent;
        }
        out
    };
    (1..joints.len())
        .map(|j| {
            let leg = legs.iter().find(|l| l.ankle == j);
            Limb {
                contact: j,
                chain: chain(j),
                foot: leg.is_some(),
                sole: leg.and_then(|l| l.sole),
            }
        })
        .collect()
}

/// The limbs that carry now: a foot or (with [`StanceSettings::other_bodies`]) another body
/// whose ground force in `contacts` (the last step's) carries at least
/// [`StanceSettings::min_load`] of the body's `weight` (N), with that force.
pub(crate) fn carrying<'a>(
    limbs: &'a [Limb],
    contacts: &'a [GroundForce],
    weight: f32,
    s: &StanceSettings,
) -> impl Iterator<Item = (&'a Limb, &'a GroundForce)> {
    let min = s.min_load * weight;
    let others = s.other_bodies;
    limbs.iter().filter_map(move |limb| {
        if !(limb.foot || others) {
            return None;
        }
        let g = contacts.iter().find(|g| g.joint == limb.contact)?;
        (g.force.y >= min).then_some((limb, g))
    })
}

/// The joints between the pelvis and its upper body: the pelvis's children that are no leg's hip.
pub(crate) fn trunk(h: &Humanoid, legs: &[Leg]) -> Vec<usize> {
    (1..h.joints().len())
        .filter(|&j| h.joints()[j].parent == Some(0) && !legs.iter().any(|l| l.hip == j))
        .collect()
}

/// The upper body lends the pelvis the pitch and roll part of the moment `left` that the ground
/// could not give, up to [`StanceSettings::trunk_moment`] `m g` m: the torque `tau`, split
/// among the `trunk` joints, on the pelvis and `-tau` on the trunk (the hip strategy of
/// balance). An internal torque changes no whole-body momentum: the pelvis borrows angular
/// momentum from the upper body, whose joint drives pay it back as they pull it to its target.
/// Yaw is left to the feet's friction. Returns `tau`, which the residual need not give.
pub(crate) fn lend_moment(
    sim: &mut SimCharacter,
    trunk: &[usize],
    left: Vec3,
    s: &StanceSettings,
) -> Vec3 {
    let cap = s.trunk_moment.max(0.0) * sim.mass() * super::gravity::GRAVITY;
    if trunk.is_empty() || cap <= 0.0 || !s.enabled || !left.is_finite() {
        return Vec3::ZERO;
    }
    let tau = clip_norm(Vec3::new(left.x, 0.0, left.z), cap);
    for &j in trunk {
        sim.add_joint_torque(j, tau / trunk.len() as f32);
    }
    tau
}

/// Whether a foot is in stance: a foot among the limbs that carry now ([`carrying`]).
pub(crate) fn a_foot_stands(
    limbs: &[Limb],
    contacts: &[GroundForce],
    weight: f32,
    s: &StanceSettings,
) -> bool {
    carrying(limbs, contacts, weight, s).any(|(limb, _)| limb.foot)
}

/// Realises the wanted `force` and `torque` (about the pelvis' centre of mass `com`) through
/// the stance feet in `contacts` (the last step's ground forces): the least squares of the
/// module docs, each foot's share kept inside its limits, the leg torques applied on `sim`.
/// Returns what the legs deliver.
pub(crate) fn carry(
    sim: &mut SimCharacter,
    limbs: &[Limb],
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
    let stance: Vec<(&Limb, &GroundForce)> = carrying(limbs, contacts, weight, s).collect();
    if stance.is_empty() {
        return share;
    }
    let world_from_body = sim.world_from_body();
    let wanted = solve_wrench(&stance, com, (force, torque), weight, s);
    for ((limb, g), (f, m)) in stance.into_iter().zip(wanted) {
        let n = g.force.y;
        let f = limit_force(f, n, weight, s);
        let load = (n + f.y).max(0.0);
        let m = if limb.foot {
            let foot = &world_from_body[limb.contact];
            let tilt = tilt_within_sole(m, load, g.cop, foot, limb.sole.as_ref(), s);
            let twist = s.friction_use * load * s.twist_arm;
            Vec3::new(tilt.x, m.y.clamp(-twist, twist), tilt.z)
        } else {
            Vec3::ZERO
        };
        for &j in &limb.chain {
            let tau = (g.cop - world_from_body[j].translation).cross(f) + m;
            sim.add_joint_torque(j, tau);
        }
        share.force += f;
        share.torque += (g.cop - com).cross(f) + m;
        share.feet.push((limb.contact, f));
    }
    share
}

/// A foot's force `f` kept to what the ground gives a foot of normal force `n` (N): the vertical
/// part in `[-unload n, push m g]`, the horizontal part inside the cone `mu_s (n + f_y)`.
fn limit_force(f: Vec3, n: f32, weight: f32, s: &StanceSettings) -> Vec3 {
    let fy = f.y.clamp(-s.unload * n, s.push * weight);
    let h = clip_norm(Vec3::new(f.x, 0.0, f.z), s.friction_use * (n + fy).max(0.0));
    Vec3::new(h.x, fy, h.z)
}

/// The horizontal part of moment `m` that a foot loaded by `load` (N) passes to the ground by
/// moving its centre of pressure from `cop`: the shift `d = (m_z, 0, -m_x) / load` (a ground
/// force `load` moved by `d` adds the moment `d x (0, load, 0)`), clamped in the foot's frame
/// (`world_from_foot`) so that the centre of pressure stays within [`StanceSettings::sole_use`]
/// of the sole's half length and width, or within [`StanceSettings::sole_half`] of where it is
/// for a foot without a sole. No moment asked, none given.
fn tilt_within_sole(
    m: Vec3,
    load: f32,
    cop: Vec3,
    world_from_foot: &Iso3,
    sole: Option<&Sole>,
    s: &StanceSettings,
) -> Vec3 {
    if load <= 0.0 || !m.is_finite() {
        return Vec3::ZERO;
    }
    let shift = Vec3::new(m.z, 0.0, -m.x) / load;
    let foot_from_world = world_from_foot.inverse();
    let local_shift = foot_from_world.rotation * shift;
    let moved = match sole {
        Some(sole) => {
            let at = foot_from_world.transform_point(cop) - sole.center;
            let axes = [
                (sole.along, sole.half_length),
                (sole.across, sole.half_width),
            ];
            axes.iter()
                .map(|&(axis, half)| {
                    let reach = half * s.sole_use.max(0.0);
                    let from = at.dot(axis).clamp(-reach, reach);
                    let to = (from + local_shift.dot(axis)).clamp(-reach, reach);
                    axis * (to - from)
                })
                .sum::<Vec3>()
        }
        None => {
            let h = s.sole_half.max(0.0);
            Vec3::new(local_shift.x.clamp(-h, h), 0.0, local_shift.z.clamp(-h, h))
        }
    };
    let d = world_from_foot.rotation * moved;
    Vec3::new(-d.z * load, 0.0, d.x * load)
}

/// The least squares of the module docs: per stance foot, the force `f_i` and moment `m_i`
/// (world) that best give the wanted `(force, torque)` about `com`, before any limit. Zeros
/// where the solve fails. With `A_i` foot `i`'s map to the wrench ([`foot_map`]), `D_i` its
/// weights and `b` the wanted wrench (in the units of the module docs), the minimiser of
/// `|sum A_i x_i - b|^2 + sum |D_i x_i|^2` is `x_i = D_i^-2 A_i^T (sum_j A_j D_j^-2 A_j^T + I)^-1 b`:
/// one 6 x 6 solve whatever the number of feet, on the stack.
fn solve_wrench(
    stance: &[(&Limb, &GroundForce)],
    com: Vec3,
    (force, torque): (Vec3, Vec3),
    weight: f32,
    s: &StanceSettings,
) -> Vec<(Vec3, Vec3)> {
    use rapier3d::na::{Matrix6, Vector6};
    let (fu, tu) = (1.0 / weight, 1.0 / (weight * s.lever.max(1e-3)));
    let feet: Vec<(Matrix6<f32>, Vector6<f32>)> = stance
        .iter()
        .map(|(leg, g)| (foot_map(g.cop - com, fu, tu), inverse_weights(leg, g, s)))
        .collect();
    let mut m = Matrix6::<f32>::identity();
    for (a, w) in &feet {
        m += a * Matrix6::from_diagonal(w) * a.transpose();
    }
    let b = Vector6::new(
        force.x * fu,
        force.y * fu,
        force.z * fu,
        torque.x * tu,
        torque.y * tu,
        torque.z * tu,
    );
    let y = m.cholesky().map(|c| c.solve(&b));
    feet.iter()
        .map(|(a, w)| {
            let x = y.map(|y| w.component_mul(&(a.transpose() * y)));
            match x.filter(|x| x.iter().all(|v| v.is_finite())) {
                Some(x) => (Vec3::new(x[0], x[1], x[2]), Vec3::new(x[3], x[4], x[5])),
                None => (Vec3::ZERO, Vec3::ZERO),
            }
        })
        .collect()
}

/// One foot's map from its `(f, m)` to the wrench it gives the pelvis, `(f, r x f + m)` with `r`
/// from the pelvis's centre of mass to the foot's centre of pressure, in the units `fu` (force)
/// and `tu` (moment).
fn foot_map(r: Vec3, fu: f32, tu: f32) -> rapier3d::na::Matrix6<f32> {
    let mut a = rapier3d::na::Matrix6::<f32>::zeros();
    // `r x f` as a matrix on `f`.
    let cross = [[0.0, -r.z, r.y], [r.z, 0.0, -r.x], [-r.y, r.x, 0.0]];
    for d in 0..3 {
        a[(d, d)] = fu;
        a[(3 + d, 3 + d)] = tu;
        for (c, v) in cross[d].iter().enumerate() {
            a[(3 + d, c)] = v * tu;
        }
    }
    a
}

/// `D^-2` of one foot (module docs): `(N / eps)^2` on its force, `(N a / eps)^2` on its moment,
/// `N` its normal force (at least 1 N) and `a` its sole's mean half extent; 0 on the moment of
/// a body that touches as a point (it passes none).
fn inverse_weights(limb: &Limb, g: &GroundForce, s: &StanceSettings) -> rapier3d::na::Vector6<f32> {
    let load = g.force.y.max(1.0);
    let extent = limb
        .sole
        .map_or(s.sole_half, |o| 0.5 * (o.half_length + o.half_width))
        .max(1e-3);
    let f = (load / REGULARISATION).powi(2);
    let m = if limb.foot {
        (load * extent / REGULARISATION).powi(2)
    } else {
        0.0
    };
    rapier3d::na::Vector6::new(f, f, f, m, m, m)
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
        let limbs = limbs(&crate::physics::test_support::humanoid(), &legs);
        let share = carry(&mut sim, &limbs, &ground, com, push, Vec3::ZERO, &s);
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
        let none = carry(&mut sim, &limbs, &ground, com, push, Vec3::ZERO, &off);
        assert_eq!(none, StanceShare::default());
        // No contact, no share.
        assert!(
            carry(&mut sim, &limbs, &[], com, push, Vec3::ZERO, &s)
                .feet
                .is_empty()
        );
    }

    #[test]
    fn every_body_reaches_the_pelvis_through_its_joints() {
        let h = crate::physics::test_support::humanoid();
        let legs = legs(&h);
        let limbs = limbs(&h, &legs);
        assert_eq!(
            limbs.len(),
            h.joints().len() - 1,
            "every body but the pelvis"
        );
        for limb in &limbs {
            assert_eq!(limb.chain[0], limb.contact);
            let top = *limb.chain.last().expect("a chain");
            assert_eq!(
                h.joints()[top].parent,
                Some(0),
                "{} ends at the pelvis",
                limb.contact
            );
            for w in limb.chain.windows(2) {
                assert_eq!(h.joints()[w[0]].parent, Some(w[1]), "a chain of parents");
            }
        }
        for leg in &legs {
            let foot = limbs
                .iter()
                .find(|l| l.contact == leg.ankle)
                .expect("a foot");
            assert!(foot.foot && foot.sole == leg.sole);
            assert_eq!(foot.chain, vec![leg.ankle, leg.knee, leg.hip]);
        }
        assert_eq!(limbs.iter().filter(|l| l.foot).count(), legs.len());
        // The trunk: the pelvis's other children (the humanoid's chest).
        let trunk = trunk(&h, &legs);
        assert!(!trunk.is_empty());
        assert!(trunk.iter().all(|&j| legs.iter().all(|l| l.hip != j)));
    }

    #[test]
    fn a_hand_on_the_ground_carries_a_force_and_no_moment() {
        let (mut sim, legs) = standing();
        let h = crate::physics::test_support::humanoid();
        let limbs = limbs(&h, &legs);
        let weight = sim.mass() * crate::physics::gravity::GRAVITY;
        let hand = limbs
            .iter()
            .filter(|l| !l.foot)
            .max_by_key(|l| l.chain.len())
            .expect("a limb that is no foot");
        let at = sim.world_from_body()[hand.contact].translation;
        let contact = [GroundForce {
            joint: hand.contact,
            force: Vec3::new(0.0, 0.3 * weight, 0.0),
            cop: at,
        }];
        let com = sim.root_com();
        let force = Vec3::new(0.05 * weight, 0.05 * weight, 0.0);
        let s = StanceSettings::default();
        let share = carry(&mut sim, &limbs, &contact, com, force, Vec3::ZERO, &s);
        assert_eq!(share.feet.len(), 1);
        let f = share.feet[0].1;
        assert!(f.x > 0.0, "{f}");
        // A point passes no moment: what the pelvis gets is the force's own moment.
        assert!(
            (share.torque - (at - com).cross(f)).length() < 1e-3,
            "{}",
            share.torque
        );
        // Feet only: the hand carries nothing.
        let feet_only = StanceSettings {
            other_bodies: false,
            ..s
        };
        let none = carry(
            &mut sim,
            &limbs,
            &contact,
            com,
            force,
            Vec3::ZERO,
            &feet_only,
        );
        assert!(none.feet.is_empty());
    }

    #[test]
    fn the_trunk_lends_pitch_and_roll_up_to_its_cap() {
        let (mut sim, legs) = standing();
        let h = crate::physics::test_support::humanoid();
        let trunk = trunk(&h, &legs);
        let mgm = sim.mass() * crate::physics::gravity::GRAVITY;
        let s = StanceSettings::default();
        let small = Vec3::new(0.02 * mgm, 0.3 * mgm, -0.03 * mgm);
        let lent = lend_moment(&mut sim, &trunk, small, &s);
        assert!(
            (lent - Vec3::new(small.x, 0.0, small.z)).length() < 1e-3,
            "{lent}"
        );
        let big = Vec3::new(2.0 * mgm, 0.0, 0.0);
        let lent = lend_moment(&mut sim, &trunk, big, &s);
        assert!(
            (lent.length() - s.trunk_moment * mgm).abs() < 1e-2,
            "{lent}"
        );
        // An internal torque: it is not the residual's.
        sim.clear_forces();
        lend_moment(&mut sim, &trunk, big, &s);
        let (_, residual) = sim.applied_root_residual();
        assert!(residual.length() < 1e-3, "{residual}");
        let off = StanceSettings {
            trunk_moment: 0.0,
            ..s
        };
        assert_eq!(lend_moment(&mut sim, &trunk, big, &off), Vec3::ZERO);
        assert_eq!(lend_moment(&mut sim, &[], big, &s), Vec3::ZERO);
    }

    fn sole() -> Sole {
        Sole {
            center: Vec3::new(0.02, -0.05, 0.0),
            along: Vec3::X,
            across: Vec3::Z,
            half_length: 0.09,
            half_width: 0.045,
        }
    }

    #[test]
    fn the_centre_of_pressure_stays_inside_the_sole() {
        let s = StanceSettings {
            sole_use: 1.0,
            ..StanceSettings::default()
        };
        let n = 400.0;
        // The foot turned a quarter turn about the vertical: its length runs along world -Z.
        let foot = Iso3::new(
            glam::Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
            Vec3::new(1.0, 0.05, 2.0),
        );
        let middle = foot.transform_point(sole().center);
        let tilt = |m: Vec3, cop: Vec3| tilt_within_sole(m, n, cop, &foot, Some(&sole()), &s);
        // A small moment passes whole; none asked, none given.
        let small = Vec3::new(3.0, 0.0, -2.0);
        assert!((tilt(small, middle) - small).length() < 1e-4);
        assert_eq!(tilt(Vec3::ZERO, middle), Vec3::ZERO);
        // A large one moves the centre of pressure to the sole's edge and no farther: about
        // world X the lever is the sole's half length (it runs along Z), about Z its half width.
        let big = tilt(Vec3::new(1e4, 0.0, 0.0), middle);
        assert!((big.x - n * 0.09).abs() < 1e-2, "{big}");
        let big = tilt(Vec3::new(0.0, 0.0, 1e4), middle);
        assert!((big.z - n * 0.045).abs() < 1e-2, "{big}");
        // At the toe already (the toe is toward world -Z), it can only move back toward the heel.
        let toe = foot.transform_point(sole().center + Vec3::X * 0.09);
        let out = tilt(Vec3::new(50.0, 0.0, 0.0), toe);
        assert!(out.length() < 1e-3, "{out}");
        let back = tilt(Vec3::new(-10.0, 0.0, 0.0), toe);
        assert!(
            (back - Vec3::new(-10.0, 0.0, 0.0)).length() < 1e-3,
            "{back}"
        );
        // No load, no moment; a foot without a sole moves its centre of pressure `sole_half`.
        assert_eq!(
            tilt_within_sole(small, 0.0, middle, &foot, Some(&sole()), &s),
            Vec3::ZERO
        );
        let boxless = tilt_within_sole(Vec3::new(1e4, 0.0, 0.0), n, middle, &foot, None, &s);
        assert!(
            (boxless.length() - n * s.sole_half).abs() < 1e-2,
            "{boxless}"
        );
    }

    #[test]
    fn a_wrench_the_feet_can_give_is_carried_whole() {
        let (mut sim, legs) = standing();
        let ground = sim.ground_forces(1.0 / 180.0);
        let s = StanceSettings::default();
        let com = sim.root_com();
        let weight = sim.mass() * crate::physics::gravity::GRAVITY;
        // A tenth of the weight pushed up through the feet, with exactly the moment that the
        // ground's forces at the feet's centres of pressure give it in proportion to their load.
        let limbs = limbs(&crate::physics::test_support::humanoid(), &legs);
        let feet: Vec<&GroundForce> = carrying(&limbs, &ground, weight, &s)
            .filter(|(l, _)| l.foot)
            .map(|(_, g)| g)
            .collect();
        assert!(!feet.is_empty());
        let total: f32 = feet.iter().map(|g| g.force.y).sum();
        let force = Vec3::new(0.0, 0.1 * weight, 0.0);
        let torque: Vec3 = feet
            .iter()
            .map(|g| (g.cop - com).cross(force * (g.force.y / total)))
            .sum();
        let share = carry(&mut sim, &limbs, &ground, com, force, torque, &s);
        assert!(
            (share.force - force).length() < 0.02 * weight,
            "{} of {force}",
            share.force
        );
        assert!(
            (share.torque - torque).length() < 0.02 * weight * s.lever,
            "{} of {torque}",
            share.torque
        );
        // A moment the soles cannot give: the legs carry what the soles allow, the rest is left.
        let twist = Vec3::new(5.0 * weight, 0.0, 0.0);
        let share = carry(&mut sim, &limbs, &ground, com, Vec3::ZERO, twist, &s);
        assert!(
            share.torque.x > 0.0 && share.torque.x < 0.5 * twist.x,
            "{}",
            share.torque
        );
    }

    #[test]
    fn the_six_by_six_solve_is_the_least_squares() {
        use rapier3d::na::{DMatrix, DVector};
        let (sim, legs) = standing();
        let ground = sim.ground_forces(1.0 / 180.0);
        let s = StanceSettings::default();
        let weight = sim.mass() * crate::physics::gravity::GRAVITY;
        let limbs = limbs(&crate::physics::test_support::humanoid(), &legs);
        let foot = |leg: &Leg| limbs.iter().find(|l| l.contact == leg.ankle).expect("foot");
        let mut stance: Vec<(&Limb, &GroundForce)> = carrying(&limbs, &ground, weight, &s)
            .filter(|(l, _)| l.foot)
            .collect();
        assert!(!stance.is_empty(), "a foot stands");
        // A second foot, made up, so that the shares of two feet are checked too.
        let other = GroundForce {
            joint: legs[1].ankle,
            force: Vec3::new(0.0, 150.0, 0.0),
            cop: stance[0].1.cop + Vec3::new(0.3, 0.0, 0.2),
        };
        if stance.len() == 1 {
            let leg = if stance[0].0.contact == legs[0].ankle {
                &legs[1]
            } else {
                &legs[0]
            };
            stance.push((foot(leg), &other));
        }
        let n = 6 * stance.len();
        let com = sim.root_com();
        let wrench = (Vec3::new(30.0, 120.0, -20.0), Vec3::new(40.0, -10.0, 25.0));
        let got = solve_wrench(&stance, com, wrench, weight, &s);
        // The normal equations of the whole problem, 6 unknowns a foot, solved directly.
        let (fu, tu) = (1.0 / weight, 1.0 / (weight * s.lever));
        let mut a = DMatrix::<f32>::zeros(6, n);
        let mut lhs_reg = DMatrix::<f32>::zeros(n, n);
        for (i, (leg, g)) in stance.iter().enumerate() {
            let block = foot_map(g.cop - com, fu, tu);
            let w = inverse_weights(leg, g, &s);
            for r in 0..6 {
                for c in 0..6 {
                    a[(r, 6 * i + c)] = block[(r, c)];
                }
                lhs_reg[(6 * i + r, 6 * i + r)] = 1.0 / w[r];
            }
        }
        let (f, t) = wrench;
        let b = DVector::from_vec(vec![
            f.x * fu,
            f.y * fu,
            f.z * fu,
            t.x * tu,
            t.y * tu,
            t.z * tu,
        ]);
        let lhs = a.transpose() * &a + lhs_reg;
        let x = lhs.lu().solve(&(a.transpose() * b)).expect("solve");
        for (i, (fi, mi)) in got.iter().enumerate() {
            let want_f = Vec3::new(x[6 * i], x[6 * i + 1], x[6 * i + 2]);
            let want_m = Vec3::new(x[6 * i + 3], x[6 * i + 4], x[6 * i + 5]);
            assert!(
                (*fi - want_f).length() < 1e-2 * (1.0 + want_f.length()),
                "{fi} vs {want_f}"
            );
            assert!(
                (*mi - want_m).length() < 1e-2 * (1.0 + want_m.length()),
                "{mi} vs {want_m}"
            );
        }
    }
}

//! The imitation policy `pi` of the projection `P_pi` (Sec. 3.2): what it sees ([`Observation`]),
//! what it asks for ([`Action`]: PD targets for every joint and a target for the root's residual
//! actuator), the [`Policy`] trait, and the tracking controller [`TrackingPolicy`] (a learned
//! policy can replace it without touching the projection).

use glam::Vec3;

use super::character::{PoseVelocity, RootTarget};
use super::gravity::GRAVITY;
use super::planting::{FootPlanter, PlantSettings, capture_error, frames_to_landing};
use crate::humanoid::Humanoid;
use crate::motion::{JointValue, Pose};

/// What a policy sees at each physics step.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// The character.
    pub humanoid: &'a Humanoid,
    /// The reference frame being tracked (the next one).
    pub frame: usize,
    /// Physics step within the frame.
    pub substep: usize,
    /// The simulated pose now.
    pub pose: &'a Pose,
    /// The pelvis centre of mass (world) and its linear and angular velocity.
    pub root_com: Vec3,
    /// Linear velocity of the pelvis centre of mass (m/s).
    pub root_linear: Vec3,
    /// Angular velocity of the pelvis (rad/s).
    pub root_angular: Vec3,
    /// The reference pose to reach.
    pub reference: &'a Pose,
    /// Its velocity.
    pub reference_velocity: &'a PoseVelocity,
    /// The reference pelvis centre of mass (world).
    pub reference_com: Vec3,
    /// Which of the reference's sole points stand in this frame, where the motion says so (a
    /// generated motion's contact labels, [`crate::contact::FootContacts::frame`]; `None`: read
    /// them off its kinematics).
    pub contacts: Option<&'a [bool]>,
    /// The contact flags of the frames after this one, to the motion's end, where the motion has
    /// them (`contacts.len()` a frame; empty without): a policy may look ahead, since the
    /// projection tracks a whole motion known in advance.
    pub contacts_ahead: &'a [bool],

    /// Total mass (kg).
    pub mass: f32,
    /// The motion's frame rate (frames per second).
    pub fps: f32,
}

/// What a policy asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct Action {
    /// PD target per animated joint.
    pub targets: Vec<JointValue>,
    /// Feed-forward rate per animated joint (as in [`PoseVelocity::joints`]).
    pub target_rates: Vec<Vec3>,
    /// Where the residual actuator should pull the root.
    pub root: RootTarget,
}

impl Action {
    /// This action (the targets of frame `t`) seen from `alpha` of the way from `previous` (frame
    /// `t - 1`'s): each spherical joint's target `slerp(q_{t-1}, q_t, alpha)`, each revolute one
    /// `theta_{t-1} + alpha (theta_t - theta_{t-1})`, the root's centre of mass `c_{t-1} + alpha
    /// (c_t - c_{t-1})` and its rotation `slerp(R_{t-1}, R_t, alpha)`. The feed-forward rates and
    /// the root's velocities stay this action's (the reference's velocity at `t`). `alpha` is
    /// clamped to `[0, 1]`; a joint whose kind differs between the two keeps this action's target
    /// ([`JointValue::lerp`]).
    /// See [`super::ProjectionConfig::target_lead`].
    pub(crate) fn blended_from(mut self, previous: &Action, alpha: f32) -> Action {
        let alpha = if alpha.is_finite() {
            alpha.clamp(0.0, 1.0)
        } else {
            1.0
        };
        for (now, before) in self.targets.iter_mut().zip(&previous.targets) {
            *now = before.lerp(now, alpha).unwrap_or(*now);
        }
        self.root.com = previous.root.com.lerp(self.root.com, alpha);
        self.root.rot = previous.root.rot.slerp(self.root.rot, alpha).normalize();
        self
    }
}

/// An imitation policy: a tracking controller now, a learned MLP later.
pub trait Policy {
    /// The action for this physics step.
    fn act(&mut self, obs: &Observation) -> Action;
    /// Forget any state: called at the start of a projection and after every reset.
    fn reset(&mut self) {}
    /// Called after [`Policy::reset`] when a segment starts inside the motion
    /// ([`ProjectionConfig::segments`]), with the reference frames the segment before it
    /// tracks: a policy with a memory of the reference (the foot planter's) takes them in, so that
    /// it starts the segment in the state it would have had tracking the whole motion.
    ///
    /// [`ProjectionConfig::segments`]: super::ProjectionConfig::segments
    /// `contacts` holds each frame's contact flags where the motion has them (as
    /// [`Observation::contacts`]).
    fn warm_start(
        &mut self,
        _h: &Humanoid,
        _frames: &[Pose],
        _contacts: &[Option<&[bool]>],
        _fps: f32,
    ) {
    }
    /// The horizontal shift of the root that the policy's targets carry now, and its rate (m,
    /// m/s): a segment that starts inside the motion starts its body shifted so, after
    /// [`Policy::warm_start`], where a simulation of the whole motion would be rather than at the
    /// reference (the foot planter's root follow, [`FootPlanter::root_shift`]). Zero by default.
    fn root_shift(&self) -> (Vec3, Vec3) {
        (Vec3::ZERO, Vec3::ZERO)
    }
    /// A fresh copy for another thread, if the policy can be copied: a projection in several
    /// segments ([`ProjectionConfig::segments`]) runs one copy per segment, and runs in one
    /// segment when this is `None`.
    fn fork(&self) -> Option<Box<dyn Policy + Send>> {
        None
    }
}

/// The tracking controller: PD targets are the reference's next pose with its velocities as
/// feed-forward, and the root target is the reference's pelvis (centre of mass, rotation and their
/// velocities), so that the residual wrench comes from the root's position and orientation error.
///
/// By default ([`TrackingPolicy::new`]) the targets' legs are first re-solved by
/// [`FootPlanter`] so that the reference's stance feet do not slide: a reference whose planted
/// feet slide would otherwise drag the character's feet along the ground (the residual wrench is
/// stronger than friction). [`TrackingPolicy::raw`] imitates the reference as it is
/// (docs/decisions.md, "Foot planting on").
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingPolicy {
    plant: Option<PlantSettings>,
    planter: Option<FootPlanter>,
    /// The planted joint targets of the frame last seen, with the root's shift and its rate.
    cached: Option<(usize, Planted)>,
}

/// The foot planter's answer for one frame.
#[derive(Debug, Clone, PartialEq)]
struct Planted {
    joints: Vec<JointValue>,
    shift: Vec3,
    shift_rate: Vec3,
}

impl Default for TrackingPolicy {
    /// The same as [`TrackingPolicy::new`]: foot planting on.
    fn default() -> Self {
        Self::new()
    }
}

impl TrackingPolicy {
    /// The tracking controller with foot planting.
    pub fn new() -> Self {
        Self::with_planting(Some(PlantSettings::default()))
    }

    /// The tracking controller without foot planting: the targets are the reference itself.
    pub fn raw() -> Self {
        Self::with_planting(None)
    }

    /// With the given foot-planting settings (`None`: none).
    pub fn with_planting(plant: Option<PlantSettings>) -> Self {
        Self {
            plant,
            planter: None,
            cached: None,
        }
    }

    /// The planter, made on first use.
    fn planter<'a>(
        planter: &'a mut Option<FootPlanter>,
        settings: PlantSettings,
        h: &Humanoid,
        fps: f32,
    ) -> &'a mut FootPlanter {
        planter.get_or_insert_with(|| FootPlanter::new(h, settings, fps))
    }

    fn targets(&mut self, obs: &Observation) -> Planted {
        let Some(settings) = self.plant else {
            return Planted {
                joints: obs.reference.joints.clone(),
                shift: Vec3::ZERO,
                shift_rate: Vec3::ZERO,
            };
        };
        let planter = Self::planter(&mut self.planter, settings, obs.humanoid, obs.fps);
        match &self.cached {
            Some((frame, planted)) if *frame == obs.frame => planted.clone(),
            _ => {
                // The capture-point error against the target (the reference's pelvis velocity,
                // with the root's follow).
                let target_velocity = target_com_velocity(obs, planter.root_shift().1);
                let error =
                    capture_error(obs.root_linear, target_velocity, obs.root_com.y, GRAVITY);
                let told = obs.contacts.map(leg_stance);
                let landing = landing_ahead(obs, told.as_ref().map_or(0, Vec::len), &settings);
                let joints = planter
                    .plant_balanced(
                        obs.humanoid,
                        obs.reference,
                        error,
                        told.as_deref(),
                        &landing,
                    )
                    .joints;
                let (shift, shift_rate) = planter.root_shift();
                let planted = Planted {
                    joints,
                    shift,
                    shift_rate,
                };
                self.cached = Some((obs.frame, planted.clone()));
                planted
            }
        }
    }
}

/// In how many frames each of `legs` legs lands, as the motion's contact labels ahead say
/// ([`frames_to_landing`]; none without labels).
fn landing_ahead(obs: &Observation, legs: usize, settings: &PlantSettings) -> Vec<Option<usize>> {
    let points = obs.contacts.map_or(0, <[bool]>::len);
    if points == 0 || legs == 0 {
        return Vec::new();
    }
    frames_to_landing(
        legs,
        obs.contacts_ahead.chunks(points).map(leg_stance),
        settings,
    )
}

/// Each leg's stance from its sole points' contact flags (heel, toe): standing on either.
fn leg_stance(flags: &[bool]) -> Vec<bool> {
    flags
        .chunks(crate::foot_contacts::POINTS_PER_FOOT)
        .map(|foot| foot.iter().any(|&c| c))
        .collect()
}

/// The velocity of the root's target, the reference pelvis's centre of mass shifted with the
/// planted feet: `v_ref + w_ref x (c_ref - p_ref) + dr/dt` (the root's linear and angular
/// velocity carried to the centre of mass `c_ref`, plus the shift's rate `dr/dt`).
fn target_com_velocity(obs: &Observation, shift_rate: Vec3) -> Vec3 {
    let v = obs.reference_velocity;
    v.root_linear
        + v.root_angular
            .cross(obs.reference_com - obs.reference.root_pos)
        + shift_rate
}

impl Policy for TrackingPolicy {
    fn fork(&self) -> Option<Box<dyn Policy + Send>> {
        Some(Box::new(Self::with_planting(self.plant)))
    }

    fn reset(&mut self) {
        if let Some(p) = &mut self.planter {
            p.reset();
        }
        self.cached = None;
    }

    fn warm_start(
        &mut self,
        h: &Humanoid,
        frames: &[Pose],
        contacts: &[Option<&[bool]>],
        fps: f32,
    ) {
        if let Some(settings) = self.plant {
            let planter = Self::planter(&mut self.planter, settings, h, fps);
            for (i, f) in frames.iter().enumerate() {
                let told = contacts.get(i).copied().flatten().map(leg_stance);
                planter.plant_balanced(h, f, Vec3::ZERO, told.as_deref(), &[]);
            }
        }
        self.cached = None;
    }

    fn root_shift(&self) -> (Vec3, Vec3) {
        self.planter
            .as_ref()
            .map_or((Vec3::ZERO, Vec3::ZERO), FootPlanter::root_shift)
    }

    /// The planted pose's joints as PD targets and the reference's root, shifted with the
    /// planted feet ([`FootPlanter::root_shift`]), as the root's target.
    fn act(&mut self, obs: &Observation) -> Action {
        let v = obs.reference_velocity;
        let planted = self.targets(obs);
        let lin_vel = target_com_velocity(obs, planted.shift_rate);
        Action {
            targets: planted.joints,
            target_rates: v.joints.clone(),
            root: RootTarget {
                com: obs.reference_com + planted.shift,
                rot: obs.reference.root_rot,
                lin_vel,
                ang_vel: v.root_angular,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn action(angle: f32, yaw: f32, x: f32) -> Action {
        let rot = glam::Quat::from_rotation_y(yaw);
        Action {
            targets: vec![JointValue::Angle(angle), JointValue::Rot(rot)],
            target_rates: vec![Vec3::splat(angle); 2],
            root: RootTarget {
                com: Vec3::new(x, 1.0, 0.0),
                rot,
                lin_vel: Vec3::splat(x),
                ang_vel: Vec3::splat(yaw),
            },
        }
    }

    #[test]
    fn a_blended_action_lies_between_the_frames_targets() {
        let (before, now) = (action(0.2, 0.4, 1.0), action(0.6, 1.2, 2.0));
        // alpha 1 is the frame's own action, bit for bit; alpha 0 the previous frame's targets.
        assert_eq!(now.clone().blended_from(&before, 1.0), now);
        let start = now.clone().blended_from(&before, 0.0);
        assert_eq!(start.targets[0], JointValue::Angle(0.2));
        assert!((start.root.com - before.root.com).length() < 1e-6);
        // A quarter of the way: angles, rotations and the root move a quarter, rates stay.
        let q = now.clone().blended_from(&before, 0.25);
        let JointValue::Angle(a) = q.targets[0] else {
            panic!("revolute target")
        };
        assert!((a - 0.3).abs() < 1e-6, "{a}");
        let JointValue::Rot(r) = q.targets[1] else {
            panic!("spherical target")
        };
        assert!(r.angle_between(glam::Quat::from_rotation_y(0.6)) < 1e-5);
        assert!((q.root.com.x - 1.25).abs() < 1e-6);
        assert!(q.root.rot.angle_between(glam::Quat::from_rotation_y(0.6)) < 1e-5);
        assert_eq!(q.target_rates, now.target_rates);
        assert_eq!(
            (q.root.lin_vel, q.root.ang_vel),
            (now.root.lin_vel, now.root.ang_vel)
        );
        // Out of range or NaN: clamped, the frame's own action for NaN.
        assert_eq!(now.clone().blended_from(&before, 7.0), now);
        assert_eq!(now.clone().blended_from(&before, f32::NAN), now);
    }

    #[test]
    fn default_plants_feet() {
        assert_eq!(TrackingPolicy::default(), TrackingPolicy::new());
        assert_ne!(TrackingPolicy::default(), TrackingPolicy::raw());
    }
}

//! Foot planting: the reference pose with its stance feet held where they landed, by two-bone leg
//! inverse kinematics. The tracking policy imitates this pose instead of the raw reference, so a
//! reference whose planted feet slide does not drag the simulated feet along the ground.
//!
//! Per leg (a `*_hip` spherical, `*_knee` revolute and `*_ankle` spherical chain), frame by frame:
//! - the foot is in **stance** while the reference foot's lowest point is below
//!   [`PlantSettings::contact_height`] and its slip as the shifted body carries it (`s_t + dr/dt
//!   / fps`, with `r` the root's follow below; smoothed, [`PlantSettings::smoothing`]) is
//!   slower than [`PlantSettings::contact_speed`]; it leaves stance above
//!   [`PlantSettings::release_height`] or [`PlantSettings::release_speed`] (height alone is not
//!   enough: DeepMimic's walk skims the ground at 2-3 m/s before its heel strikes);
//! - in stance the foot's slip is cancelled: `delta_t = delta_{t-1} - s_t`, where `s_t` is the
//!   horizontal displacement of the reference foot's lowest point carried as a material point of
//!   the foot from `t-1` to `t` (the same displacement as the skate metric,
//!   [`crate::physics::metrics`]), so the planted foot `T(delta_t) * world_from_foot_ref` does not slide;
//!   `|delta_t|` is capped at [`PlantSettings::max_correction`] (5 cm; 8 cm for a given motion,
//!   2 cm for a generated one whose root follows its feet, [`FOLLOWED_CORRECTION`]), beyond which the foot
//!   slides with the reference: an uncapped correction also planted the feet of generated motions
//!   that slide a lot, and moved their legs so far from the data that the FID of `physdiff eval`
//!   rose from 1.80 to 2.53 (capped: 1.75, phys-err 21.2 instead of 19.5 mm; `--methods
//!   none,end4space1`, 2026-12-14);
//! - a swing foot skimming the ground faster than [`PlantSettings::contact_speed`] is lifted to
//!   [`PlantSettings::clearance`], so that it does not land while still swinging, and a planted
//!   foot the leg cannot reach any more is lifted and brought back through the air;
//! - out of stance `delta` decays by [`PlantSettings::release_decay`] per frame, so that the
//!   swing leg returns smoothly to the reference;
//! - the leg is solved for the ankle at `ankle_ref + delta` and the reference foot's world
//!   rotation ([`solve_leg`]), from the reference pelvis.
//!
//! - **the root follows the feet** (optional, [`PlantSettings::following`]; off by default): what
//!   a held foot's correction would need beyond the cap moves the whole body instead, so that a
//!   body drifting faster than its gait lags behind the reference rather than dragging its feet:
//!   with `w_i = delta_{t-1,i} - s_{t,i} - g r_{t-1}` the correction foot `i` wants, the root's
//!   horizontal shift is `r_t = (1 - g) r_{t-1} + f mean_i (w_i - clamp(w_i))` (mean over the
//!   feet beyond the cap, `f` = [`PlantSettings::root_follow`], `g` =
//!   [`PlantSettings::root_return`]: the body also walks back towards the reference as far as
//!   the legs can hold the feet through it), and each held foot keeps `delta_{t,i} = clamp(w_i -
//!   f mean_i (w_i - clamp(w_i)))`. Only while the body stands on its feet (pelvis above
//!   [`PlantSettings::follow_height`] leg lengths over the lowest foot); with no foot held the
//!   shift coasts at its last rate, fading by [`PlantSettings::root_coast`] a frame (a gap
//!   between two stances keeps the body's speed). The policy's root target moves with it.
//!
//! - **balance by stepping** (optional, [`PlantSettings::balance_gain`]; off by default, as it
//!   measured no better): the swing feet land where the simulated body's capture point asks
//!   rather than where the reference puts them ([`FootPlanter::plant_balanced`]).
//!
//! This is kinematic foot-skate clean-up (Kovar et al. 2002) used as the policy's target: the
//! simulation still decides what happens, and the root residual still pulls the pelvis toward
//! the (shifted) reference.

use glam::{Quat, Vec3};

use crate::contact::CONTACT_HEIGHT;
use crate::fk::{body_lowest_points, forward_kinematics};
use crate::humanoid::{Humanoid, Iso3, JointKind};
use crate::legs::{Leg, legs};
use crate::motion::{JointValue, Pose};

/// Two-bone inverse kinematics of one leg.
///
/// With `v1` the knee's offset in the hip frame, `v2` the ankle's offset in the knee frame and
/// `R(theta)` the knee's rotation about its axis `n` (`v2` perpendicular to `n`), the ankle sits at
/// `|v1 + R(theta) v2|^2 = |v1|^2 + |v2|^2 + 2 (a cos theta + b sin theta)` from the hip, with
/// `a = v1 . v2`, `b = v1 . (n x v2)`. The knee angle solves that for the distance `d` to the
/// target (clamped to what the leg reaches; of the two solutions, the one within the knee's limits
/// nearest the current angle). The hip then turns by the smallest rotation that points the leg at
/// the target (so the knee's plane stays as close to the current one as possible), and the ankle
/// takes whatever rotation gives the foot the world rotation `foot_rot`.
///
/// `world_from_pelvis` places the hip's parent; `hip`, `knee` and `ankle` are the current values.
/// Returns the new `(hip, knee, ankle)`, or `None` when the leg's geometry does not allow it (a
/// knee axis not perpendicular to the shank, zero-length bones, non-finite input).
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_leg(
    h: &Humanoid,
    leg: &Leg,
    world_from_pelvis: &Iso3,
    hip: Quat,
    knee: f32,
    ankle_target: Vec3,
    foot_rot: Quat,
) -> Option<(Quat, f32, Quat)> {
    let joints = h.joints();
    let JointKind::Revolute { axis, lower, upper } = joints[leg.knee].kind else {
        return None;
    };
    let v1 = joints[leg.knee].offset;
    let v2 = joints[leg.ankle].offset;
    let (l1, l2) = (v1.length(), v2.length());
    if l1 < 1e-4 || l2 < 1e-4 || v2.dot(axis).abs() > 1e-3 * l2 {
        return None;
    }
    let hip_pos = world_from_pelvis.transform_point(joints[leg.hip].offset);
    let to_target = ankle_target - hip_pos;
    let reach = l1 + l2 - 1e-6;
    let shortest = (l1 - l2).abs() * 1.001 + 1e-4;
    let d = to_target.length().clamp(shortest, reach);
    let (a, b) = (v1.dot(v2), v1.dot(axis.cross(v2)));
    let rho = (a * a + b * b).sqrt();
    let c = ((d * d - l1 * l1 - l2 * l2) / 2.0 / rho.max(1e-9)).clamp(-1.0, 1.0);
    let phi = b.atan2(a);
    let spread = c.acos();
    let candidates = [phi + spread, phi - spread].map(crate::motion::wrap_angle);
    let nearer = |x: &f32, y: &f32| (x - knee).abs().total_cmp(&(y - knee).abs());
    let new_knee = candidates
        .into_iter()
        .filter(|x| (lower - 1e-3..=upper + 1e-3).contains(x))
        .min_by(nearer)
        .unwrap_or_else(|| {
            // Neither within the limits: the nearer one, clamped.
            let best = candidates.into_iter().min_by(nearer).unwrap_or(knee);
            best.clamp(lower, upper)
        });
    let knee_rot = Quat::from_axis_angle(axis, new_knee);
    let leg_vector = world_from_pelvis.rotation * hip * (v1 + knee_rot * v2);
    let (from, to) = (
        leg_vector.normalize_or_zero(),
        to_target.normalize_or_zero(),
    );
    let turn = if from == Vec3::ZERO || to == Vec3::ZERO {
        Quat::IDENTITY
    } else {
        Quat::from_rotation_arc(from, to)
    };
    let pelvis = world_from_pelvis.rotation;
    let new_hip = (pelvis.inverse() * turn * pelvis * hip).normalize();
    let world_from_shank = pelvis * new_hip * knee_rot;
    let new_ankle = (world_from_shank.inverse() * foot_rot).normalize();
    let ok = new_hip.is_finite() && new_knee.is_finite() && new_ankle.is_finite();
    ok.then_some((new_hip, new_knee, new_ankle))
}

/// The largest stance correction of a generated motion whose root follows its planted feet
/// ([`PlantSettings::following`]; m). 2 cm by measurement (`physdiff eval --bandai-namco DATA
/// --seeds 8 --methods none,end4space1`, 280 samples, the 360-minute model, eta 0.8, 2026-12-16;
/// `end4space1`'s FID / content accuracy / phys-err / resets per sample; `none`: FID 1.64, 81.8
/// %): 5 cm (before) 1.94 / 74.6 % / 12.21 mm / 0.89; 3 cm 1.88 / 76.1 / 12.00 / 0.81; **2 cm
/// 1.88 / 75.7 / 11.95 / 0.79**; 1.5 cm 1.86 / 76.8 / 12.00 / 0.85; 0 cm 1.86 / 76.4 / 12.14 /
/// 0.83; 8 cm 2.07 / 75.4 / 12.40 / 0.82. Legs moved farther from the generated ones cost more
/// recognisability than a body that lags; a faster return of the body (`root_return` 0.25
/// instead of 0.1) changed nothing (1.93 / 73.9 / 12.47 / 0.86).
pub const FOLLOWED_CORRECTION: f32 = 0.02;

/// Thresholds of foot planting (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantSettings {
    /// A reference foot whose lowest point is below this height (m) enters stance.
    pub contact_height: f32,
    /// ... and when its lowest point moves slower than this (m/s, horizontally).
    pub contact_speed: f32,
    /// A foot in stance leaves it when its lowest point rises above this height (m).
    pub release_height: f32,
    /// ... or moves faster than this (m/s).
    pub release_speed: f32,
    /// Out of stance, the correction shrinks by this factor per frame.
    pub release_decay: f32,
    /// A swing foot (not in stance, faster than `contact_speed`) is lifted so that its lowest
    /// point is at least this high (m). 6.5 cm by default: at 5 cm the swing feet of a body
    /// lagging behind its reference (the root's follow) brushed the ground at 3-4 m/s, and a
    /// drifting walk's skate was 4.5 mm per frame instead of 2.6 (`drifting_body_does_not_drag_
    /// its_feet`); 5 cm for given motions ([`PlantSettings::given`]).
    pub clearance: f32,
    /// Weight of the past in the smoothed slip speed that decides stance.
    pub smoothing: f32,
    /// The largest stance correction (m): beyond it the foot slides with the reference.
    pub max_correction: f32,
    /// A stance foot whose planted place is farther than this (m) beyond the leg's reach steps.
    pub overreach: f32,
    /// A step ends when the correction is smaller than this (m).
    pub step_done: f32,
    /// The fraction of a stance correction beyond `max_correction` that moves the whole body
    /// (0: none, the foot slides with the reference; 1: all of it, the body lags behind it).
    pub root_follow: f32,
    /// The largest horizontal shift of the root behind (or ahead of) the reference (m).
    pub max_root_shift: f32,
    /// The fraction of the shift the body takes back towards the reference per frame while a
    /// foot is in stance (its leg holding the foot through it, within `max_correction`).
    pub root_return: f32,
    /// Without a foot in stance, the shift goes on at its last rate, times this per frame.
    pub root_coast: f32,
    /// The root follows the feet only while the pelvis is higher than this fraction of the leg's
    /// length above the lowest foot.
    pub follow_height: f32,
    /// Balance by stepping: the gain `k` of the capture-point error `e` that moves the swing
    /// feet's landing place by `k (e - clamp(e, deadband))` ([`FootPlanter::plant_balanced`]).
    /// 0 (off, the feet land where the reference puts them) by measurement, 2026-12-16: it made
    /// nothing better. `eval --seeds 8 --methods none,end4space1` (end4space1: phys-err 10.89
    /// mm, 0.69 resets per sample, FID 2.17 without): gain 0.5 11.52 mm, 0.76 resets, FID 2.28;
    /// gain 1 with a 10 cm deadband 11.68 mm, 0.78, FID 2.27; moving the feet on the ground too
    /// (not only in the air) 11.55 mm, 0.76, FID 2.23. `project-clips`: the 20 clips 53.7 ->
    /// 54.5 mm (gain 0.5) and 54.1 mm (gain 1, deadband 10 cm), 2 resets either way; at a
    /// residual budget of 0.1 mg the walk family still falls (gain 0.5: 110-298 mm of tracking
    /// error, 0-1 resets per clip, against 98-257 mm and 1 reset without; gain 1: 121-355 mm,
    /// 0-2): what throws the tracker off there is not where the feet land.
    pub balance_gain: f32,
    /// The part of the capture-point error no step corrects (m).
    pub balance_deadband: f32,
    /// The largest balance offset of a foot (m).
    pub max_balance_step: f32,
    /// Weight of the past in a swing foot's balance offset per frame (the foot moves to its new
    /// landing place over a few frames rather than jumping).
    pub balance_smoothing: f32,
    /// The swing feet step for balance only while the reference's pelvis is higher than this
    /// fraction of the leg's length above its lowest foot (not in a crawl, a roll or a squat).
    pub balance_height: f32,
}

impl PlantSettings {
    /// The planting of a generated motion: the defaults with the root following the planted feet
    /// ([`PlantSettings::followed`]) and a stance correction of at most [`FOLLOWED_CORRECTION`]
    /// (2 cm), so that the legs stay near the generated ones and the body takes the rest.
    pub fn following() -> Self {
        Self {
            max_correction: FOLLOWED_CORRECTION,
            ..Self::default().followed()
        }
    }

    /// These settings with the root following the planted feet ([`PlantSettings::root_follow`]
    /// set to 1) and the swing feet lifted as high as a body lagging behind its reference needs:
    /// the default [`PlantSettings::clearance`] of 6.5 cm, also where these had 5 (a given
    /// motion).
    pub fn followed(self) -> Self {
        Self {
            root_follow: 1.0,
            clearance: Self::default().clearance,
            ..self
        }
    }

    /// The planting of a given motion (a captured clip or a file, tracked where it goes): the
    /// defaults with a stance correction of up to 8 cm ([`PlantSettings::max_correction`]; 5 cm
    /// by default, the cap that keeps the legs of generated motions, whose feet slide much
    /// more, near the data: 8 cm there raised `eval --quick`'s FID 3.20 -> 3.40), and the swing
    /// feet's clearance of 5 cm ([`PlantSettings::clearance`]: 6.5 cm took walker_turn_left1's
    /// tracking error 28 -> 32 mm, over the walk family's 30). Measured 2026-12-16 (`physdiff
    /// project-clips`): the walk family tracks at 24-29 mm (24-31 at 5 cm, 24-28 at 10 cm), its
    /// skate 0.5-0.9 mm per frame (0.5-1.0), the 20 clips 54.2 -> 53.7 mm, 2 resets either way.
    pub fn given() -> Self {
        Self {
            max_correction: 0.08,
            clearance: 0.05,
            ..Self::default()
        }
    }
}

impl Default for PlantSettings {
    fn default() -> Self {
        Self {
            contact_height: 0.02,
            contact_speed: 1.0,
            release_height: 0.03,
            release_speed: 1.5,
            release_decay: 0.7,
            overreach: 0.01,
            step_done: 0.01,
            max_correction: 0.05,
            smoothing: 0.5,
            clearance: 0.065,
            root_follow: 0.0,
            max_root_shift: 10.0,
            root_return: 0.1,
            follow_height: 0.0,
            root_coast: 0.8,
            balance_gain: 0.0,
            balance_deadband: 0.0,
            max_balance_step: 0.2,
            balance_smoothing: 0.5,
            balance_height: 0.6,
        }
    }
}

/// One leg's planting state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct LegState {
    stance: bool,
    /// Exponentially smoothed slip per frame (m).
    smoothed: Vec3,
    /// Released from stance because the leg could not reach: lifted until `delta` is small.
    stepping: bool,
    /// Horizontal correction added to the reference ankle (m).
    delta: Vec3,
    /// Horizontal balance offset added to the ankle: set in swing from the capture-point error,
    /// kept through the stance that follows (the foot stays where it caught the body) (m).
    balance: Vec3,
    /// The reference foot's `world_from_foot` and lowest point in the previous frame.
    previous: Option<(Iso3, Vec3)>,
}

/// Turns a sequence of reference poses into poses whose stance feet do not slide (see the module
/// docs). Stateful: feed it the frames in order; [`FootPlanter::reset`] forgets the past.
#[derive(Debug, Clone, PartialEq)]
pub struct FootPlanter {
    settings: PlantSettings,
    fps: f32,
    legs: Vec<Leg>,
    state: Vec<LegState>,
    /// Hip to ankle of the first leg, stretched (m).
    leg_length: f32,
    /// Horizontal shift of the root (m), and its rate (m/s).
    shift: Vec3,
    shift_rate: Vec3,
}

impl FootPlanter {
    /// A planter for the legs of `h` ([`legs`]; none found: poses pass through unchanged).
    pub fn new(h: &Humanoid, settings: PlantSettings, fps: f32) -> Self {
        let legs = legs(h);
        let state = vec![LegState::default(); legs.len()];
        let leg_length = legs.first().map_or(0.0, |l| l.length(h));
        Self {
            leg_length,
            settings,
            fps,
            legs,
            state,
            shift: Vec3::ZERO,
            shift_rate: Vec3::ZERO,
        }
    }

    /// Forgets every stance and correction.
    pub fn reset(&mut self) {
        self.state.iter_mut().for_each(|s| *s = LegState::default());
        self.shift = Vec3::ZERO;
        self.shift_rate = Vec3::ZERO;
    }

    /// Whether each leg ([`legs`] order) was in stance at the last [`FootPlanter::plant`].
    pub fn stance(&self) -> Vec<bool> {
        self.state.iter().map(|s| s.stance).collect()
    }

    /// The horizontal shift of the root the last [`FootPlanter::plant`] added (m), and its rate
    /// (m/s, the difference to the frame before times the frame rate).
    pub fn root_shift(&self) -> (Vec3, Vec3) {
        (self.shift, self.shift_rate)
    }

    /// The next reference pose with its stance feet kept where they landed: the root shifted
    /// after the feet and the legs re-solved (see the module docs). The same as
    /// [`FootPlanter::plant_balanced`] with no capture-point error.
    pub fn plant(&mut self, h: &Humanoid, reference: &Pose) -> Pose {
        self.plant_balanced(h, reference, Vec3::ZERO, None)
    }

    /// [`FootPlanter::plant`] with the stance of each leg told (in [`crate::legs`] order) rather
    /// than read off the reference's heights and speeds: a leg the motion says stands is in stance
    /// while its lowest point is below [`crate::contact::CONTACT_HEIGHT`] (the labels' own
    /// threshold; a foot the model lifts is not held); one it says swings is not.
    pub fn plant_told(&mut self, h: &Humanoid, reference: &Pose, told: &[bool]) -> Pose {
        self.plant_balanced(h, reference, Vec3::ZERO, Some(told))
    }

    /// [`FootPlanter::plant`], with the swing feet placed to catch the body (balance recovery by
    /// stepping, as foot-placement controllers do: Raibert's hopper, SIMBICON's `d` and `v`
    /// feedback, the capture point of Pratt et al. 2006).
    ///
    /// `capture_error` is the horizontal difference between the simulated body's capture point
    /// and its target's as the swing foot sees it, `e = e_v / omega_0` with `e_v` the pelvis
    /// velocity error and `omega_0 = sqrt(g / z)` the linear inverted pendulum's frequency at
    /// the pelvis height `z` ([`capture_error`]). A body falling ahead of
    /// its target (`e` forward) puts its swing foot that much farther forward, so that the
    /// stance leg that follows pushes it back through the ground instead of the residual
    /// holding it up: while the reference foot is in the air (above [`PlantSettings::
    /// release_height`]; a foot near the ground would be dragged), each swing foot's offset `b`
    /// moves towards `clamp(k (e - clamp(e, deadband)))` ([`PlantSettings::balance_gain`],
    /// [`PlantSettings::balance_deadband`], [`PlantSettings::max_balance_step`]) by `1 - `
    /// [`PlantSettings::balance_smoothing`] a frame: `b_t = s b_{t-1} + (1 - s) aim`; it is kept
    /// while the foot stands, and moves towards the new aim (zero when the body is on target)
    /// once the foot is in the air again. Off by default (see [`PlantSettings::balance_gain`]).
    ///
    /// `told`: each leg's stance as the motion says it ([`FootPlanter::plant_told`]); `None`
    /// reads it off the reference.
    pub fn plant_balanced(
        &mut self,
        h: &Humanoid,
        reference: &Pose,
        capture_error: Vec3,
        told: Option<&[bool]>,
    ) -> Pose {
        let world_from_body = forward_kinematics(h, reference);
        let lows = body_lowest_points(h, &world_from_body);
        let mut out = reference.clone();
        let world_from_pelvis = world_from_body[0];
        // Pass 1, from the reference alone: each foot's slip and whether it is in stance.
        let mut feet: Vec<Option<Foot>> = Vec::with_capacity(self.legs.len());
        for (i, (leg, state)) in self.legs.iter().zip(self.state.iter_mut()).enumerate() {
            let foot = world_from_body[leg.ankle];
            let Some(low) = lows[leg.ankle] else {
                feet.push(None);
                continue;
            };
            let was = state.stance;
            // The reference foot's slip since the previous frame (material lowest point).
            let slip = state.previous.map_or(Vec3::ZERO, |(prev_foot, prev_low)| {
                let material = prev_foot.inverse().transform_point(prev_low);
                let s = foot.transform_point(material) - prev_low;
                Vec3::new(s.x, 0.0, s.z)
            });
            // Decided on a smoothed slip, so that jitter alone does not end a stance, and on
            // the slip of the foot as the shifted body carries it (`s_t + dr/dt / fps`): a body
            // that drifts faster than its gait, and that the root's follow holds back, lands
            // its feet at the gait's speed, not at the drift's.
            let carried = slip + self.shift_rate / self.fps;
            state.smoothed = state.smoothed * self.settings.smoothing
                + carried * (1.0 - self.settings.smoothing);
            let speed = state.smoothed.length() * self.fps;
            let stepping = state.stepping && state.delta.length() > self.settings.step_done;
            state.stepping = stepping;
            let stands = told.and_then(|t| t.get(i).copied());
            state.stance = !stepping
                && if let Some(stands) = stands {
                    stands && low.y < CONTACT_HEIGHT
                } else if was {
                    low.y < self.settings.release_height && speed < self.settings.release_speed
                } else {
                    low.y < self.settings.contact_height && speed < self.settings.contact_speed
                };
            state.previous = Some((foot, low));
            feet.push(Some(Foot {
                world_from_foot: foot,
                low,
                slip,
                speed,
                held: was && state.stance,
            }));
        }
        // The correction each foot held in stance wants: `delta_t = delta_{t-1} - s_t`. What is
        // beyond the cap moves the whole body instead (the root follows the feet), the mean
        // over the feet that overflow: `r_t = r_{t-1} + f mean_i (delta_i - clamp(delta_i))`.
        // While a foot is held, the body also returns towards the reference by a fraction of
        // its shift, `-g r_{t-1}`, as far as the legs can hold the feet through it.
        let cap = self.settings.max_correction;
        let any_held = feet.iter().flatten().any(|f| f.held);
        let returned = if any_held {
            -self.shift * self.settings.root_return
        } else {
            Vec3::ZERO
        };
        let wants: Vec<Option<Vec3>> = self
            .state
            .iter()
            .zip(&feet)
            .map(|(state, foot)| match foot {
                Some(f) if f.held => Some(state.delta - f.slip - returned),
                _ => None,
            })
            .collect();
        let overflows: Vec<Vec3> = wants
            .iter()
            .flatten()
            .map(|w| *w - w.clamp_length_max(cap))
            .filter(|o| *o != Vec3::ZERO)
            .collect();
        // Only a body standing on its feet follows them (not a roll or a crawl, whose feet
        // slide under a body carried by its hands, back or knees).
        let lowest_foot = feet
            .iter()
            .flatten()
            .map(|f| f.low.y)
            .fold(f32::INFINITY, f32::min);
        let upright = world_from_pelvis.translation.y - lowest_foot
            > self.settings.follow_height * self.leg_length;
        let follow = if upright {
            self.settings.root_follow
        } else {
            0.0
        };
        // The swing feet's balance target (only for a body on its feet).
        let balancing = self.settings.balance_gain > 0.0
            && world_from_pelvis.translation.y - lowest_foot
                > self.settings.balance_height * self.leg_length;
        let balance_aim = if balancing {
            let e = Vec3::new(capture_error.x, 0.0, capture_error.z);
            let e = e - e.clamp_length_max(self.settings.balance_deadband);
            let aim =
                (e * self.settings.balance_gain).clamp_length_max(self.settings.max_balance_step);
            if aim.is_finite() { aim } else { Vec3::ZERO }
        } else {
            Vec3::ZERO
        };
        let before = self.shift;
        self.shift += returned;
        if !any_held {
            // No foot holds the body: it coasts on at its last shift rate, fading (a short gap
            // between two stances in a gait, or a flight, keeps the body's horizontal velocity).
            self.shift += self.shift_rate * self.settings.root_coast / self.fps;
        }
        if !overflows.is_empty() {
            let mean = overflows.iter().sum::<Vec3>() / overflows.len() as f32;
            self.shift =
                (self.shift + mean * follow).clamp_length_max(self.settings.max_root_shift);
        }
        let moved = self.shift - before;
        // The part of the move the overflowing feet asked for (`returned` is already in `want`).
        let followed = moved - returned;
        self.shift_rate = if any_held {
            moved * self.fps
        } else {
            self.shift_rate * self.settings.root_coast
        };
        out.root_pos += self.shift;
        // Pass 2: each leg's correction, relative to the shifted body.
        for (((leg, state), foot), want) in self
            .legs
            .iter()
            .zip(self.state.iter_mut())
            .zip(feet)
            .zip(wants)
        {
            let Some(Foot {
                world_from_foot: foot,
                low,
                speed,
                ..
            }) = foot
            else {
                continue;
            };
            if state.stance {
                if let Some(want) = want {
                    // What the body's follow took is off the foot's correction; a correction
                    // still larger than the cap lets the foot slide with the reference.
                    state.delta = (want - followed).clamp_length_max(cap);
                }
                // Out of the leg's reach: step, i.e. lift the foot and bring it back to the
                // reference through the air.
                let hip = world_from_pelvis.transform_point(h.joints()[leg.hip].offset);
                if (foot.translation + state.delta + state.balance - hip).length()
                    > leg.length(h) + self.settings.overreach
                {
                    state.stance = false;
                    state.stepping = true;
                }
            }
            if !state.stance {
                state.delta *= self.settings.release_decay;
                // Only a foot in the air moves to its new landing place: one near the ground
                // keeps its offset (moving it would drag it).
                if low.y > self.settings.release_height {
                    let keep = self.settings.balance_smoothing;
                    state.balance = state.balance * keep + balance_aim * (1.0 - keep);
                }
            }
            if state.delta.length_squared() < 1e-8 {
                state.delta = Vec3::ZERO;
            }
            if state.balance.length_squared() < 1e-8 {
                state.balance = Vec3::ZERO;
            }
            // A swing foot skimming the ground fast, or stepping, is lifted to the clearance
            // height.
            let lift = if state.stepping || (!state.stance && speed >= self.settings.contact_speed)
            {
                (self.settings.clearance - low.y).max(0.0)
            } else {
                0.0
            };
            let correction = state.delta + state.balance + Vec3::Y * lift;
            if correction == Vec3::ZERO {
                continue;
            }
            let [hs, ks, as_] = leg.slots;
            let (JointValue::Rot(hip), JointValue::Angle(knee)) = (out.joints[hs], out.joints[ks])
            else {
                continue;
            };
            // Solved in the reference's place: the shift moves the whole body rigidly, so the
            // joint angles are the same.
            if let Some((hip, knee, ankle)) = solve_leg(
                h,
                leg,
                &world_from_pelvis,
                hip,
                knee,
                foot.translation + correction,
                foot.rotation,
            ) {
                out.joints[hs] = JointValue::Rot(hip);
                out.joints[ks] = JointValue::Angle(knee);
                out.joints[as_] = JointValue::Rot(ankle);
            }
        }
        out
    }
}

/// The horizontal capture-point error of a body against its target, as the swing foot sees it
/// (the input of [`FootPlanter::plant_balanced`]): `e = (v - v*) / omega_0`, `omega_0 = sqrt(g /
/// z)`, with `v` the body's pelvis velocity, `v*` its target's and `z` the pelvis height above
/// the ground (`y = 0`; at least 0.1 m). The capture point of the linear inverted pendulum is `x +
/// v / omega_0` (Pratt et al. 2006, "Capture point"); its position part `x - x*` is left out
/// because the PD targets place the foot relative to the simulated pelvis already (a body 5 cm
/// ahead of its target lands its foot 5 cm ahead), so that only the velocity's part moves the
/// landing place. Not finite (a blown-up body): zero.
pub fn capture_error(velocity: Vec3, target_velocity: Vec3, height: f32, gravity: f32) -> Vec3 {
    let omega = (gravity / height.max(0.1)).sqrt();
    let e = (velocity - target_velocity) / omega;
    let e = Vec3::new(e.x, 0.0, e.z);
    if e.is_finite() { e } else { Vec3::ZERO }
}

/// One foot of the reference in one frame, as [`FootPlanter::plant`]'s first pass saw it.
#[derive(Debug, Clone, Copy)]
struct Foot {
    world_from_foot: Iso3,
    /// Its lowest point (world).
    low: Vec3,
    /// The horizontal slip of that point since the frame before.
    slip: Vec3,
    /// The smoothed slip speed (m/s).
    speed: f32,
    /// In stance in this frame and the one before.
    held: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::asset::load_humanoid;
    use crate::formats::deepmimic::read_deepmimic;
    use crate::motion::Motion;
    use crate::physics::metrics::physics_metrics;

    fn root() -> std::path::PathBuf {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
    }

    fn humanoid() -> Humanoid {
        load_humanoid(&root().join("assets/humanoid.glb")).expect("the humanoid asset")
    }

    fn walk(h: &Humanoid) -> Motion {
        let path = root().join("assets/clips/deepmimic/walk.txt");
        read_deepmimic(&path, h).expect("walk clip").looped(
            30.0,
            4.0,
            false,
            0.3,
            Default::default(),
        )
    }

    #[test]
    fn finds_both_legs() {
        let h = humanoid();
        let legs = legs(&h);
        assert_eq!(legs.len(), 2);
        for l in legs {
            assert!(h.joints()[l.ankle].name.ends_with("ankle"));
        }
    }

    #[test]
    fn ik_gives_back_the_reference_leg_and_reaches_a_moved_ankle() {
        let h = humanoid();
        let m = walk(&h);
        for pose in m.frames.iter().step_by(7) {
            let wfb = forward_kinematics(&h, pose);
            for leg in legs(&h) {
                let [hs, ks, as_] = leg.slots;
                let (JointValue::Rot(hip), JointValue::Angle(knee), JointValue::Rot(ankle)) =
                    (pose.joints[hs], pose.joints[ks], pose.joints[as_])
                else {
                    panic!("leg joint kinds");
                };
                let foot = wfb[leg.ankle];
                // Onto its own ankle: the same leg.
                let (h2, k2, a2) = solve_leg(
                    &h,
                    &leg,
                    &wfb[0],
                    hip,
                    knee,
                    foot.translation,
                    foot.rotation,
                )
                .expect("solvable");
                assert!(
                    h2.angle_between(hip) < 2e-3,
                    "hip {} knee {knee} k2 {k2}",
                    h2.angle_between(hip)
                );
                assert!((k2 - knee).abs() < 2e-3, "knee {k2} vs {knee}");
                assert!(
                    a2.angle_between(ankle) < 3e-3,
                    "ankle {}",
                    a2.angle_between(ankle)
                );
                // Onto a moved ankle: reached, foot rotation kept.
                let target = foot.translation + Vec3::new(0.06, 0.03, -0.04);
                let (h3, k3, a3) = solve_leg(&h, &leg, &wfb[0], hip, knee, target, foot.rotation)
                    .expect("solvable");
                let mut moved = pose.clone();
                moved.joints[hs] = JointValue::Rot(h3);
                moved.joints[ks] = JointValue::Angle(k3);
                moved.joints[as_] = JointValue::Rot(a3);
                let w2 = forward_kinematics(&h, &moved);
                let reached = (w2[leg.ankle].translation - target).length();
                if (target - wfb[leg.hip].translation).length() < 0.8 {
                    assert!(reached < 1e-3, "ankle missed by {reached} m");
                }
                assert!(w2[leg.ankle].rotation.angle_between(foot.rotation) < 3e-3);
            }
        }
    }

    /// The walk lowered so that its median lowest point is on the ground (it floats ~5 mm).
    fn grounded(h: &Humanoid, m: &Motion) -> Motion {
        let mut low = crate::physics::metrics::lowest_heights(h, m);
        low.sort_by(f32::total_cmp);
        let mut out = m.clone();
        let dy = low[low.len() / 2];
        out.frames.iter_mut().for_each(|f| f.root_pos.y -= dy);
        out
    }

    fn planted(h: &Humanoid, m: &Motion) -> Motion {
        let mut planter = FootPlanter::new(h, PlantSettings::default(), m.fps);
        let mut out = m.clone();
        for f in &mut out.frames {
            *f = planter.plant(h, f);
        }
        out
    }

    /// `m` with its root swaying 3 cm forward and back at 1.5 Hz: its stance feet slide.
    fn swaying(m: &Motion) -> Motion {
        let mut out = m.clone();
        for (t, f) in out.frames.iter_mut().enumerate() {
            f.root_pos.x += 0.03 * (std::f32::consts::TAU * 1.5 * t as f32 / m.fps).sin();
        }
        out
    }

    #[test]
    fn planted_feet_of_a_swaying_walk_do_not_slide() {
        let h = humanoid();
        let m = grounded(&h, &walk(&h));
        let swaying = swaying(&m);
        let before = physics_metrics(&h, &swaying).skate_mm;
        let after = physics_metrics(&h, &planted(&h, &swaying)).skate_mm;
        assert!(
            before > 3.0 && after < 0.2 * before,
            "skate {before} -> {after}"
        );
    }

    /// Told which feet stand (the contact labels a model predicts), the planter holds those and
    /// no others: the swaying walk's labelled stance feet stop sliding, and told that no foot
    /// stands, it holds none, whatever the feet's heights and speeds say.
    #[test]
    fn told_stance_is_what_is_planted() {
        let h = humanoid();
        let m = grounded(&h, &walk(&h));
        let swaying = swaying(&m);
        let labels = crate::contact::contact_labels(&h, &m);
        let per = crate::contact::sole_points(&h).len();
        let plant = |told: &dyn Fn(usize) -> Vec<bool>| {
            let mut planter = FootPlanter::new(&h, PlantSettings::default(), m.fps);
            let mut out = swaying.clone();
            let mut held = 0;
            for (t, f) in out.frames.iter_mut().enumerate() {
                *f = planter.plant_told(&h, f, &told(t));
                held += planter.stance().iter().filter(|&&s| s).count();
            }
            (physics_metrics(&h, &out).skate_mm, held)
        };
        let stance = |t: usize| {
            labels[t * per..(t + 1) * per]
                .chunks(crate::foot_contacts::POINTS_PER_FOOT)
                .map(|foot| foot.iter().any(|&c| c > 0.5))
                .collect()
        };
        let before = physics_metrics(&h, &swaying).skate_mm;
        let (labelled, held) = plant(&stance);
        assert!(labelled < 0.2 * before, "skate {before} -> {labelled}");
        assert!(held > m.frames.len(), "{held} foot-frames held");
        let (_, held) = plant(&|_| vec![false; 2]);
        assert_eq!(held, 0, "told no stance, a foot was held");
    }

    #[test]
    fn a_clean_walk_is_barely_changed() {
        let h = humanoid();
        let m = grounded(&h, &walk(&h));
        let p = planted(&h, &m);
        let mean = m
            .frames
            .iter()
            .zip(&p.frames)
            .map(|(a, b)| crate::physics::projection::pose_distance(&h, a, b))
            .sum::<f32>()
            / m.frames.len() as f32;
        assert!(mean < 0.01, "mean joint displacement {mean} m");
        let (before, after) = (physics_metrics(&h, &m), physics_metrics(&h, &p));
        assert!(after.skate_mm <= before.skate_mm, "{before:?} -> {after:?}");
    }

    /// The walk drifting 0.5 m/s faster than its gait: following, the planted motion hardly
    /// slides and its root lags behind; by default the root is never shifted.
    #[test]
    fn a_following_root_takes_the_drift_the_legs_cannot_hold() {
        let h = humanoid();
        let mut m = grounded(&h, &walk(&h));
        let fps = m.fps;
        for (t, f) in m.frames.iter_mut().enumerate() {
            f.root_pos.x += 0.5 * t as f32 / fps;
        }
        let run = |settings: PlantSettings| {
            let mut planter = FootPlanter::new(&h, settings, fps);
            let mut out = m.clone();
            for f in &mut out.frames {
                *f = planter.plant(&h, f);
            }
            (out, planter.root_shift().0)
        };
        let before = physics_metrics(&h, &m).skate_mm;
        let (fixed, no_shift) = run(PlantSettings::default());
        assert_eq!(no_shift, Vec3::ZERO);
        let (followed, shift) = run(PlantSettings::following());
        let after = physics_metrics(&h, &followed).skate_mm;
        assert!(
            before > 10.0 && after < 0.1 * before,
            "skate {before} -> {after}"
        );
        assert!(shift.x < -0.5, "the body lags behind: {shift}");
        assert!(physics_metrics(&h, &fixed).skate_mm > 2.0 * after);
    }

    /// Balance by stepping: with no gain the capture-point error changes nothing; with a gain
    /// of 1 a body 10 cm "ahead" of its target (the error forward) lands its feet 10 cm farther
    /// forward and keeps them there through the stance.
    #[test]
    fn swing_feet_land_along_the_capture_point_error() {
        let h = humanoid();
        let m = grounded(&h, &walk(&h));
        let error = Vec3::new(0.1, 0.0, 0.0);
        let mut plain = FootPlanter::new(&h, PlantSettings::default(), m.fps);
        let mut off = FootPlanter::new(&h, PlantSettings::default(), m.fps);
        let on_settings = PlantSettings {
            balance_gain: 1.0,
            ..PlantSettings::default()
        };
        let mut on = FootPlanter::new(&h, on_settings, m.fps);
        let legs = legs(&h);
        let (mut stance_offsets, mut n) = (Vec3::ZERO, 0);
        for f in &m.frames {
            let p = plain.plant(&h, f);
            assert_eq!(
                off.plant_balanced(&h, f, error, None),
                p,
                "gain 0 changes nothing"
            );
            let b = on.plant_balanced(&h, f, error, None);
            let (wp, wb) = (forward_kinematics(&h, &p), forward_kinematics(&h, &b));
            for (i, leg) in legs.iter().enumerate() {
                // Both in stance and the offset settled (not the first stances, when the foot
                // had not swung through the air yet).
                if on.stance()[i] && plain.stance()[i] {
                    let d = wb[leg.ankle].translation - wp[leg.ankle].translation;
                    if d.x > 0.0 {
                        stance_offsets += d;
                        n += 1;
                    }
                }
            }
        }
        assert!(n > 30, "stance frames with an offset: {n}");
        let mean = stance_offsets / n as f32;
        assert!(
            (0.06..0.11).contains(&mean.x) && mean.z.abs() < 0.02 && mean.y.abs() < 0.02,
            "mean stance-foot offset {mean}"
        );
    }

    #[test]
    fn capture_error_is_the_velocity_error_over_the_pendulum_frequency() {
        let e = capture_error(
            Vec3::new(1.5, 0.3, 0.0),
            Vec3::new(1.0, 0.0, 0.2),
            0.981,
            9.81,
        );
        // omega_0 = sqrt(9.81 / 0.981) = sqrt(10); the vertical part is dropped.
        let want = Vec3::new(0.5, 0.0, -0.2) / 10f32.sqrt();
        assert!((e - want).length() < 1e-6, "{e} vs {want}");
        let bad = capture_error(Vec3::NAN, Vec3::ZERO, 0.9, 9.81);
        assert_eq!(bad, Vec3::ZERO);
    }

    #[test]
    fn reset_forgets_the_stance() {
        let h = humanoid();
        let m = walk(&h);
        let mut planter = FootPlanter::new(&h, PlantSettings::default(), m.fps);
        let first = planter.plant(&h, &m.frames[0]);
        for f in &m.frames[1..20] {
            planter.plant(&h, f);
        }
        planter.reset();
        assert_eq!(planter.plant(&h, &m.frames[0]), first);
    }
}

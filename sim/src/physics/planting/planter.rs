//! The planter: frame by frame, each leg's stance, the root's follow of the held feet, each leg's
//! correction solved by inverse kinematics.

use glam::Vec3;

use super::ik::solve_leg;
use super::landing::lift_kept;
use super::settings::PlantSettings;
use crate::contact::CONTACT_HEIGHT;
use crate::fk::{body_lowest_points, forward_kinematics};
use crate::humanoid::{Humanoid, Iso3};
use crate::legs::{Leg, legs};
use crate::motion::{JointValue, Pose};

/// One leg's planting state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct LegState {
    stance: bool,
    /// Exponentially smoothed slip per frame (m).
    smoothed: Vec3,
    /// Released from stance because the leg could not reach: lifted until `delta` is small.
    stepping: bool,
    /// Frames of take-off lift left: set when the foot leaves stance.
    takeoff: usize,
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
    pub(crate) fn root_shift(&self) -> (Vec3, Vec3) {
        (self.shift, self.shift_rate)
    }

    /// The next reference pose with its stance feet kept where they landed: the root shifted
    /// after the feet and the legs re-solved (see the module docs). The same as
    /// [`FootPlanter::plant_balanced`] with no capture-point error.
    pub fn plant(&mut self, h: &Humanoid, reference: &Pose) -> Pose {
        self.plant_balanced(h, reference, Vec3::ZERO, None, &[])
    }

    /// [`FootPlanter::plant`] with the stance of each leg told (in [`crate::legs`] order) rather
    /// than read off the reference's heights and speeds: a leg the motion says stands is in stance
    /// while its lowest point is below [`crate::contact::CONTACT_HEIGHT`] (the labels' own
    /// threshold; a foot the model lifts is not held); one it says swings is not.
    pub fn plant_told(&mut self, h: &Humanoid, reference: &Pose, told: &[bool]) -> Pose {
        self.plant_balanced(h, reference, Vec3::ZERO, Some(told), &[])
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
    /// reads it off the reference. `landing`: in how many frames each swing leg lands, as the
    /// motion's labels say ([`super::landing::frames_to_landing`]; empty, as without labels: its
    /// lift does not fade, [`PlantSettings::landing_frames`]).
    pub(crate) fn plant_balanced(
        &mut self,
        h: &Humanoid,
        reference: &Pose,
        capture_error: Vec3,
        told: Option<&[bool]>,
        landing: &[Option<usize>],
    ) -> Pose {
        let world_from_body = forward_kinematics(h, reference);
        let lows = body_lowest_points(h, &world_from_body);
        let world_from_pelvis = world_from_body[0];
        // Pass 1, from the reference alone: each foot's slip and whether it is in stance.
        let feet: Vec<Option<Foot>> = (0..self.legs.len())
            .map(|i| self.observe(i, &world_from_body, &lows, told))
            .collect();
        let follow = self.follow_feet(&feet, &world_from_pelvis, capture_error);
        let mut out = reference.clone();
        out.root_pos += self.shift;
        // Pass 2: each leg's correction, relative to the shifted body.
        for (i, (foot, want)) in feet.into_iter().zip(&follow.wants).enumerate() {
            if let Some(foot) = foot {
                let kept = lift_kept(landing.get(i).copied().flatten(), &self.settings);
                self.correct(
                    h,
                    i,
                    foot,
                    *want,
                    &follow,
                    kept,
                    &world_from_pelvis,
                    &mut out,
                );
            }
        }
        out
    }

    /// Leg `i`'s reference foot in this frame: its slip since the frame before and whether it is
    /// in stance (see the module docs); None for a foot without collision shapes.
    fn observe(
        &mut self,
        i: usize,
        world_from_body: &[Iso3],
        lows: &[Option<Vec3>],
        told: Option<&[bool]>,
    ) -> Option<Foot> {
        let ankle = self.legs[i].ankle;
        let foot = world_from_body[ankle];
        let low = lows[ankle]?;
        let settings = &self.settings;
        let state = &mut self.state[i];
        let was = state.stance;
        // The reference foot's slip since the previous frame (material lowest point).
        let slip = state.previous.map_or(Vec3::ZERO, |(prev_foot, prev_low)| {
            let material = prev_foot.inverse().transform_point(prev_low);
            let s = foot.transform_point(material) - prev_low;
            Vec3::new(s.x, 0.0, s.z)
        });
        // Decided on a smoothed slip, so that jitter alone does not end a stance, and on the slip
        // of the foot as the shifted body carries it (`s_t + dr/dt / fps`): a body that drifts
        // faster than its gait, and that the root's follow holds back, lands its feet at the
        // gait's speed, not at the drift's.
        let carried = slip + self.shift_rate / self.fps;
        state.smoothed = state.smoothed * settings.smoothing + carried * (1.0 - settings.smoothing);
        let speed = state.smoothed.length() * self.fps;
        let stepping = state.stepping && state.delta.length() > settings.step_done;
        state.stepping = stepping;
        let stands = told.and_then(|t| t.get(i).copied());
        state.stance = !stepping
            && if let Some(stands) = stands {
                stands && low.y < CONTACT_HEIGHT
            } else if was {
                low.y < settings.release_height && speed < settings.release_speed
            } else {
                low.y < settings.contact_height && speed < settings.contact_speed
            };
        if was && !state.stance {
            state.takeoff = settings.takeoff_frames;
        }
        state.previous = Some((foot, low));
        Some(Foot {
            world_from_foot: foot,
            low,
            slip,
            speed,
            held: was && state.stance,
        })
    }

    /// The correction each foot held in stance wants, `delta_t = delta_{t-1} - s_t`, and the
    /// root's shift after the feet: what is beyond the cap moves the whole body instead, the mean
    /// over the feet that overflow, `r_t = r_{t-1} + f mean_i (delta_i - clamp(delta_i))`; while
    /// a foot is held, the body also returns towards the reference by a fraction of its shift,
    /// `-g r_{t-1}`, as far as the legs can hold the feet through it.
    fn follow_feet(
        &mut self,
        feet: &[Option<Foot>],
        world_from_pelvis: &Iso3,
        capture_error: Vec3,
    ) -> Follow {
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
            .zip(feet)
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
        let pelvis_height = world_from_pelvis.translation.y - lowest_foot;
        let follow = if pelvis_height > self.settings.follow_height * self.leg_length {
            self.settings.root_follow
        } else {
            0.0
        };
        let balance_aim = self.balance_aim(pelvis_height, capture_error);
        let followed = self.move_root(returned, any_held, &overflows, follow);
        Follow {
            wants,
            followed,
            balance_aim,
        }
    }

    /// The swing feet's balance target, `clamp(k (e - clamp(e, deadband)))`, for a body on its
    /// feet (pelvis `pelvis_height` above the lowest foot); zero otherwise or when off.
    fn balance_aim(&self, pelvis_height: f32, capture_error: Vec3) -> Vec3 {
        let s = &self.settings;
        if !(s.balance_gain > 0.0 && pelvis_height > s.balance_height * self.leg_length) {
            return Vec3::ZERO;
        }
        let e = Vec3::new(capture_error.x, 0.0, capture_error.z);
        let e = e - e.clamp_length_max(s.balance_deadband);
        let aim = (e * s.balance_gain).clamp_length_max(s.max_balance_step);
        if aim.is_finite() { aim } else { Vec3::ZERO }
    }

    /// The root's shift moved: back by `returned`, coasting while no foot is held, after the
    /// overflowing feet by `follow` of their mean overflow. Returns the part of the move the
    /// overflowing feet asked for (`returned` is already in their wants).
    fn move_root(
        &mut self,
        returned: Vec3,
        any_held: bool,
        overflows: &[Vec3],
        follow: f32,
    ) -> Vec3 {
        let s = &self.settings;
        let before = self.shift;
        self.shift += returned;
        if !any_held {
            // No foot holds the body: it coasts on at its last shift rate, fading (a short gap
            // between two stances in a gait, or a flight, keeps the body's horizontal velocity).
            self.shift += self.shift_rate * s.root_coast / self.fps;
        }
        if !overflows.is_empty() {
            let mean = overflows.iter().sum::<Vec3>() / overflows.len() as f32;
            self.shift = (self.shift + mean * follow).clamp_length_max(s.max_root_shift);
        }
        let moved = self.shift - before;
        self.shift_rate = if any_held {
            moved * self.fps
        } else {
            self.shift_rate * s.root_coast
        };
        moved - returned
    }

    /// Leg `i`'s correction: a held foot keeps what the body's follow did not take (capped), a
    /// foot out of reach steps, a swing foot decays back to the reference and moves to its
    /// balance place, a fast, stepping or just released swing foot is lifted (a fast one by
    /// `lift_kept` of its lift, [`lift_kept`]); the leg re-solved in `out`.
    #[allow(clippy::too_many_arguments)]
    fn correct(
        &mut self,
        h: &Humanoid,
        i: usize,
        foot: Foot,
        want: Option<Vec3>,
        follow: &Follow,
        lift_kept: f32,
        world_from_pelvis: &Iso3,
        out: &mut Pose,
    ) {
        let leg = &self.legs[i];
        let s = &self.settings;
        let state = &mut self.state[i];
        let Foot {
            world_from_foot,
            low,
            speed,
            ..
        } = foot;
        if state.stance {
            if let Some(want) = want {
                // What the body's follow took is off the foot's correction; a correction still
                // larger than the cap lets the foot slide with the reference.
                state.delta = (want - follow.followed).clamp_length_max(s.max_correction);
            }
            // Out of the leg's reach: step, i.e. lift the foot and bring it back to the
            // reference through the air.
            let hip = world_from_pelvis.transform_point(h.joints()[leg.hip].offset);
            if (world_from_foot.translation + state.delta + state.balance - hip).length()
                > leg.length(h) + s.overreach
            {
                state.stance = false;
                state.stepping = true;
            }
        }
        if !state.stance {
            state.delta *= s.release_decay;
            // Only a foot in the air moves to its new landing place: one near the ground keeps
            // its offset (moving it would drag it).
            if low.y > s.release_height {
                let keep = s.balance_smoothing;
                state.balance = state.balance * keep + follow.balance_aim * (1.0 - keep);
            }
        }
        if state.delta.length_squared() < 1e-8 {
            state.delta = Vec3::ZERO;
        }
        if state.balance.length_squared() < 1e-8 {
            state.balance = Vec3::ZERO;
        }
        // A swing foot skimming the ground fast, or stepping, is lifted to the clearance height;
        // one taking off, to the take-off clearance.
        let clear = (s.clearance - low.y).max(0.0);
        let taking_off = !state.stance && state.takeoff > 0;
        state.takeoff = state.takeoff.saturating_sub(1);
        let lift = if state.stepping {
            clear
        } else if !state.stance && speed >= s.contact_speed {
            clear * lift_kept
        } else {
            0.0
        };
        let lift = if taking_off {
            lift.max(s.takeoff_clearance - low.y)
        } else {
            lift
        };
        let correction = state.delta + state.balance + Vec3::Y * lift;
        if correction != Vec3::ZERO {
            resolve_leg(h, leg, world_from_pelvis, &world_from_foot, correction, out);
        }
    }
}

/// The leg re-solved in `out` for its ankle moved by `correction`, the foot keeping its world
/// rotation. Solved in the reference's place: the root's shift moves the whole body rigidly, so
/// the joint angles are the same.
fn resolve_leg(
    h: &Humanoid,
    leg: &Leg,
    world_from_pelvis: &Iso3,
    world_from_foot: &Iso3,
    correction: Vec3,
    out: &mut Pose,
) {
    let [hs, ks, as_] = leg.slots;
    let (JointValue::Rot(hip), JointValue::Angle(knee)) = (out.joints[hs], out.joints[ks]) else {
        return;
    };
    if let Some((hip, knee, ankle)) = solve_leg(
        h,
        leg,
        world_from_pelvis,
        hip,
        knee,
        world_from_foot.translation + correction,
        world_from_foot.rotation,
    ) {
        out.joints[hs] = JointValue::Rot(hip);
        out.joints[ks] = JointValue::Angle(knee);
        out.joints[as_] = JointValue::Rot(ankle);
    }
}

/// What the root's follow of the feet decided for this frame: each held foot's wanted correction,
/// the part of the root's move the overflowing feet asked for, the swing feet's balance target.
struct Follow {
    wants: Vec<Option<Vec3>>,
    followed: Vec3,
    balance_aim: Vec3,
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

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
//!   slides with the reference: an uncapped correction moves the legs of generated motions,
//!   whose feet slide a lot, too far from the data (docs/decisions.md, "Foot planting");
//! - a swing foot skimming the ground faster than [`PlantSettings::contact_speed`] is lifted to
//!   [`PlantSettings::clearance`], so that it does not land while still swinging, and a planted
//!   foot the leg cannot reach any more is lifted and brought back through the air; the
//!   skimming foot's lift fades out over the [`PlantSettings::landing_frames`] before the foot
//!   lands where a generated motion's contact labels say when (`landing::frames_to_landing`), so
//!   that the leg stretches for the ground as the reference's does; a foot that has just left
//!   stance is lifted too, for [`PlantSettings::takeoff_frames`], so that its toe does not drag;
//! - out of stance `delta` decays by [`PlantSettings::release_decay`] per frame, so that the
//!   swing leg returns smoothly to the reference;
//! - the leg is solved for the ankle at `ankle_ref + delta` and the reference foot's world
//!   rotation ([`ik::solve_leg`]), from the reference pelvis.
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

mod balance;
mod ik;
mod landing;
mod planter;
mod settings;
#[cfg(test)]
mod tests;

pub use balance::capture_error;
pub(crate) use ik::solve_leg;
pub(crate) use landing::frames_to_landing;
pub use planter::FootPlanter;
pub use settings::{FOLLOWED_CORRECTION, PlantSettings};

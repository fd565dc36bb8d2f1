//! The planter's thresholds and the settings of given and generated motions.

/// The largest stance correction of a generated motion whose root follows its planted feet
/// ([`PlantSettings::following`]; m): legs moved farther from the generated ones cost more
/// recognisability than a body that lags (docs/decisions.md, "Followed correction").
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
    /// point is at least this high (m): 6.5 cm, so that the swing feet of a body lagging behind
    /// its reference do not brush the ground; 5 cm for given motions ([`PlantSettings::given`];
    /// docs/decisions.md, "Swing clearance").
    pub clearance: f32,
    /// The swing lift fades out over this many frames before the foot lands, where a generated
    /// motion's contact labels say when (`landing::frames_to_landing`): `k` frames before the
    /// landing the share `min(1, (k - 1) / K)` of it is kept, so that the leg stretches for the
    /// ground as the reference's does instead of staying bent and slamming the foot down in the
    /// landing frame (0: no fade; motions without labels keep the whole lift). 4 by measurement
    /// (docs/decisions.md, "Landing fade").
    pub landing_frames: usize,
    /// A foot that leaves stance is lifted so that its lowest point is at least
    /// [`PlantSettings::takeoff_clearance`] high (higher where the skimming lift asks more) for
    /// this many frames, the frame it leaves included: its toe does not drag along the ground as the
    /// leg swings forward, as the simulated foot, a little lower and later than its target,
    /// would (0: off). 1 by measurement (docs/decisions.md, "Take-off lift").
    pub takeoff_frames: usize,
    /// The take-off lift's height (m): 9 cm, for one frame (the simulated foot rises a fraction
    /// of it).
    pub takeoff_clearance: f32,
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
    /// 0 (off, the feet land where the reference puts them): it measured no better
    /// (docs/decisions.md, "Balance by stepping").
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
    /// The planting of a motion whose root follows its planted feet (a generated one by default,
    /// a given one when asked): the defaults with [`PlantSettings::root_follow`] 1, a stance
    /// correction of at most [`FOLLOWED_CORRECTION`] (2 cm), so that the legs stay near the
    /// motion's and the body takes the rest, and the swing feet lifted 6.5 cm, as high as a body
    /// lagging behind its reference needs.
    pub fn following() -> Self {
        Self {
            max_correction: FOLLOWED_CORRECTION,
            root_follow: 1.0,
            ..Self::default()
        }
    }

    /// The planting of a given motion (a captured clip or a file, tracked where it goes): the
    /// defaults with a stance correction of up to 8 cm ([`PlantSettings::max_correction`]; 5 cm
    /// by default, the cap that keeps the legs of generated motions near the data) and the swing
    /// feet's clearance of 5 cm ([`PlantSettings::clearance`]; docs/decisions.md, "Given
    /// motions' planting").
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
            landing_frames: 4,
            takeoff_frames: 1,
            takeoff_clearance: 0.09,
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

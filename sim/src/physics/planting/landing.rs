//! How soon each swing foot lands, as a generated motion's contact labels say: the swing lift
//! fades out before it, so that the leg reaches for the ground as the reference's does.

use super::settings::PlantSettings;

/// For each of `legs` legs, the first of the frames ahead (1: the next one) in which the motion
/// says that leg stands, looking [`PlantSettings::landing_frames`] frames ahead; `None` when it
/// does not land within them. `ahead` yields each following frame's stance per leg (the labels'
/// [`crate::foot_contacts::FootContacts`], a leg standing on either sole point).
pub(crate) fn frames_to_landing(
    legs: usize,
    ahead: impl Iterator<Item = Vec<bool>>,
    settings: &PlantSettings,
) -> Vec<Option<usize>> {
    let mut landing = vec![None; legs];
    for (k, stands) in ahead.take(settings.landing_frames).enumerate() {
        for (l, &s) in landing.iter_mut().zip(&stands) {
            if s && l.is_none() {
                *l = Some(k + 1);
            }
        }
    }
    landing
}

/// The share of a swing foot's lift kept when the foot lands in `landing` frames: for a landing
/// `k` frames ahead, `min(1, (k - 1) / K)` with `K` = [`PlantSettings::landing_frames`] (none
/// the frame before it lands); 1 when it does not land within them or the fade is off (`K` = 0).
pub(super) fn lift_kept(landing: Option<usize>, settings: &PlantSettings) -> f32 {
    match (landing, settings.landing_frames) {
        (_, 0) | (None, _) => 1.0,
        (Some(k), n) => (k.saturating_sub(1) as f32 / n as f32).min(1.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(frames: usize) -> PlantSettings {
        PlantSettings {
            landing_frames: frames,
            ..PlantSettings::default()
        }
    }

    #[test]
    fn the_lift_fades_to_nothing_the_frame_before_landing() {
        let s = settings(4);
        assert_eq!(lift_kept(Some(1), &s), 0.0);
        assert_eq!(lift_kept(Some(3), &s), 0.5);
        assert_eq!(lift_kept(Some(5), &s), 1.0);
        assert_eq!(lift_kept(None, &s), 1.0);
        assert_eq!(lift_kept(Some(1), &settings(0)), 1.0);
    }

    #[test]
    fn each_leg_lands_where_its_label_first_stands() {
        let frames = [[false, false], [false, true], [true, true], [true, false]];
        let ahead = || frames.iter().map(|f| f.to_vec());
        assert_eq!(
            frames_to_landing(2, ahead(), &settings(4)),
            [Some(3), Some(2)]
        );
        // Looking two frames ahead, the first leg lands beyond them.
        assert_eq!(frames_to_landing(2, ahead(), &settings(2)), [None, Some(2)]);
        assert_eq!(frames_to_landing(2, ahead(), &settings(0)), [None, None]);
    }
}

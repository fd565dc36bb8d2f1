//! Pin and compare: one run's views kept below the current ones, with the difference of their
//! metrics, so that `none` and `end4space1` of the same seed (the paper's Table 2) or the end
//! and post-processing schedules (its Figure 6) are compared live.

use physdiff::session::SessionSettings;

use super::views::{Shown, Views};

/// A run kept for comparison: what the views showed when it was pinned, and what it was.
#[derive(Debug, Clone)]
pub struct Pinned {
    /// What it was: action, style, seed, schedule and what the views showed (`walk, seed 0,
    /// end4space1: final motion`), or the clip or file.
    pub title: String,
    /// The views as they were (the noisy x_t left out).
    pub views: Views,
    /// The clip or file shown, if one was.
    pub clip: Option<String>,
}

impl Pinned {
    /// The views `views` of a run of `s` (or of the clip `clip`), kept.
    pub fn of(views: &Views, s: &SessionSettings, clip: Option<&str>) -> Pinned {
        let title = match clip {
            Some(name) => name.to_string(),
            None => format!(
                "{}{}, seed {}, {}: {}",
                s.action,
                s.style
                    .as_deref()
                    .map(|st| format!(" ({st})"))
                    .unwrap_or_default(),
                s.seed,
                s.schedule,
                views.title
            ),
        };
        Pinned {
            title,
            views: Views {
                noisy: None,
                ..views.clone()
            },
            clip: clip.map(str::to_string),
        }
    }
}

/// One compared figure: its name, whether it is the physics view's (else the kinematic's), its
/// value in a view's metrics (`None` where it has none).
pub type Figure = (&'static str, bool, fn(&Shown) -> Option<f32>);

/// One line of the comparison: the figure's name, pinned, now, now - pinned.
pub type Difference = (&'static str, Option<f32>, Option<f32>, Option<f32>);

/// The figures compared, of the physics view (x^) and the kinematic one (x~): phys-err and its
/// parts, tracking and resets.
pub const FIGURES: [Figure; 7] = [
    ("x^ phys-err (mm)", true, |s| Some(s.metrics.phys_err_mm)),
    ("x^ penetrate (mm)", true, |s| Some(s.metrics.penetrate_mm)),
    ("x^ float (mm)", true, |s| Some(s.metrics.float_mm)),
    ("x^ skate (mm/frame)", true, |s| Some(s.metrics.skate_mm)),
    ("x^ tracking (mm)", true, |s| s.tracking_mm),
    ("x^ resets", true, |s| s.resets.map(|r| r as f32)),
    ("x~ phys-err (mm)", false, |s| Some(s.metrics.phys_err_mm)),
];

/// Per figure of [`FIGURES`]: (name, pinned, now, now - pinned); a figure a view lacks is `None`,
/// and so is its difference.
pub fn differences(pinned: &Views, now: &Views) -> Vec<Difference> {
    FIGURES
        .iter()
        .map(|(name, physics, f)| {
            let of = |v: &Views| {
                let has = if *physics {
                    v.physics.is_some()
                } else {
                    v.kinematic.is_some()
                };
                has.then(|| {
                    f(if *physics {
                        &v.phys_shown
                    } else {
                        &v.kin_shown
                    })
                })
                .flatten()
            };
            let (a, b) = (of(pinned), of(now));
            let d = a.zip(b).map(|(a, b)| b - a);
            (*name, a, b, d)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The difference is now minus pinned, and a figure that a view lacks has none.
    #[test]
    fn differences_are_now_minus_pinned() {
        let m = sim::Motion {
            fps: 30.0,
            looping: false,
            frames: Vec::new(),
            meta: Default::default(),
        };
        let mut pinned = Views {
            physics: Some(m.clone()),
            kinematic: Some(m.clone()),
            ..Default::default()
        };
        pinned.phys_shown.metrics.phys_err_mm = 30.0;
        pinned.phys_shown.tracking_mm = Some(40.0);
        let mut now = pinned.clone();
        now.phys_shown.metrics.phys_err_mm = 12.5;
        now.phys_shown.tracking_mm = None;
        let d = differences(&pinned, &now);
        assert_eq!(
            d[0],
            ("x^ phys-err (mm)", Some(30.0), Some(12.5), Some(-17.5))
        );
        assert_eq!(d[4], ("x^ tracking (mm)", Some(40.0), None, None));
        now.physics = None;
        assert_eq!(differences(&pinned, &now)[0].2, None, "no x^ now");
    }
}

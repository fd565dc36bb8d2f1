//! Lecture examples: samples of the shipped model that show the paper's point, each a content,
//! style, seed and schedule that the viewer's menu runs. In each, PhysDiff's result (`end4space1`,
//! the physics projection inside the loop) is more physical than the kinematic sample of the same
//! seed (`none`), and the simulated body keeps up with the motion it imitates: held by
//! `tests/lecture.rs`. The seeds are picked for the shipped model (`assets/models/`): a new model
//! needs new ones.

use sampler::ProjectionSchedule;

use crate::session::SessionSettings;

/// One curated sample and what it shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Example {
    /// The menu's line.
    pub title: &'static str,
    /// What to look at, in a sentence.
    pub point: &'static str,
    /// The content.
    pub action: &'static str,
    /// The style (`None`: any style).
    pub style: Option<&'static str>,
    /// The seed.
    pub seed: u64,
}

impl Example {
    /// The session settings of the example: `base` with its content, style and seed, and the
    /// paper's schedule.
    pub fn settings(&self, base: &SessionSettings) -> SessionSettings {
        SessionSettings {
            action: self.action.into(),
            style: self.style.map(str::to_string),
            seed: self.seed,
            schedule: ProjectionSchedule::paper_default(),
            ..base.clone()
        }
    }
}

/// The examples, in the order a lecture would take them.
pub const EXAMPLES: [Example; 6] = [
    Example {
        title: "a jump that hangs in the air",
        point: "the kinematic jump floats above the ground where it should land; projected, gravity brings it down",
        action: "jump",
        style: None,
        seed: 3,
    },
    Example {
        title: "a kick with a foot in the floor",
        point: "the kinematic kick's standing foot sinks into the ground and slides; projected, it stands on it",
        action: "kick",
        style: None,
        seed: 9,
    },
    Example {
        title: "a slash that sinks",
        point: "the kinematic slash goes into the ground; projected, the body stands on it and its feet hold",
        action: "slash",
        style: None,
        seed: 2,
    },
    Example {
        title: "a crawl that hovers",
        point: "the kinematic crawl hovers and dips; projected, hands and knees rest on the floor",
        action: "crawl",
        style: None,
        seed: 0,
    },
    Example {
        title: "a walk whose feet slide",
        point: "the kinematic walk's standing feet slide on the ground; projected, each foot stands where it lands",
        action: "walk",
        style: None,
        seed: 6,
    },
    Example {
        title: "showing the way with the feet in the floor",
        point: "a quiet gesture: the kinematic feet stand a centimetre and more in the floor; projected, they stand on it",
        action: "guide",
        style: None,
        seed: 10,
    },
];

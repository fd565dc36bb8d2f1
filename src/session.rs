//! One sampling session: the settings of a PhysDiff run with their defaults in one place, and the
//! one function that turns them into a sampler with its physics projection. The command line
//! (`sample`, `screenshot`, `eval`), the viewer and the benchmarks all go through it.
//!
//! A run is Algorithm 2 of the paper (see [`sampler::Sampler`]): `S` sampling steps respaced from
//! a cosine schedule of 1000 training steps, classifier-free guidance `w`, the paper's `eta`, and
//! the projection `x^ = P_pi(x~)` ([`SimProjection`]) at the steps the [`ProjectionSchedule`]
//! names.

use serde::{Deserialize, Serialize};

use sampler::{
    Condition, Denoiser, History, NoiseSchedule, Progress, ProjectionSchedule, Sample, SampleError,
    Sampler,
};
use sim::carry::CarrySettings;
use sim::physics::planting::PlantSettings;
use sim::physics::{ProjectionConfig, SimSettings, TrackingPolicy};
use sim::{Humanoid, Motion};

use crate::guide::GuideFeedback;
use crate::model::ModelInfo;
use crate::pipeline::{FeatureSpace, SimProjection};

/// Training timesteps of the noise schedule the denoiser was trained with.
pub const TRAINING_STEPS: usize = 1000;

/// Most sampling steps (the training schedule's length).
pub const MAX_STEPS: usize = TRAINING_STEPS;
/// Largest classifier-free guidance scale accepted.
pub const MAX_GUIDANCE: f32 = 100.0;
/// Largest residual budget accepted (times the body weight).
pub const MAX_RESIDUAL_BUDGET: f32 = 100.0;
/// Most physics substeps per frame.
pub const MAX_SUBSTEPS: usize = sim::physics::MAX_SUBSTEPS;

/// Physics steps per frame of the sampler's guiding projections (every projected sampling step
/// but the last; [`ProjectionSettings::guide_substeps`]): their motion only guides the later
/// denoising steps, so they may be coarser than the result's; 3 halve their cost and measured
/// as 6 do (docs/decisions.md, "Guide substeps").
pub const DEFAULT_GUIDE_SUBSTEPS: usize = 3;
/// Largest swing clearance of the guides' planting (m).
pub const MAX_GUIDE_CLEARANCE: f32 = 0.3;
/// Most projection segments.
pub const MAX_SEGMENTS: usize = 64;
/// Largest `--balance-gain`.
pub const MAX_BALANCE_GAIN: f32 = 5.0;

/// Why a session could not be set up or run.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The model has no such action.
    #[error("unknown action {0:?}; valid: {1}")]
    Action(String, String),
    /// The model has no such style.
    #[error("unknown style {0:?}; valid: {1}")]
    Style(String, String),
    /// The length is outside what the model was trained on.
    #[error("--frames {0} is outside the model's range {1}-{2}")]
    Frames(usize, usize, usize),
    /// Bad sampler settings, or the run failed.
    #[error(transparent)]
    Sample(#[from] SampleError),
    /// Decoding a motion failed.
    #[error(transparent)]
    Sim(#[from] sim::SimError),
    /// A setting is outside its range.
    #[error("{0}")]
    Limit(String),
}

/// How the sampler runs: length, steps, guidance and eta.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SamplingSettings {
    /// Frames at 30 fps.
    pub frames: usize,
    /// Sampling steps `S`.
    pub steps: usize,
    /// Classifier-free guidance scale `w`: `x~ = x~_u + w (x~_c - x~_u)`.
    pub guidance: f32,
    /// The paper's eta: 0 = DDPM-like, 1 = deterministic DDIM, in `v_s = (1 - eta) sigma_s^2
    /// (sigma_t^2 - sigma_s^2) / sigma_t^2` (Algorithm 1). 0.8 by default: this small model's
    /// samples are truer to their content and style with less fresh noise, while the projection's
    /// resets rise with eta (docs/decisions.md, "eta").
    pub eta: f32,
    /// Whether the legs carry the root ([`sim::carry`]): the planar root velocity of the result
    /// and of every projected motion is the one its standing feet imply, so that the body moves
    /// no faster than its legs step (the model's own velocity glides; docs/decisions.md, "The
    /// legs carry the root"). `false` keeps the model's velocity.
    pub carry_root: bool,
}

impl Default for SamplingSettings {
    fn default() -> Self {
        Self {
            frames: 120,
            steps: 50,
            guidance: 2.5,
            eta: 0.8,
            carry_root: true,
        }
    }
}

impl SamplingSettings {
    /// The sampler of these settings for `seed`: `steps` steps respaced from the cosine schedule
    /// of [`TRAINING_STEPS`].
    pub fn sampler(&self, seed: u64) -> Result<Sampler, SampleError> {
        let noise = NoiseSchedule::cosine(TRAINING_STEPS)
            .map_err(|e| SampleError::Settings(e.to_string()))?;
        Sampler::new(noise, self.steps, self.eta, self.guidance, seed)
    }

    /// An error unless `steps` is 1 to [`MAX_STEPS`], `guidance` within 0 to [`MAX_GUIDANCE`] and
    /// `eta` within 0 to 1 (the model's length range is [`Self::check`]'s).
    pub fn validate(&self) -> Result<(), SessionError> {
        if !(1..=MAX_STEPS).contains(&self.steps) {
            return Err(SessionError::Limit(format!(
                "--steps must be 1 to {MAX_STEPS}, got {}",
                self.steps
            )));
        }
        if !(0.0..=MAX_GUIDANCE).contains(&self.guidance) {
            return Err(SessionError::Limit(format!(
                "--guidance must be 0 to {MAX_GUIDANCE}, got {}",
                self.guidance
            )));
        }
        if !(0.0..=1.0).contains(&self.eta) {
            return Err(SessionError::Limit(format!(
                "--eta must be 0 to 1, got {}",
                self.eta
            )));
        }
        Ok(())
    }

    /// An error unless `model` was trained on motions of `frames` frames.
    pub fn check(&self, model: &ModelInfo) -> Result<(), SessionError> {
        let [lo, hi] = model.length_range;
        if (lo..=hi).contains(&self.frames) {
            Ok(())
        } else {
            Err(SessionError::Frames(self.frames, lo, hi))
        }
    }
}

/// When the root follows the planted feet ([`PlantSettings::following`]): a body drifting faster
/// than its gait then lags behind the reference instead of dragging its feet.
///
/// By default it follows in the motions the model generates (the sampler's projection `P_pi` and
/// the viewer's previews of its steps) and not in a given motion (a clip or a file that `project`
/// tracks): a denoised root that outruns its steps is the error the projection is there to take
/// out, while a captured motion is to be tracked where it goes (docs/decisions.md, "Root follow").
///
/// Read from JSON as its name, or as the boolean of settings saved before it had three values
/// (`true`: always; `false`, the old default: the new default).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", try_from = "RootFollowJson")]
pub enum RootFollow {
    /// In generated motions only.
    #[default]
    Generated,
    /// In every projection.
    Always,
    /// In none.
    Never,
}

impl RootFollow {
    /// Every value, in the order of [`RootFollow::NAMES`].
    pub const ALL: [RootFollow; 3] = [RootFollow::Generated, RootFollow::Always, RootFollow::Never];
    /// The names the command line takes, in order.
    pub const NAMES: [&'static str; 3] = ["generated", "always", "never"];

    /// Whether the root follows the feet in a projection of a `generated` motion (else a given
    /// one).
    pub fn follows(self, generated: bool) -> bool {
        match self {
            RootFollow::Generated => generated,
            RootFollow::Always => true,
            RootFollow::Never => false,
        }
    }
}

/// What a saved [`RootFollow`] may be: its name or the old boolean.
#[derive(Deserialize)]
#[serde(untagged)]
enum RootFollowJson {
    Old(bool),
    Name(String),
}

impl TryFrom<RootFollowJson> for RootFollow {
    type Error = String;

    fn try_from(v: RootFollowJson) -> Result<Self, String> {
        match v {
            RootFollowJson::Old(true) => Ok(RootFollow::Always),
            RootFollowJson::Old(false) => Ok(RootFollow::default()),
            RootFollowJson::Name(name) => name.parse(),
        }
    }
}

impl std::fmt::Display for RootFollow {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(Self::NAMES[*self as usize])
    }
}

impl std::str::FromStr for RootFollow {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        Self::NAMES
            .iter()
            .position(|name| *name == s)
            .map(|i| Self::ALL[i])
            .ok_or_else(|| {
                format!(
                    "unknown root follow {s:?}; valid: {}",
                    Self::NAMES.join(", ")
                )
            })
    }
}

/// How the physics projection `P_pi` runs: the residual budget, physics substeps, parallel
/// segments, whether the tracking policy plants the stance feet and when the root follows them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ProjectionSettings {
    /// Residual force budget on the root, as a fraction of the body weight
    /// ([`ProjectionConfig::residual_budget`]).
    pub residual_budget: f32,
    /// Physics steps per frame ([`SimSettings::substeps`]) of a projection whose result is the
    /// sample (the last sampling step's, a post-processing one) or that imitates a given motion.
    pub substeps: usize,
    /// Physics steps per frame of the sampler's projections before its last step, whose results
    /// only guide the later denoising steps ([`sampler::Projection::project_guide`]).
    pub guide_substeps: usize,
    /// The swing clearance (m) of the guides' foot planting, without a take-off lift
    /// ([`GuideFeedback::clearance`]; the result's is `PlantSettings`').
    pub guide_clearance: f32,
    /// Whether a guide is given back in the denoiser's own terms: the glide the carry took off
    /// and the model's contact labels ([`GuideFeedback::own_terms`], [`crate::guide`]).
    pub guide_own_terms: bool,
    /// Segments simulated in parallel ([`ProjectionConfig::segments`]).
    pub segments: usize,
    /// Whether the tracking policy plants the reference's stance feet (`sim::physics::planting`).
    pub foot_planting: bool,
    /// When the root follows the planted feet ([`RootFollow`]).
    pub root_follow: RootFollow,
    /// Balance by stepping: the gain of the capture-point error on the swing feet's landing
    /// place ([`PlantSettings::balance_gain`]; 0, the default: off).
    pub balance_gain: f32,
    /// Whether the swing legs are aimed in the world frame
    /// ([`ProjectionConfig::world_swing_hips`]).
    pub world_swing_hips: bool,
    /// Whether a body in flight flies its feet at the reference's height above the ground
    /// ([`ProjectionConfig::flight_feet`]).
    pub flight_feet: bool,
}

impl Default for ProjectionSettings {
    /// The defaults of [`ProjectionConfig`] and [`SimSettings`], with foot planting.
    fn default() -> Self {
        let config = ProjectionConfig::default();
        Self {
            residual_budget: config.residual_budget,
            substeps: config.sim.substeps,
            guide_substeps: DEFAULT_GUIDE_SUBSTEPS,
            guide_clearance: GuideFeedback::default().clearance,
            guide_own_terms: GuideFeedback::default().own_terms,
            segments: config.segments,
            foot_planting: true,
            root_follow: RootFollow::Generated,
            balance_gain: 0.0,
            world_swing_hips: config.world_swing_hips,
            flight_feet: config.flight_feet,
        }
    }
}

impl ProjectionSettings {
    /// An error unless the budget is 0 to [`MAX_RESIDUAL_BUDGET`], substeps 1 to
    /// [`MAX_SUBSTEPS`], the guides' clearance 0 to [`MAX_GUIDE_CLEARANCE`] and segments 1 to
    /// [`MAX_SEGMENTS`] (and [`ProjectionConfig::validate`]).
    pub fn validate(&self) -> Result<(), SessionError> {
        if !(0.0..=MAX_RESIDUAL_BUDGET).contains(&self.residual_budget) {
            return Err(SessionError::Limit(format!(
                "--residual-budget must be 0 to {MAX_RESIDUAL_BUDGET}, got {}",
                self.residual_budget
            )));
        }
        if !(1..=MAX_SUBSTEPS).contains(&self.substeps) {
            return Err(SessionError::Limit(format!(
                "--substeps must be 1 to {MAX_SUBSTEPS}, got {}",
                self.substeps
            )));
        }
        if !(1..=MAX_SUBSTEPS).contains(&self.guide_substeps) {
            return Err(SessionError::Limit(format!(
                "--guide-substeps must be 1 to {MAX_SUBSTEPS}, got {}",
                self.guide_substeps
            )));
        }
        if !(0.0..=MAX_GUIDE_CLEARANCE).contains(&self.guide_clearance) {
            return Err(SessionError::Limit(format!(
                "--guide-clearance must be 0 to {MAX_GUIDE_CLEARANCE} m, got {}",
                self.guide_clearance
            )));
        }
        if !(1..=MAX_SEGMENTS).contains(&self.segments) {
            return Err(SessionError::Limit(format!(
                "--segments must be 1 to {MAX_SEGMENTS}, got {}",
                self.segments
            )));
        }
        if !(0.0..=MAX_BALANCE_GAIN).contains(&self.balance_gain) {
            return Err(SessionError::Limit(format!(
                "--balance-gain must be 0 to {MAX_BALANCE_GAIN}, got {}",
                self.balance_gain
            )));
        }
        self.config().validate()?;
        Ok(())
    }

    /// The projection's configuration: [`ProjectionConfig::default`] with these settings.
    pub fn config(&self) -> ProjectionConfig {
        ProjectionConfig {
            residual_budget: self.residual_budget,
            segments: self.segments,
            world_swing_hips: self.world_swing_hips,
            flight_feet: self.flight_feet,
            sim: SimSettings {
                substeps: self.substeps,
                ..Default::default()
            },
            ..Default::default()
        }
    }

    /// The foot planting of the tracking policy for a `generated` motion or a given one (`None`:
    /// off), the root following the feet as [`RootFollow::follows`] says and the swing feet
    /// stepping for balance with [`ProjectionSettings::balance_gain`].
    /// A given motion is planted with [`PlantSettings::given`]'s larger correction (8 cm), a
    /// generated one with 5 cm; either with 2 cm when its root follows the feet
    /// ([`PlantSettings::following`]), so that a body drifting beyond its steps lags instead of
    /// sliding its planted feet (docs/decisions.md, "A given motion that follows its feet").
    pub fn planting(&self, generated: bool) -> Option<PlantSettings> {
        self.foot_planting.then(|| {
            let base = match (generated, self.root_follow.follows(generated)) {
                (_, true) => PlantSettings::following(),
                (true, false) => PlantSettings::default(),
                (false, false) => PlantSettings::given(),
            };
            PlantSettings {
                balance_gain: self.balance_gain,
                ..base
            }
        })
    }

    /// The imitation policy for a given motion (a clip or a file, tracked where it goes): the
    /// tracking controller, with or without foot planting.
    pub fn policy(&self) -> TrackingPolicy {
        TrackingPolicy::with_planting(self.planting(false))
    }

    /// The imitation policy for a motion the model generated (a preview of a sampling step).
    pub fn generated_policy(&self) -> TrackingPolicy {
        TrackingPolicy::with_planting(self.planting(true))
    }

    /// The sampler's projection `P_pi` of generated motions on the normalised features of
    /// `space`, for `humanoid`.
    pub fn projection(&self, humanoid: &Humanoid, space: &FeatureSpace) -> SimProjection {
        SimProjection::new(
            humanoid.clone(),
            space.clone(),
            self.config(),
            self.planting(true),
            self.guide_substeps,
        )
        .with_guide(GuideFeedback {
            clearance: self.guide_clearance,
            own_terms: self.guide_own_terms,
        })
    }
}

/// Everything one sampled motion depends on, besides the trained model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SessionSettings {
    /// Action class name (the content).
    pub action: String,
    /// Style name; `None`: any style (the model's null style).
    pub style: Option<String>,
    /// Random seed.
    pub seed: u64,
    /// Where the projection runs.
    #[serde(with = "schedule_text")]
    pub schedule: ProjectionSchedule,
    /// The sampler.
    #[serde(flatten)]
    pub sampling: SamplingSettings,
    /// The projection.
    #[serde(flatten)]
    pub projection: ProjectionSettings,
}

impl Default for SessionSettings {
    /// A 4 s walk, seed 0, the paper's default schedule `end4space1`.
    fn default() -> Self {
        Self {
            action: "walk".into(),
            style: None,
            seed: 0,
            schedule: ProjectionSchedule::paper_default(),
            sampling: SamplingSettings::default(),
            projection: ProjectionSettings::default(),
        }
    }
}

impl SessionSettings {
    /// The name of what it samples, for file names: `<action>[-<style>]-seed<S>`.
    pub fn stem(&self) -> String {
        match &self.style {
            Some(style) => format!("{}-{style}-seed{}", self.action, self.seed),
            None => format!("{}-seed{}", self.action, self.seed),
        }
    }

    /// An error unless the sampler's and the projection's settings are within their limits
    /// ([`SamplingSettings::validate`], [`ProjectionSettings::validate`]).
    pub fn validate(&self) -> Result<(), SessionError> {
        self.sampling.validate()?;
        self.projection.validate()
    }
}

/// A projection schedule stored as its text (`end4space1`).
mod schedule_text {
    use sampler::ProjectionSchedule;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(s: &ProjectionSchedule, out: S) -> Result<S::Ok, S::Error> {
        out.serialize_str(&s.to_string())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<ProjectionSchedule, D::Error> {
        String::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

/// A sampling run ready to go: the sampler and the projection of one [`SessionSettings`],
/// checked against the model.
#[derive(Debug, Clone)]
pub struct Session {
    /// The settings it was made from.
    pub settings: SessionSettings,
    /// The action's class id in the model.
    pub class: usize,
    /// The style's id in the model (`None`: any style).
    pub style: Option<usize>,
    /// Numbers per frame.
    pub dim: usize,
    /// The sampler (Algorithm 2).
    pub sampler: Sampler,
    /// The physics projection, with the report of every projection it ran.
    pub projection: SimProjection,
}

impl Session {
    /// The session of `settings` for the model `model` on `humanoid`: the action must be one of
    /// the model's classes, the length within its training range and the projection's settings
    /// valid ([`ProjectionConfig::validate`]).
    pub fn new(
        model: &ModelInfo,
        humanoid: &Humanoid,
        settings: SessionSettings,
    ) -> Result<Self, SessionError> {
        let class = model.class_id(&settings.action).ok_or_else(|| {
            SessionError::Action(settings.action.clone(), model.classes.join(", "))
        })?;
        let style = match &settings.style {
            None => None,
            Some(name) => Some(model.style_id(name).ok_or_else(|| {
                let valid = if model.styles.is_empty() {
                    "none (this model was trained without styles)".to_string()
                } else {
                    model.styles.join(", ")
                };
                SessionError::Style(name.clone(), valid)
            })?),
        };
        settings.sampling.check(model)?;
        // A bad setting is an error now, not at the first (projected) step.
        settings.validate()?;
        let sampler = settings.sampling.sampler(settings.seed)?;
        let projection = settings
            .projection
            .projection(humanoid, &model.feature_space())
            .with_carry(settings.sampling.carry_root.then(CarrySettings::default));
        Ok(Self {
            settings,
            class,
            style,
            dim: model.feature_dim,
            sampler,
            projection,
        })
    }

    /// A full run with the session's schedule; `on_progress` may cancel (returns `false`).
    pub fn run(
        &mut self,
        denoiser: &mut dyn Denoiser,
        on_progress: &mut dyn FnMut(Progress) -> bool,
    ) -> Result<History, SampleError> {
        let cond = self.condition();
        self.sampler.run(
            denoiser,
            &mut self.projection,
            cond,
            self.settings.sampling.frames,
            self.dim,
            &self.settings.schedule,
            on_progress,
        )
    }

    /// `history` recomputed from sampling step `k` on with `schedule` (equal to a full run with
    /// it, [`Sampler::resume_from`]).
    pub fn resume(
        &mut self,
        history: &History,
        k: usize,
        denoiser: &mut dyn Denoiser,
        schedule: &ProjectionSchedule,
    ) -> Result<History, SampleError> {
        let cond = self.condition();
        self.sampler.resume_from(
            history,
            k,
            denoiser,
            &mut self.projection,
            cond,
            schedule,
            &mut |_| true,
        )
    }

    /// What the motion is conditioned on: the session's content and style.
    pub fn condition(&self) -> Condition {
        Condition {
            content: Some(self.class),
            style: self.style,
        }
    }

    /// A normalised sample as a motion on the humanoid, from the origin.
    pub fn decode(&self, sample: &Sample) -> Result<Motion, sim::SimError> {
        let p = &self.projection;
        p.space.motion(&p.humanoid, sample)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_defaults_are_the_simulators() {
        let config = ProjectionSettings::default().config();
        let d = ProjectionConfig::default();
        assert_eq!(config.residual_budget, d.residual_budget);
        assert_eq!(config.segments, d.segments);
        assert_eq!(config.sim, d.sim);
        assert_eq!(
            ProjectionSettings::default().policy(),
            TrackingPolicy::with_planting(Some(PlantSettings::given()))
        );
    }

    #[test]
    fn the_root_follows_generated_motions_by_default() {
        let s = ProjectionSettings::default();
        assert_eq!(s.planting(true), Some(PlantSettings::following()));
        assert_eq!(s.planting(false), Some(PlantSettings::given()));
        let always = ProjectionSettings {
            root_follow: RootFollow::Always,
            ..Default::default()
        };
        let given = always.planting(false).unwrap();
        assert_eq!(given.root_follow, PlantSettings::following().root_follow);
        assert_eq!(given, PlantSettings::following());
        assert_ne!(s.generated_policy(), s.policy());
        assert_eq!(given.clearance, PlantSettings::following().clearance);
        for (name, follow) in RootFollow::NAMES.iter().zip(RootFollow::ALL) {
            assert_eq!(name.parse::<RootFollow>(), Ok(follow));
            assert_eq!(follow.to_string(), *name);
        }
        assert!(RootFollow::Always.follows(false) && !RootFollow::Never.follows(true));
        let err = "sometimes".parse::<RootFollow>().unwrap_err();
        assert!(err.contains("generated, always, never"), "{err}");
        let off = ProjectionSettings {
            foot_planting: false,
            ..Default::default()
        };
        assert_eq!(off.planting(true), None);
    }

    #[test]
    fn settings_round_trip_as_json() {
        let mut s = SessionSettings {
            schedule: "start2end2".parse().unwrap(),
            ..Default::default()
        };
        s.sampling.steps = 20;
        s.projection.foot_planting = false;
        s.projection.root_follow = RootFollow::Always;
        let text = serde_json::to_string(&s).unwrap();
        assert!(text.contains("\"schedule\":\"start2end2\""), "{text}");
        let back: SessionSettings = serde_json::from_str(&text).unwrap();
        assert_eq!(back, s);
        let bad = serde_json::from_str::<SessionSettings>(r#"{"schedule": "sometimes"}"#);
        assert!(bad.is_err());
        // Settings saved when the follow was a boolean still read.
        for (old, follow) in [
            ("true", RootFollow::Always),
            ("false", RootFollow::Generated),
        ] {
            let text = format!(r#"{{"root_follow": {old}}}"#);
            let back: SessionSettings = serde_json::from_str(&text).unwrap();
            assert_eq!(back.projection.root_follow, follow);
        }
        let bad = r#"{"root_follow": "sometimes"}"#;
        assert!(serde_json::from_str::<SessionSettings>(bad).is_err());
    }
}

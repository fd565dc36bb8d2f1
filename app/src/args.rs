//! Command-line arguments that several subcommands share, one clap struct per concern, each
//! turned into its settings type of the root crate's session ([`physdiff::session`]), where the
//! defaults live.

use clap::Args;
use physdiff::session::{ProjectionSettings, RootFollow, SamplingSettings, SessionError};

/// The sampler's settings (`sample`, `eval`).
#[derive(Debug, Args)]
pub struct SamplingArgs {
    /// Frames at 30 fps.
    #[arg(long, default_value_t = SamplingSettings::default().frames)]
    pub frames: usize,
    /// Sampling steps.
    #[arg(long, default_value_t = SamplingSettings::default().steps)]
    pub steps: usize,
    /// Classifier-free guidance scale.
    #[arg(long, default_value_t = SamplingSettings::default().guidance)]
    pub guidance: f32,
    /// The paper's eta: 0 = DDPM-like, 1 = deterministic DDIM.
    #[arg(long, default_value_t = SamplingSettings::default().eta)]
    pub eta: f32,
    /// Keep the model's own root velocity instead of the one its standing feet imply (by default
    /// the legs carry the root, so that the body moves no faster than it steps; `sim::carry`).
    #[arg(long)]
    pub model_root: bool,
}

impl SamplingArgs {
    /// The sampler's settings, within their limits ([`SamplingSettings::validate`]).
    pub fn settings(&self) -> Result<SamplingSettings, SessionError> {
        let s = SamplingSettings {
            frames: self.frames,
            steps: self.steps,
            guidance: self.guidance,
            eta: self.eta,
            carry_root: !self.model_root,
        };
        s.validate()?;
        Ok(s)
    }
}

/// The physics projection's settings (`project`, `project-clips`, `convert --physics`, `sample`,
/// `eval`, `screenshot`).
#[derive(Debug, Args)]
pub struct ProjectionArgs {
    /// Residual force budget on the root, as a fraction of the body weight (the upward push is
    /// capped lower, see `sim::physics::projection`).
    #[arg(long, default_value_t = ProjectionSettings::default().residual_budget)]
    pub residual_budget: f32,
    /// Physics steps per frame.
    #[arg(long, default_value_t = ProjectionSettings::default().substeps)]
    pub substeps: usize,
    /// Physics steps per frame of the sampler's projections before its last step (they only
    /// guide the later denoising steps; the last step's projection, the result, takes
    /// `--substeps`).
    #[arg(long, default_value_t = ProjectionSettings::default().guide_substeps)]
    pub guide_substeps: usize,
    /// The swing clearance (m) of the foot planting in the sampler's projections before its last
    /// step, which have no take-off lift either (the result's lifts the swing feet higher;
    /// `physdiff::guide`).
    #[arg(long, value_name = "M", default_value_t = ProjectionSettings::default().guide_clearance)]
    pub guide_clearance: f32,
    /// Give the sampler's projections before its last step back to the denoiser as simulated:
    /// their root velocity without the glide that the legs' carry took off, their contact labels
    /// read off the simulated feet (by default the denoiser gets both back in its own terms;
    /// `physdiff::guide`).
    #[arg(long)]
    pub guides_as_simulated: bool,
    /// Segments the projection simulates in parallel, one thread each (1: one simulation of the
    /// whole motion; see `sim::physics::project`).
    #[arg(long, default_value_t = ProjectionSettings::default().segments)]
    pub segments: usize,
    /// Imitate the motion as it is, without planting its stance feet (`sim::physics::planting`).
    #[arg(long)]
    pub no_foot_planting: bool,
    /// When the root follows the planted feet, so that a body whose feet slide lags behind the
    /// motion instead of dragging them: in generated motions (the sampler's projection), always
    /// (also in a given motion that `project` tracks) or never; `--root-follow` alone: always
    /// (`physdiff::session::RootFollow`).
    #[arg(long, value_name = "WHEN", num_args = 0..=1, default_value_t = RootFollow::default(),
          default_missing_value = "always", value_parser = parse_root_follow,
          conflicts_with = "no_foot_planting")]
    pub root_follow: RootFollow,
    /// Balance by stepping: the swing feet land farther along the simulated body's capture-point
    /// error, by this gain (0: off, the default: it measured no better; `sim::physics::planting`).
    #[arg(long, default_value_t = ProjectionSettings::default().balance_gain,
          conflicts_with = "no_foot_planting")]
    pub balance_gain: f32,
    /// The swing legs' hip targets relative to the simulated pelvis, as the motion gives them (by
    /// default aimed in the world frame, so that a tilted pelvis does not swing the foot into the
    /// ground: `sim::physics::ProjectionConfig::world_swing_hips`).
    #[arg(long)]
    pub swing_hips_in_pelvis: bool,
    /// In flight, the legs' targets relative to the simulated pelvis, as the motion gives them
    /// (by default a body coming down from a flight flies its feet at the motion's height above
    /// the ground, so that it lands when the motion does:
    /// `sim::physics::ProjectionConfig::flight_feet`).
    #[arg(long)]
    pub flight_feet_in_pelvis: bool,
}

impl ProjectionArgs {
    /// The projection's settings, within their limits ([`ProjectionSettings::validate`]).
    pub fn settings(&self) -> Result<ProjectionSettings, SessionError> {
        let s = ProjectionSettings {
            residual_budget: self.residual_budget,
            substeps: self.substeps,
            guide_substeps: self.guide_substeps,
            guide_clearance: self.guide_clearance,
            guide_own_terms: !self.guides_as_simulated,
            segments: self.segments,
            foot_planting: !self.no_foot_planting,
            root_follow: self.root_follow,
            balance_gain: self.balance_gain,
            world_swing_hips: !self.swing_hips_in_pelvis,
            flight_feet: !self.flight_feet_in_pelvis,
        };
        s.validate()?;
        Ok(s)
    }
}

/// How a BVH of another skeleton is retargeted onto the humanoid (`info`, `view`, `project`,
/// `export`, `metrics`, `screenshot`); each is detected when not given.
#[derive(Debug, Clone, Default, Args)]
pub struct MotionInputArgs {
    /// A skeleton map (JSON, `physdiff-skeleton-map`) for a BVH whose skeleton no built-in map
    /// (Bandai-Namco, CMU-style, Mixamo, 3ds Max Biped) fits.
    #[arg(long, value_name = "FILE")]
    pub skeleton_map: Option<std::path::PathBuf>,
    /// The BVH's length unit: mm, cm, m or in (else detected from the body's height).
    #[arg(long, value_parser = parse_units)]
    pub units: Option<sim::retarget::Units>,
    /// The BVH's up axis: y or z (else detected from where the head is relative to the feet).
    #[arg(long, value_parser = parse_up)]
    pub up: Option<sim::retarget::UpAxis>,
}

fn parse_units(s: &str) -> Result<sim::retarget::Units, String> {
    sim::retarget::Units::parse(s).ok_or_else(|| format!("{s:?}: expected mm, cm, m or in"))
}

fn parse_root_follow(s: &str) -> Result<RootFollow, String> {
    s.parse()
}

fn parse_up(s: &str) -> Result<sim::retarget::UpAxis, String> {
    sim::retarget::UpAxis::parse(s).ok_or_else(|| format!("{s:?}: expected y or z"))
}

impl MotionInputArgs {
    /// The retargeting options (the map file read and checked).
    pub fn options(&self) -> sim::Result<sim::retarget::RetargetOptions> {
        Ok(sim::retarget::RetargetOptions {
            map: self
                .skeleton_map
                .as_deref()
                .map(sim::retarget::SkeletonMap::read)
                .transpose()?,
            units: self.units,
            up: self.up,
        })
    }

    /// Reads a motion file with these options ([`sim::formats::read_motion_with`]).
    pub fn read(
        &self,
        path: &std::path::Path,
        h: &sim::Humanoid,
    ) -> sim::Result<sim::formats::LoadedMotion> {
        sim::formats::read_motion_with(path, h, &self.options()?)
    }
}

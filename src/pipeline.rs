//! Where diffusion meets physics: the sampler's [`Projection`] trait implemented by the simulator.
//!
//! The sampler works on normalised feature vectors; [`SimProjection`] turns them back into a motion
//! (`x = x_n * std + mean`, then [`sim::codec::decode`] from the origin), lets the simulated
//! humanoid imitate it ([`sim::physics::project`]), and encodes and normalises what it did.

use sampler::{Projection, Sample, SampleError};
use sim::carry::{CarryReport, CarrySettings, carry_root};
use sim::codec::{Features, Placement, contact_count, decode, encode, feature_dim};
use sim::physics::planting::PlantSettings;
use sim::physics::{ProjectionConfig, ProjectionReport, TrackingPolicy, project};
use sim::{Humanoid, Motion};

use crate::guide::{GuideFeedback, in_own_terms};

/// The normalisation of the denoiser's feature space.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureSpace {
    /// Per-feature mean.
    pub mean: Vec<f32>,
    /// Per-feature standard deviation.
    pub std: Vec<f32>,
    /// Frame rate of the features.
    pub fps: f32,
}

impl FeatureSpace {
    /// `op(x, mean_k, std_k)` for every number `x` of feature `k`, row by row.
    fn per_feature(&self, data: &[f32], dim: usize, op: impl Fn(f32, f32, f32) -> f32) -> Vec<f32> {
        data.chunks(dim)
            .flat_map(|row| {
                row.iter()
                    .zip(self.mean.iter().zip(&self.std))
                    .map(|(&x, (&m, &d))| op(x, m, d))
            })
            .collect()
    }

    /// Normalised sample -> features: `x = x_n std + mean`.
    pub fn features(&self, s: &Sample) -> Features {
        Features {
            dim: s.dim,
            fps: self.fps,
            data: self.per_feature(&s.data, s.dim, |x, m, d| x * d + m),
        }
    }

    /// Normalised sample -> a motion of `h`: the features `x_n std + mean` decoded from the
    /// origin ([`sim::codec::decode`] with the default placement).
    pub fn motion(&self, h: &Humanoid, s: &Sample) -> Result<Motion, sim::SimError> {
        decode(h, &self.features(s), Placement::default())
    }

    /// `s` with its root carried by its legs ([`sim::carry`]): its planar root velocity (features
    /// 1 and 2) the one its standing feet imply; every other number kept bit for bit.
    pub fn carried(
        &self,
        h: &Humanoid,
        s: &Sample,
        settings: &CarrySettings,
    ) -> Result<(Sample, CarryReport), sim::SimError> {
        let (carried, report) = carry_root(h, &self.features(s), settings)?;
        let mut out = s.clone();
        let new = self.sample(&carried);
        for (row, new_row) in out.data.chunks_mut(s.dim).zip(new.data.chunks(new.dim)) {
            row[1..3].copy_from_slice(&new_row[1..3]);
        }
        Ok((out, report))
    }

    /// Features -> normalised sample: `x_n = (x - mean) / std`, of the first `mean.len()` numbers
    /// of each frame (a codec-1 model's space reads codec 2's features without their contact
    /// labels).
    pub fn sample(&self, f: &Features) -> Sample {
        let dim = self.mean.len().min(f.dim);
        Sample {
            frames: f.frames(),
            dim,
            data: self.per_feature(&f.data, f.dim, |x, m, d| (x - m) / d),
        }
    }
}

/// The physics projection on normalised features.
#[derive(Debug, Clone)]
pub struct SimProjection {
    /// The character.
    pub humanoid: Humanoid,
    /// Projection settings.
    pub config: ProjectionConfig,
    /// The feature space.
    pub space: FeatureSpace,
    /// The report of every projection so far.
    pub reports: Vec<ProjectionReport>,
    /// How the tracking policy plants the reference's stance feet (`sim::physics::planting`;
    /// `None`: off, the reference imitated as it is, [`TrackingPolicy::raw`]).
    pub planting: Option<PlantSettings>,
    /// Physics steps per frame of the projections that only guide the later denoising steps
    /// ([`Projection::project_guide`]); `config.sim.substeps` for the result's.
    pub guide_substeps: usize,
    /// Whether the legs carry the root of every motion used ([`Projection::correct`],
    /// [`FeatureSpace::carried`]); `None`: the model's root velocity kept.
    pub carry: Option<CarrySettings>,
    /// What the last correction did (the result's, once a run is over).
    pub carried: Option<CarryReport>,
    /// How a guiding projection's planting and what it gives back differ from the result's
    /// ([`crate::guide`]).
    pub guide: GuideFeedback,
}

impl SimProjection {
    /// A projection for `humanoid` in `space` with `config`, `planting` and `guide_substeps`:
    /// nothing of its own by default; the defaults are `ProjectionSettings`'
    /// (`crate::session::ProjectionSettings::projection` builds the sampler's).
    pub fn new(
        humanoid: Humanoid,
        space: FeatureSpace,
        config: ProjectionConfig,
        planting: Option<PlantSettings>,
        guide_substeps: usize,
    ) -> Self {
        Self {
            humanoid,
            guide_substeps,
            config,
            space,
            reports: Vec::new(),
            planting,
            carry: None,
            carried: None,
            guide: GuideFeedback::default(),
        }
    }

    /// The same projection with the root of the motions used carried by their legs (`Some`) or
    /// not.
    pub fn with_carry(mut self, carry: Option<CarrySettings>) -> Self {
        self.carry = carry;
        self
    }

    /// The same projection with the guides' planting and feedback `guide` ([`crate::guide`]).
    pub fn with_guide(mut self, guide: GuideFeedback) -> Self {
        self.guide = guide;
        self
    }

    /// The same projection with `substeps` physics steps per frame in the guiding projections
    /// ([`Projection::project_guide`]).
    pub fn with_guide_substeps(mut self, substeps: usize) -> Self {
        self.guide_substeps = substeps;
        self
    }

    /// Decodes `x`, projects it with `config` and `planting`, keeps the report and encodes the
    /// result.
    fn project_with(
        &mut self,
        x: &Sample,
        config: &ProjectionConfig,
        planting: Option<PlantSettings>,
    ) -> Result<Sample, SampleError> {
        let motion = self
            .space
            .motion(&self.humanoid, x)
            .map_err(|e| SampleError::Projection(e.to_string()))?;
        let (projected, report) = project(
            &self.humanoid,
            &motion,
            &mut TrackingPolicy::with_planting(planting),
            config,
        )
        .map_err(|e| SampleError::Projection(e.to_string()))?;
        self.reports.push(report);
        let (features, _) = encode(&self.humanoid, &projected)
            .map_err(|e| SampleError::Projection(e.to_string()))?;
        Ok(self.space.sample(&features))
    }
}

impl Projection for SimProjection {
    fn correct(&mut self, x: Sample) -> Result<Sample, SampleError> {
        let Some(c) = &self.carry else {
            return Ok(x);
        };
        let (x, report) = self
            .space
            .carried(&self.humanoid, &x, c)
            .map_err(|e| SampleError::Projection(e.to_string()))?;
        self.carried = Some(report);
        Ok(x)
    }

    fn project(&mut self, x: &Sample) -> Result<Sample, SampleError> {
        let config = self.config.clone();
        self.project_with(x, &config, self.planting)
    }

    fn project_guide(&mut self, x: &Sample) -> Result<Sample, SampleError> {
        let mut config = self.config.clone();
        config.sim.substeps = self.guide_substeps;
        let planting = self.planting.map(|p| PlantSettings {
            clearance: self.guide.clearance,
            takeoff_frames: 0,
            ..p
        });
        self.project_with(x, &config, planting)
    }

    fn given_back(
        &mut self,
        raw: &Sample,
        x: &Sample,
        projected: &Sample,
    ) -> Result<Sample, SampleError> {
        let mut back = projected.clone();
        if self.guide.own_terms {
            let contacts = if x.dim == feature_dim(&self.humanoid) {
                contact_count(&self.humanoid)
            } else {
                0
            };
            in_own_terms(&mut back, raw, x, contacts);
        }
        Ok(back)
    }
}

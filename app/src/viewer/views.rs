//! What the 3D views show: the noisy input x_t of the selected step, the kinematic motion x~ (or
//! a file), its physics projection x^, and the numbers the panels print about them.

use sim::physics::metrics::lowest_heights;
use sim::physics::projection::pose_distance;
use sim::physics::{FrameForces, PhysicsMetrics, ProjectionReport, physics_metrics};
use sim::{Humanoid, Motion};

/// Metrics of one motion shown in the panel.
#[derive(Debug, Clone, Copy, Default)]
pub struct Shown {
    /// Physics metrics.
    pub metrics: PhysicsMetrics,
    /// Mean distance to the kinematic motion (mm), for a projection.
    pub tracking_mm: Option<f32>,
    /// Resets of the projection.
    pub resets: Option<usize>,
}

impl Shown {
    /// The metrics of a kinematic motion.
    pub fn kinematic(h: &Humanoid, m: &Motion) -> Self {
        Self {
            metrics: physics_metrics(h, m),
            ..Default::default()
        }
    }

    /// The metrics of `projected`, the projection of `kinematic` (if known) with `resets`.
    pub fn projected(
        h: &Humanoid,
        projected: &Motion,
        kinematic: Option<&Motion>,
        resets: Option<usize>,
    ) -> Self {
        Self {
            metrics: physics_metrics(h, projected),
            tracking_mm: kinematic.map(|k| mean_distance(h, projected, k)),
            resets,
        }
    }
}

/// What the views show.
#[derive(Debug, Default, Clone)]
pub struct Views {
    /// The noisy input x_t of the selected step as the denoiser sees it (variance-preserving
    /// scale, `x_t / sqrt(1 + sigma_t^2)`), decoded; none for the final motion or a file.
    pub noisy: Option<Motion>,
    /// The selected step, when one is: (step in sampling order, steps, t, sigma_t, projected).
    pub step: Option<StepInfo>,
    /// Left: x~ of the selected step, or a motion file.
    pub kinematic: Option<Motion>,
    /// Right: x^ of the selected step, or the projection of the file.
    pub physics: Option<Motion>,
    /// The physics view is a preview: this step is not projected in the schedule.
    pub preview: bool,
    /// Metrics of the left view.
    pub kin_shown: Shown,
    /// Metrics of the right view.
    pub phys_shown: Shown,
    /// What is shown.
    pub title: String,
    /// Lowest-point height (mm) per frame of each view, for the plot.
    pub lows: [Vec<[f64; 2]>; 2],
    /// The report of the projection shown in the physics view (its forces per frame), once
    /// known: a preview's or an opened motion's from its projection, a fed-back step's from the
    /// same projection run again off the UI thread (deterministic: the same simulation).
    pub report: Option<ProjectionReport>,
}

/// The selected sampling step, for the "what happens at this step" line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Step in sampling order (0 = the first, from noise).
    pub k: usize,
    /// Steps in all.
    pub steps: usize,
    /// Training timestep t.
    pub t: usize,
    /// Noise level sigma_t.
    pub sigma: f64,
    /// Whether the schedule projects at this step (x^ replaces x~ before the next step).
    pub projected: bool,
}

impl Views {
    /// The views as laid out, left to right, for a screenshot or a video: (motion, label, which
    /// view); x_t first when `three`.
    pub fn shown(&self, three: bool) -> Vec<(Option<&Motion>, &'static str, View)> {
        let physics = if self.preview {
            "physics x^ (preview)"
        } else {
            "physics x^"
        };
        let mut shown = vec![
            (self.kinematic.as_ref(), "kinematic x~", View::Kinematic),
            (self.physics.as_ref(), physics, View::Physics),
        ];
        if three {
            shown.insert(0, (self.noisy.as_ref(), "noisy input x_t", View::Noisy));
        }
        shown
    }

    /// The physics view's forces at `frame` (the last frame's past the end), once known.
    pub fn forces_at(&self, frame: usize) -> Option<&FrameForces> {
        self.report.as_ref()?.forces_at(frame)
    }

    /// Sets the physics view to `p` (with its metrics and lowest points).
    pub fn set_physics(&mut self, h: &Humanoid, p: Motion, resets: Option<usize>) {
        self.phys_shown = Shown::projected(h, &p, self.kinematic.as_ref(), resets);
        self.lows[1] = lows_of(h, Some(&p));
        self.physics = Some(p);
    }
}

/// Which view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// The noisy input x_t of the selected step.
    Noisy,
    /// The kinematic motion x~ (or a motion file).
    Kinematic,
    /// Its physics projection x^.
    Physics,
}

/// Per frame of `r`: the residual force's and the ground force's magnitude in body weights
/// (`|F| / (m g)`) and the residual torque's in `m g m` (`|T| / (m g 1 m)`), as plot points.
pub fn force_curves(r: &ProjectionReport, mg: f32) -> [Vec<[f64; 2]>; 3] {
    let mut out = [Vec::new(), Vec::new(), Vec::new()];
    for (t, f) in r.forces.iter().enumerate() {
        out[0].push([t as f64, f64::from(f.residual.length() / mg)]);
        out[1].push([t as f64, f64::from(f.ground_force().length() / mg)]);
        out[2].push([t as f64, f64::from(f.residual_torque.length() / mg)]);
    }
    out
}

/// The lowest point's height (mm) per frame of `m`, as plot points.
pub fn lows_of(h: &Humanoid, m: Option<&Motion>) -> Vec<[f64; 2]> {
    m.map(|m| {
        lowest_heights(h, m)
            .iter()
            .enumerate()
            .map(|(i, y)| [i as f64, f64::from(*y) * 1000.0])
            .collect()
    })
    .unwrap_or_default()
}

/// Mean distance (mm) between the bodies of two motions.
pub fn mean_distance(h: &Humanoid, a: &Motion, b: &Motion) -> f32 {
    let n = a.frames.len().min(b.frames.len()).max(1);
    a.frames
        .iter()
        .zip(&b.frames)
        .map(|(p, q)| pose_distance(h, p, q) * 1000.0)
        .sum::<f32>()
        / n as f32
}

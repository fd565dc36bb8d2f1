//! The sampler's projection hook wired to the simulator: features in, physics out.

#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../sim/tests/common/mod.rs"]
mod common;

use physdiff::pipeline::{FeatureSpace, SimProjection};
use sampler::Projection;
use sim::codec::{Placement, decode, encode};
use sim::physics::planting::PlantSettings;
use sim::physics::{ProjectionConfig, physics_metrics};

#[test]
fn projecting_features_removes_what_physics_forbids() {
    let h = common::humanoid();
    // A walk sunk 4 cm, encoded as the denoiser would see it.
    let mut m = common::clip("walker_0walk_forward");
    m.frames.iter_mut().for_each(|f| f.root_pos.y -= 0.04);
    let (features, _) = encode(&h, &m).unwrap();
    let dim = features.dim;
    let space = FeatureSpace {
        mean: vec![0.1; dim],
        std: vec![0.5; dim],
        fps: 30.0,
    };
    let x = space.sample(&features);
    let back = space.features(&x);
    assert!(
        back.data
            .iter()
            .zip(&features.data)
            .all(|(a, b)| (a - b).abs() < 1e-5),
        "normalisation round trip"
    );
    let mut p = projection(&h, &space, Default::default(), true);
    let projected = p.project(&x).unwrap();
    assert_eq!((projected.frames, projected.dim), (x.frames, x.dim));
    assert_eq!(p.reports.len(), 1);
    let before = physics_metrics(&h, &decode(&h, &features, Placement::default()).unwrap());
    let after = physics_metrics(
        &h,
        &decode(&h, &space.features(&projected), Placement::default()).unwrap(),
    );
    assert!(
        before.penetrate_mm > 20.0 && after.penetrate_mm < 1.0,
        "{before:?} -> {after:?}"
    );
}

/// A projection with `config`, with or without foot planting (a generated motion's default
/// planting), its guides at the result's substeps.
fn projection(
    h: &sim::Humanoid,
    space: &FeatureSpace,
    config: ProjectionConfig,
    planting: bool,
) -> SimProjection {
    let substeps = config.sim.substeps;
    let plant = planting.then(PlantSettings::default);
    SimProjection::new(h.clone(), space.clone(), config, plant, substeps)
}

/// The humanoid, an identity feature space and a DeepMimic walk in it.
fn walk_in_unit_features() -> (sim::Humanoid, FeatureSpace, sampler::Sample) {
    let h = common::humanoid();
    let m = common::clip("walker_0walk_forward");
    let (features, _) = encode(&h, &m).unwrap();
    let dim = features.dim;
    let space = FeatureSpace {
        mean: vec![0.0; dim],
        std: vec![1.0; dim],
        fps: 30.0,
    };
    let x = space.sample(&features);
    (h, space, x)
}

#[test]
fn foot_planting_can_be_switched_off() {
    let (h, space, x) = walk_in_unit_features();
    let planted = projection(&h, &space, Default::default(), true)
        .project(&x)
        .unwrap();
    let raw = projection(&h, &space, Default::default(), false)
        .project(&x)
        .unwrap();
    // Off: exactly the projection with the raw tracking policy.
    let motion = decode(&h, &space.features(&x), Placement::default()).unwrap();
    let (expected, _) = sim::physics::project(
        &h,
        &motion,
        &mut sim::physics::TrackingPolicy::raw(),
        &Default::default(),
    )
    .unwrap();
    let (expected, _) = encode(&h, &expected).unwrap();
    assert_eq!(raw.data, space.sample(&expected).data);
    assert_ne!(raw.data, planted.data, "planting changes the result");
}

#[test]
fn a_guiding_projection_is_the_projection_at_the_guide_substeps() {
    let (h, space, x) = walk_in_unit_features();
    let base = projection(&h, &space, Default::default(), true);
    // With the result's substeps the guide is the full projection.
    let full = base.clone().project(&x).unwrap();
    assert_eq!(base.clone().project_guide(&x).unwrap().data, full.data);
    // With 3 substeps: exactly the projection simulated at 3.
    let guide = base
        .clone()
        .with_guide_substeps(3)
        .project_guide(&x)
        .unwrap();
    let mut coarse = base.config.clone();
    coarse.sim.substeps = 3;
    let expected = projection(&h, &space, coarse, true).project(&x).unwrap();
    assert_eq!(guide.data, expected.data);
    assert_ne!(guide.data, full.data, "the substeps change the simulation");
    // The result's projection keeps its own substeps.
    let result = base.with_guide_substeps(3).project(&x).unwrap();
    assert_eq!(result.data, full.data);
}

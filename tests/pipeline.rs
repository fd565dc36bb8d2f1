//! The sampler's projection hook wired to the simulator: features in, physics out.

#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../sim/tests/common/mod.rs"]
mod common;

use physdiff::guide::GuideFeedback;
use physdiff::pipeline::{FeatureSpace, SimProjection};
use sampler::Projection;
use sim::carry::CarrySettings;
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
fn a_guiding_projection_is_the_projection_at_the_guide_substeps_and_planting() {
    let (h, space, x) = walk_in_unit_features();
    let base = projection(&h, &space, Default::default(), true);
    let full = base.clone().project(&x).unwrap();
    let guide = GuideFeedback {
        own_terms: false,
        ..Default::default()
    };
    // At 3 substeps: exactly the projection simulated at 3 with the guides' planting (their
    // clearance, no take-off lift).
    let got = base
        .clone()
        .with_guide_substeps(3)
        .with_guide(guide)
        .project_guide(&x)
        .unwrap();
    let mut coarse = base.config.clone();
    coarse.sim.substeps = 3;
    let mut expected = projection(&h, &space, coarse, true);
    expected.planting = base.planting.map(|p| PlantSettings {
        clearance: guide.clearance,
        takeoff_frames: 0,
        ..p
    });
    assert_eq!(got.data, expected.project(&x).unwrap().data);
    assert_ne!(got.data, full.data, "the substeps change the simulation");
    // The result's projection keeps its own substeps and planting.
    let result = base
        .with_guide_substeps(3)
        .with_guide(guide)
        .project(&x)
        .unwrap();
    assert_eq!(result.data, full.data);
}

#[test]
fn a_guide_is_given_back_with_the_glide_its_correction_took_off_and_the_models_labels() {
    let (h, space, x) = walk_in_unit_features();
    // The walk's root sped up by 0.3 m/s (in unit features): a glide the legs do not step.
    let mut gliding = x.clone();
    gliding.data.chunks_mut(x.dim).for_each(|r| r[1] += 0.3);
    let mut own =
        projection(&h, &space, Default::default(), true).with_carry(Some(CarrySettings::default()));
    let mut plain = own.clone().with_guide(GuideFeedback {
        own_terms: false,
        ..Default::default()
    });
    let corrected = own.correct(gliding.clone()).unwrap();
    assert_eq!(plain.correct(gliding.clone()).unwrap(), corrected);
    let taken: Vec<[f32; 2]> = gliding
        .data
        .chunks(x.dim)
        .zip(corrected.data.chunks(x.dim))
        .map(|(g, c)| [g[1] - c[1], g[2] - c[2]])
        .collect();
    assert!(
        taken.iter().map(|t| t[0]).sum::<f32>() / taken.len() as f32 > 0.2,
        "the carry takes the glide off"
    );
    let simulated = own.project_guide(&corrected).unwrap();
    assert_eq!(simulated, plain.project_guide(&corrected).unwrap());
    let given = own.given_back(&gliding, &corrected, &simulated).unwrap();
    assert_eq!(
        plain.given_back(&gliding, &corrected, &simulated).unwrap(),
        simulated
    );
    let labels = sim::codec::contact_count(&h);
    for (t, ((g, s), c)) in given
        .data
        .chunks(x.dim)
        .zip(simulated.data.chunks(x.dim))
        .zip(corrected.data.chunks(x.dim))
        .enumerate()
    {
        assert!(
            (g[1] - (s[1] + taken[t][0])).abs() < 1e-5
                && (g[2] - (s[2] + taken[t][1])).abs() < 1e-5,
            "frame {t}: the glide given back"
        );
        assert_eq!(
            g[3..x.dim - labels],
            s[3..x.dim - labels],
            "frame {t}: the simulation's pose"
        );
        assert_eq!(
            g[x.dim - labels..],
            c[x.dim - labels..],
            "frame {t}: the model's labels"
        );
        assert_eq!(g[0], s[0]);
    }
    // A motion its correction did not change gets no glide back.
    let other_plain = plain.project_guide(&x).unwrap();
    let other = own.given_back(&x, &x, &other_plain).unwrap();
    let rows = other.data.chunks(x.dim).zip(other_plain.data.chunks(x.dim));
    assert!(rows.clone().all(|(a, b)| a[1] == b[1] && a[2] == b[2]));
}

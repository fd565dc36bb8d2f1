//! `physdiff eval`'s runner: the same outcomes whatever the number of workers, and a resumed run
//! (from the per-sample cache) equal to a fresh one.

#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../sim/tests/common/mod.rs"]
mod common;

use physdiff::evaluation::{EvalContext, EvalSettings, Method, run_eval};
use physdiff::model::{ModelInfo, library_dirs};
use physdiff::session::{ProjectionSettings, SamplingSettings};
use sampler::ProjectionSchedule;

#[test]
fn outcomes_do_not_depend_on_workers_or_the_cache() {
    let assets = common::repo().join("assets");
    let models = assets.join("models");
    let info = ModelInfo::load(&models.join("denoiser.json")).unwrap();
    let h = common::humanoid();
    let ctx = EvalContext {
        humanoid: &h,
        library: sampler::onnx::find_onnxruntime(&library_dirs(&assets)).unwrap(),
        denoiser: models.join("denoiser.onnx"),
        null_class: info.null_class_id,
        evaluator: models.join("evaluator.onnx"),
        space: info.feature_space(),
        dim: info.feature_dim,
    };
    let settings = EvalSettings {
        sampling: SamplingSettings {
            frames: 30,
            steps: 10,
            ..Default::default()
        },
        seeds: 2,
        base_seed: 0,
        projection: ProjectionSettings {
            segments: 1,
            ..Default::default()
        },
        reference_per_class: 4,
    };
    let methods = vec![
        Method::of(ProjectionSchedule::None),
        Method::of(ProjectionSchedule::EndSpace(2, 1)),
        Method::of(ProjectionSchedule::Post(1)),
    ];
    let dir = common::temp_dir("evaluation");
    let run = |cache: &str, workers: usize| {
        run_eval(
            &ctx,
            2,
            &settings,
            &methods,
            &dir.join(cache),
            workers,
            &|_, _| {},
        )
        .unwrap()
    };
    let one = run("a", 1);
    assert_eq!(one.len(), 2 * 2 * 3);
    let two = run("b", 2);
    assert_eq!(one, two, "1 and 2 workers");
    let again = run("b", 2);
    assert_eq!(one, again, "read back from the cache");
    let none: Vec<_> = one.iter().filter(|o| o.method == "none").collect();
    let post: Vec<_> = one.iter().filter(|o| o.method == "post1").collect();
    assert!(none.iter().all(|o| o.projections == 0));
    assert!(post.iter().all(|o| o.projections == 1));
    assert!(
        post.iter().all(|o| o.metrics.penetrate_mm <= 0.5),
        "the projection stands on the ground"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

//! `physdiff eval`'s runner: the same outcomes whatever the number of workers, and a resumed run
//! (from the per-sample cache) equal to a fresh one.

#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../sim/tests/common/mod.rs"]
mod common;

use physdiff::evaluation::{EvalContext, EvalSettings, Method, run_eval};
use physdiff::model::{ModelInfo, library_dirs};
use physdiff::session::{ProjectionSettings, SamplingSettings};
use sampler::ProjectionSchedule;

/// The bundled model's evaluation context, and settings small enough for a test: 30 frames,
/// 10 steps, 2 seeds, one segment.
fn small<T>(run: impl FnOnce(&EvalContext, EvalSettings) -> T) -> T {
    let assets = common::repo().join("assets");
    let models = assets.join("models");
    let info = ModelInfo::load(&models.join("denoiser.json")).unwrap();
    let h = common::humanoid();
    let ctx = EvalContext {
        humanoid: &h,
        library: sampler::onnx::find_onnxruntime(&library_dirs(&assets)).unwrap(),
        denoiser: models.join("denoiser.onnx"),
        model: &info,
        evaluator: models.join("evaluator.onnx"),
        space: info.feature_space(),
        evaluator_dim: physdiff::model::EvaluatorInfo::load(&models.join("evaluator.json"))
            .unwrap()
            .feature_dim,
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
        attribute: false,
    };
    run(&ctx, settings)
}

#[test]
fn outcomes_do_not_depend_on_workers_or_the_cache() {
    small(|ctx, settings| workers_and_cache(ctx, &settings));
}

fn workers_and_cache(ctx: &EvalContext, settings: &EvalSettings) {
    let methods = vec![
        Method::of(ProjectionSchedule::None),
        Method::of(ProjectionSchedule::EndSpace(2, 1)),
        Method::of(ProjectionSchedule::Post(1)),
    ];
    let dir = common::temp_dir("evaluation");
    let run = |cache: &str, workers: usize| {
        run_eval(
            ctx,
            &[(0, vec![]), (1, vec![])],
            settings,
            &methods,
            &dir.join(cache),
            workers,
            &|_, _| {},
        )
        .unwrap()
    };
    let first = run("a", 1);
    assert_eq!(first.computed, 12);
    let one = first.outcomes;
    assert_eq!(one.len(), 2 * 2 * 3);
    let two = run("b", 2);
    assert_eq!(one, two.outcomes, "1 and 2 workers");
    let again = run("b", 2);
    assert_eq!(one, again.outcomes, "read back from the cache");
    assert_eq!((again.computed, again.refused.len()), (0, 0));

    // Damaged entries are refused and recomputed: a flipped digit, a truncation, an entry copied
    // under another job's name, and an edit with its checksum left as it was.
    let b = dir.join("b");
    let entry = |m: &str, c: usize, s: u64| b.join(m).join(format!("c{c:02}-s{s}.json"));
    let flip = entry("none", 0, 0);
    let text = std::fs::read_to_string(&flip).unwrap();
    let at = text.find("\"embed\":[").unwrap() + 12;
    let digit = text[at..].find(|c: char| c.is_ascii_digit()).unwrap() + at;
    let mut bytes = text.into_bytes();
    bytes[digit] = if bytes[digit] == b'7' { b'3' } else { b'7' };
    std::fs::write(&flip, &bytes).unwrap();
    let cut = entry("post1", 1, 1000);
    let text = std::fs::read(&cut).unwrap();
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    std::fs::copy(entry("none", 1, 1001), entry("none", 1, 1000)).unwrap();
    let edit = entry("end2space1", 0, 1);
    let text = std::fs::read_to_string(&edit).unwrap();
    std::fs::write(&edit, text.replacen("\"resets\":", "\"resets\": ", 1)).unwrap();
    let mended = run("b", 2);
    assert_eq!(one, mended.outcomes, "damaged entries recomputed");
    assert_eq!(mended.computed, 4, "{:?}", mended.refused);
    let reasons = mended.refused.join("\n");
    assert_eq!(mended.refused.len(), 4, "{reasons}");
    assert_eq!(reasons.matches("checksum mismatch").count(), 2, "{reasons}");
    assert!(reasons.contains("not a cache entry"), "{reasons}");
    assert!(
        reasons.contains("holds (none, class 1, seed 1001)"),
        "{reasons}"
    );
    assert_eq!(run("b", 1).computed, 0, "rewritten entries read back");
    let none: Vec<_> = one.iter().filter(|o| o.method == "none").collect();
    let post: Vec<_> = one.iter().filter(|o| o.method == "post1").collect();
    assert!(none.iter().all(|o| o.projections == 0));
    assert!(post.iter().all(|o| o.projections == 1));
    // Within 1.5 mm: a reset during a flight restarts in the air, not on the ground (the
    // backflip of seed 0 resets once and penetrates 0.86 mm over its 30 frames, presumably
    // the landing that follows; the motions without a reset 0.0).
    assert!(
        post.iter().all(|o| o.metrics.penetrate_mm <= 1.5),
        "the projection stands on the ground: {:?}",
        post.iter()
            .map(|o| (o.class, o.seed, o.metrics.penetrate_mm, o.resets))
            .collect::<Vec<_>>()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--attribute`: a projected outcome also holds its embedding with each feature group restored
/// from what its last projection was given, one per group; the rest of every outcome is what it
/// is without it, and an unprojected one holds none. Off, the settings' JSON (the cache key) is
/// what it was before the option existed.
#[test]
fn the_attribution_restores_each_group_and_changes_nothing_else() {
    small(|ctx, settings| {
        let json = serde_json::to_string(&settings).unwrap();
        assert!(!json.contains("attribute"), "{json}");
        let methods = vec![
            Method::of(ProjectionSchedule::None),
            Method::of(ProjectionSchedule::EndSpace(1, 1)),
        ];
        let dir = common::temp_dir("attribution");
        let run = |s: &EvalSettings, cache: &str| {
            run_eval(
                ctx,
                &[(0, vec![])],
                s,
                &methods,
                &dir.join(cache),
                1,
                &|_, _| {},
            )
            .unwrap()
            .outcomes
        };
        let plain = run(&settings, "plain");
        let on = EvalSettings {
            attribute: true,
            ..settings.clone()
        };
        let attributed = run(&on, "attributed");
        let groups = physdiff::evaluation::feature_groups(ctx.humanoid, ctx.evaluator_dim);
        assert_eq!(plain.len(), attributed.len());
        for (p, a) in plain.iter().zip(&attributed) {
            assert!(p.restored.is_empty());
            let stripped = physdiff::evaluation::Outcome {
                restored: Vec::new(),
                ..a.clone()
            };
            assert_eq!(*p, stripped, "the attribution changes nothing else");
            if a.projections == 0 {
                assert!(a.restored.is_empty(), "{}", a.method);
                continue;
            }
            let names: Vec<&str> = a.restored.iter().map(|r| r.group.as_str()).collect();
            let want: Vec<&str> = groups.iter().map(|g| g.name.as_str()).collect();
            assert_eq!(names, want);
            assert!(
                a.restored.iter().any(|r| r.embed != a.embed),
                "restoring some group moves the embedding"
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    });
}

//! The sampler's cost (issue 3's speed figures): 120 frames, 50 steps, classifier-free guidance
//! (the conditional and unconditional passes in one batch), ONNX Runtime on 2 threads; with no
//! projection (the MDM baseline) and with the paper's `end4space1` physics projection, simulated
//! in two segments (the default) and in one, and with its three guiding projections simulated as
//! finely as the last (`ProjectionSettings::guide_substeps`); with and without the legs carrying the
//! root. Every run is a `physdiff::session::Session` of the
//! default settings (a walk, seed 0) with only the schedule and the segments changed.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use physdiff::assets::Assets;
use physdiff::model::load_denoiser;
use physdiff::session::{ProjectionSettings, SamplingSettings, Session, SessionSettings};
use sampler::ProjectionSchedule;

fn bench(c: &mut Criterion) {
    let Ok(assets) = Assets::load() else {
        eprintln!("assets not found");
        return;
    };
    let (model, mut denoiser) = match load_denoiser(
        &assets.dir,
        &assets.humanoid,
        physdiff::model::DENOISER_THREADS,
    ) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("the denoiser does not load: {e}");
            return;
        }
    };
    let mut group = c.benchmark_group("sample_120_frames_50_steps");
    group.sample_size(10);
    // The projection in two segments (the default) and in one (the paper's single simulation);
    // the three guiding projections at their default substeps and at the result's.
    let guide = ProjectionSettings::default().guide_substeps;
    let full = ProjectionSettings::default().substeps;
    // `_model_root`: without the legs carrying the root (`sim::carry`), what the carry costs.
    let end4 = ProjectionSchedule::paper_default;
    for (name, schedule, segments, guide_substeps, carry_root) in [
        ("none", ProjectionSchedule::None, 2, guide, true),
        ("none_model_root", ProjectionSchedule::None, 2, guide, false),
        ("end4space1", end4(), 2, guide, true),
        ("end4space1_model_root", end4(), 2, guide, false),
        ("end4space1_one_segment", end4(), 1, guide, true),
        ("end4space1_guides_in_full", end4(), 2, full, true),
    ] {
        let settings = SessionSettings {
            schedule,
            sampling: SamplingSettings {
                carry_root,
                ..Default::default()
            },
            projection: ProjectionSettings {
                segments,
                guide_substeps,
                ..Default::default()
            },
            ..Default::default()
        };
        let mut session = match Session::new(&model, &assets.humanoid, settings) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("{name}: {e}");
                return;
            }
        };
        group.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    session
                        .run(&mut denoiser, &mut |_| true)
                        .map(|h| h.result.data.len()),
                )
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! The sampler's cost (issue 3's speed figures): 120 frames, 50 steps, classifier-free guidance
//! (the conditional and unconditional passes in one batch), ONNX Runtime on 2 threads; with no
//! projection (the MDM baseline) and with the paper's `end4space1` physics projection, simulated
//! in two segments (the default) and in one.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use physdiff::assets::Assets;
use physdiff::model::load_denoiser;
use physdiff::pipeline::SimProjection;
use sampler::{NoiseSchedule, ProjectionSchedule, Sampler};

fn bench(c: &mut Criterion) {
    let Ok(assets) = Assets::load() else {
        eprintln!("assets not found");
        return;
    };
    let (model, mut denoiser) = match load_denoiser(&assets.dir, &assets.humanoid, 2) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("the denoiser does not load: {e}");
            return;
        }
    };
    let space = model.feature_space();
    let walk = model.classes.iter().position(|c| c == "walk");
    let Ok(noise) = NoiseSchedule::cosine(1000) else {
        return;
    };
    let Ok(s) = Sampler::new(noise, 50, 0.0, 2.5, 0) else {
        return;
    };
    let mut group = c.benchmark_group("sample_120_frames_50_steps");
    group.sample_size(10);
    // The projection in two segments (the default) and in one (the paper's single simulation).
    for (name, schedule, segments) in [
        ("none", ProjectionSchedule::None, 2),
        ("end4space1", ProjectionSchedule::paper_default(), 2),
        (
            "end4space1_one_segment",
            ProjectionSchedule::paper_default(),
            1,
        ),
    ] {
        let config = sim::physics::ProjectionConfig {
            segments,
            ..Default::default()
        };
        let mut projection = SimProjection::new(assets.humanoid.clone(), space.clone(), config);
        group.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    s.run(
                        &mut denoiser,
                        &mut projection,
                        walk,
                        120,
                        model.feature_dim,
                        &schedule,
                        &mut |_| true,
                    )
                    .map(|h| h.result.data.len()),
                )
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

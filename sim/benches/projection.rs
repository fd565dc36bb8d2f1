//! The physics projection's cost: a looped walk of 1, 2, 4 and 8 s projected with the default
//! settings (6 physics steps per 30 Hz frame, two segments in parallel from 88 frames on), and in
//! one segment (one core); the 4 s walk in one segment also with the swing hips relative to the
//! pelvis (`ProjectionConfig::world_swing_hips` off), and DeepMimic's 4 s run in one segment with
//! and without the flight feet (`ProjectionConfig::flight_feet`), side by side with the default.
//! Real-time factor = motion seconds / wall seconds.

use std::hint::black_box;
use std::path::Path;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use sim::physics::{ProjectionConfig, TrackingPolicy, project};

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let Ok(h) = sim::formats::asset::load_humanoid(&root.join("assets/humanoid.glb")) else {
        eprintln!("assets/humanoid.glb not found");
        return;
    };
    let read = |name: &str| {
        let path = root.join(format!("assets/clips/deepmimic/{name}.txt"));
        sim::formats::deepmimic::read_deepmimic(&path, &h).ok()
    };
    let (Some(walk), Some(run)) = (read("walk"), read("run")) else {
        eprintln!("walk.txt or run.txt not found");
        return;
    };
    let all = [1.0f32, 2.0, 4.0, 8.0];
    let four = &all[2..3];
    let default = ProjectionConfig::default();
    let one = ProjectionConfig {
        segments: 1,
        ..default.clone()
    };
    let hips_in_pelvis = ProjectionConfig {
        world_swing_hips: false,
        ..one.clone()
    };
    let feet_in_pelvis = ProjectionConfig {
        flight_feet: false,
        ..one.clone()
    };
    for (name, clip, cfg, lengths) in [
        ("project_walk", &walk, &default, &all[..]),
        ("project_walk_one_segment", &walk, &one, &all[..]),
        (
            "project_walk_one_segment_hips_in_pelvis",
            &walk,
            &hips_in_pelvis,
            four,
        ),
        ("project_run_one_segment", &run, &one, four),
        (
            "project_run_one_segment_flight_feet_in_pelvis",
            &run,
            &feet_in_pelvis,
            four,
        ),
    ] {
        let mut group = c.benchmark_group(name);
        group.sample_size(10);
        for &seconds in lengths {
            let m = clip.looped(30.0, seconds, false, 0.3, Default::default());
            group.bench_with_input(
                BenchmarkId::from_parameter(format!("{seconds}s")),
                &m,
                |b, m| {
                    b.iter(|| {
                        black_box(
                            project(&h, m, &mut TrackingPolicy::new(), cfg)
                                .map(|r| r.1.physics_steps),
                        )
                    })
                },
            );
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

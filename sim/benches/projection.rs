//! The physics projection's cost: a looped walk of 1, 2, 4 and 8 s projected with the default
//! settings (6 physics steps per 30 Hz frame, two segments in parallel from 88 frames on), and in
//! one segment (one core); the 4 s walk in one segment also with the swing hips relative to the
//! pelvis (`ProjectionConfig::world_swing_hips` off), side by side with the default. Real-time
//! factor = motion seconds / wall seconds.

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
    let Ok(clip) =
        sim::formats::deepmimic::read_deepmimic(&root.join("assets/clips/deepmimic/walk.txt"), &h)
    else {
        eprintln!("walk.txt not found");
        return;
    };
    let all = [1.0f32, 2.0, 4.0, 8.0];
    for (name, segments, world_swing_hips, lengths) in [
        ("project_walk", 2, true, &all[..]),
        ("project_walk_one_segment", 1, true, &all[..]),
        (
            "project_walk_one_segment_hips_in_pelvis",
            1,
            false,
            &all[2..3],
        ),
    ] {
        let cfg = ProjectionConfig {
            segments,
            world_swing_hips,
            ..Default::default()
        };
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
                            project(&h, m, &mut TrackingPolicy::new(), &cfg)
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

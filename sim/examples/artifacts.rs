//! Diagnostics (not part of the product): artifact removal on the walk family under settings from
//! the environment (FRICTION, HF, UP, BUDGET).
#![allow(clippy::unwrap_used, clippy::expect_used)]
use sim::metrics::physics_metrics;
use sim::projection::*;
fn env(k: &str, d: f32) -> f32 {
    std::env::var(k)
        .ok()
        .and_then(|x| x.parse().ok())
        .unwrap_or(d)
}
fn main() {
    let h = sim::asset::load_humanoid(std::path::Path::new("assets/humanoid.glb")).unwrap();
    let mut cfg = ProjectionConfig::default();
    cfg.sim.friction = env("FRICTION", cfg.sim.friction);
    cfg.horizontal_fraction = env("HF", cfg.horizontal_fraction);
    cfg.up_fraction = env("UP", cfg.up_fraction);
    cfg.residual_budget = env("BUDGET", cfg.residual_budget);
    let mut rows = vec![[0.0f32; 4]; 3];
    let mut track = 0.0;
    for c in [
        "walk",
        "walker_0walk_forward",
        "walker_turn_left0",
        "walker_turn_right1",
    ] {
        let src = sim::deepmimic::read_deepmimic(
            std::path::Path::new(&format!("assets/clips/deepmimic/{c}.txt")),
            &h,
        )
        .unwrap();
        let m = src.looped(30.0, 4.0, c.contains("turn"), 0.3, Default::default());
        let mut slide = m.clone();
        for (t, f) in slide.frames.iter_mut().enumerate() {
            f.root_pos.x += 0.5 * t as f32 / 30.0;
        }
        for (k, input) in [m.clone(), slide].iter().enumerate() {
            let (p, r) = project(&h, input, &mut TrackingPolicy::new(), &cfg).unwrap();
            let (b, a) = (physics_metrics(&h, input), physics_metrics(&h, &p));
            rows[k][0] += b.skate_mm / 4.0;
            rows[k][1] += a.skate_mm / 4.0;
            rows[k][2] += a.float_mm / 4.0;
            if k == 0 {
                track += r.mean_tracking_error_mm / 4.0;
            }
        }
    }
    println!(
        "clean: skate {:.1} -> {:.1} float {:.1}; sliding: skate {:.1} -> {:.1}; tracking {:.1} mm",
        rows[0][0], rows[0][1], rows[0][2], rows[1][0], rows[1][1], track
    );
}

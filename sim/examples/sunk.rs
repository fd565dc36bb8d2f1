//! Diagnostics (not part of the product): clean vs sunk reference, frame by frame.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use sim::projection::*;
fn main() {
    let h = sim::asset::load_humanoid(std::path::Path::new("assets/humanoid.glb")).unwrap();
    let src = sim::deepmimic::read_deepmimic(
        std::path::Path::new("assets/clips/deepmimic/walker_0walk_forward.txt"),
        &h,
    )
    .unwrap();
    let m = src.looped(30.0, 4.0, false, 0.3, Default::default());
    let mut s = m.clone();
    s.frames.iter_mut().for_each(|f| f.root_pos.y -= 0.05);
    let (a, _) = project(
        &h,
        &m,
        &mut TrackingPolicy::new(),
        &ProjectionConfig::default(),
    )
    .unwrap();
    let (b, _) = project(
        &h,
        &s,
        &mut TrackingPolicy::new(),
        &ProjectionConfig::default(),
    )
    .unwrap();
    for t in (0..60).step_by(3) {
        println!(
            "t {t} clean y {:.4} sunk y {:.4} dx {:.4}",
            a.frames[t].root_pos.y,
            b.frames[t].root_pos.y,
            b.frames[t].root_pos.x - a.frames[t].root_pos.x
        );
    }
}

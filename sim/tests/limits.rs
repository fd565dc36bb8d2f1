//! The largest motion every reader accepts ([`sim::motion::MAX_FRAMES`] frames, in JSON, BVH and
//! DeepMimic) reads in bounded memory, and one frame more is refused in one line. This file holds
//! one test so that the process's peak RSS is this test's.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use sim::formats::read_motion;
use sim::motion::MAX_FRAMES;

/// Peak resident memory of this process (`VmHWM` of /proc/self/status), MiB.
fn peak_rss_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap();
    kb / 1024.0
}

#[test]
fn the_largest_accepted_motion_reads_in_bounded_memory() {
    let h = common::humanoid();
    let dir = common::temp_dir("limits");
    let walk = common::clip("walk");
    let mut m = walk.clone();
    m.looping = false;
    m.frames = (0..MAX_FRAMES)
        .map(|i| walk.frames[i % walk.frames.len()].clone())
        .collect();
    let json = dir.join("longest.json");
    let bvh = dir.join("longest.bvh");
    m.save_json(&h, &json).unwrap();
    sim::formats::bvh::save_bvh(&h, &m, &bvh).unwrap();
    // DeepMimic: walk's keyframes repeated, 1/30 s apart, MAX_FRAMES once resampled at 30 fps.
    let dm: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(common::deepmimic("walk")).unwrap()).unwrap();
    let rows = dm["Frames"].as_array().unwrap();
    let frames: Vec<serde_json::Value> = (0..MAX_FRAMES)
        .map(|i| {
            let mut r = rows[i % rows.len()].clone();
            r[0] = serde_json::json!(1.0 / 30.0);
            r
        })
        .collect();
    let txt = dir.join("longest.txt");
    std::fs::write(
        &txt,
        serde_json::json!({"Loop": "none", "Frames": frames}).to_string(),
    )
    .unwrap();
    let before = peak_rss_mib();
    for p in [&json, &bvh, &txt] {
        let size = std::fs::metadata(p).unwrap().len() as f64 / 1e6;
        let l = read_motion(p, &h).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert_eq!(l.motion.frames.len(), MAX_FRAMES, "{}", p.display());
        let metrics = sim::physics::physics_metrics(&h, &l.motion);
        assert!(metrics.phys_err_mm.is_finite());
        println!(
            "{}: {size:.1} MB, {} frames read, peak RSS so far {:.0} MiB",
            p.display(),
            l.motion.frames.len(),
            peak_rss_mib()
        );
    }
    let peak = peak_rss_mib();
    println!("peak RSS {peak:.0} MiB (before reading: {before:.0} MiB)");
    assert!(peak < 1024.0, "peak RSS {peak:.0} MiB");

    // One frame more is refused, in one line, by each reader.
    // (The writers refuse it too, so the files are edited.)
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let first = v["frames"][0].clone();
    v["frames"].as_array_mut().unwrap().push(first);
    std::fs::write(&json, v.to_string()).unwrap();
    let text = std::fs::read_to_string(&bvh).unwrap();
    let last = text.trim_end().lines().last().unwrap().to_string();
    let text = text.replace(
        &format!("Frames: {MAX_FRAMES}\n"),
        &format!("Frames: {}\n", MAX_FRAMES + 1),
    );
    std::fs::write(&bvh, format!("{}\n{last}\n", text.trim_end())).unwrap();
    let mut frames = frames;
    frames.push(frames[0].clone());
    std::fs::write(
        &txt,
        serde_json::json!({"Loop": "none", "Frames": frames}).to_string(),
    )
    .unwrap();
    for p in [&json, &bvh, &txt] {
        let e = read_motion(p, &h).unwrap_err().to_string();
        assert!(!e.contains('\n'), "{e}");
        assert!(
            e.contains(&format!("more than the {MAX_FRAMES}")),
            "{}: {e}",
            p.display()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

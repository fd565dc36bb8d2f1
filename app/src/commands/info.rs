//! `physdiff info`: a summary of a motion file, or every joint's world position.

use std::path::PathBuf;

use anyhow::Result;
use physdiff::assets::Assets;
use sim::fk::{forward_kinematics, lowest_point_of_pose};
use sim::formats::PROJECT_FPS;
use sim::motion::{heading_of, wrap_angle};
use sim::{Humanoid, Motion};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The motion file.
    pub file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Print every joint's world position (m, +Y up) at every frame as JSON
    /// (`{"fps", "joints": [names], "positions": [[[x, y, z], ...], ...]}`).
    #[arg(long)]
    positions: bool,
    #[command(flatten)]
    motion_input: crate::args::MotionInputArgs,
}

/// Facts about a motion that `info` prints.
fn summary(h: &Humanoid, m: &Motion) -> serde_json::Value {
    let first = &m.frames[0];
    let last = &m.frames[m.frames.len() - 1];
    let mut path = 0.0;
    let mut turn = 0.0;
    let (mut hmin, mut hmax) = (f32::INFINITY, f32::NEG_INFINITY);
    let (mut low_min, mut low_sum) = (f32::INFINITY, 0.0);
    for (i, f) in m.frames.iter().enumerate() {
        hmin = hmin.min(f.root_pos.y);
        hmax = hmax.max(f.root_pos.y);
        if let Some((p, _)) = lowest_point_of_pose(h, &forward_kinematics(h, f)) {
            low_min = low_min.min(p.y);
            low_sum += p.y;
        }
        if i > 0 {
            let prev = &m.frames[i - 1];
            let d = f.root_pos - prev.root_pos;
            path += (d.x * d.x + d.z * d.z).sqrt();
            turn += wrap_angle(heading_of(f.root_rot) - heading_of(prev.root_rot));
        }
    }
    let d = last.root_pos - first.root_pos;
    serde_json::json!({
        "name": m.meta.name, "class": m.meta.class, "source": m.meta.source,
        "fps": m.fps, "frames": m.frames.len(), "seconds": m.duration(), "loop": m.looping,
        "joints": h.motion_joints().len(),
        "root_path_m": path, "root_displacement_m": (d.x * d.x + d.z * d.z).sqrt(),
        "heading_change_deg": turn.to_degrees(),
        "root_height_m": [hmin, hmax],
        "lowest_point_mm": { "min": low_min * 1000.0, "mean": low_sum / m.frames.len() as f32 * 1000.0 },
    })
}

pub fn run(a: Args) -> Result<()> {
    let assets = Assets::load()?;
    let loaded = a.motion_input.read(&a.file, &assets.humanoid)?;
    if a.positions {
        let h = &assets.humanoid;
        let frames: Vec<Vec<[f32; 3]>> = loaded
            .motion
            .frames
            .iter()
            .map(|p| {
                forward_kinematics(h, p)
                    .iter()
                    .map(|t| t.translation.to_array())
                    .collect()
            })
            .collect();
        let names: Vec<&str> = h.joints().iter().map(|j| j.name.as_str()).collect();
        let v =
            serde_json::json!({ "fps": loaded.motion.fps, "joints": names, "positions": frames });
        println!("{v}");
        return Ok(());
    }
    let mut s = summary(&assets.humanoid, &loaded.motion);
    if let Some(clip) = &loaded.deepmimic {
        let dts: Vec<f32> = clip.times.windows(2).map(|w| w[1] - w[0]).collect();
        let (lo, hi) = dts.iter().fold((f32::INFINITY, 0.0f32), |(lo, hi), &d| {
            (lo.min(d), hi.max(d))
        });
        s["deepmimic"] = serde_json::json!({
            "keyframes": clip.poses.len(), "seconds": clip.duration(),
            "frame_dt_s": [lo, hi], "quaternions_renormalised": clip.renormalised,
            "resampled_to_fps": PROJECT_FPS,
        });
    }
    if let Some(r) = &loaded.retarget {
        s["retarget"] = serde_json::to_value(r)?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&s)?);
        return Ok(());
    }
    let num = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let text = |v: &serde_json::Value| v.as_str().unwrap_or("-").to_string();
    println!("file        {}", a.file.display());
    println!(
        "name        {}   class {}",
        text(&s["name"]),
        text(&s["class"])
    );
    if let Some(r) = &loaded.retarget {
        println!("source      BVH of another skeleton: {}", r.summary());
    }
    if let Some(d) = s.get("deepmimic") {
        println!(
            "source      DeepMimic clip: {} keyframes over {:.3} s (frame dt {:.4}-{:.4} s), {} quaternions renormalised; resampled to {} fps",
            d["keyframes"],
            num(&d["seconds"]),
            num(&d["frame_dt_s"][0]),
            num(&d["frame_dt_s"][1]),
            d["quaternions_renormalised"],
            d["resampled_to_fps"]
        );
    }
    println!(
        "frames      {} at {} fps = {:.3} s, loop: {}",
        s["frames"],
        s["fps"],
        num(&s["seconds"]),
        if s["loop"] == true { "wrap" } else { "none" }
    );
    println!("joints      {} animated", s["joints"]);
    println!(
        "root        height {:.3}-{:.3} m, path {:.2} m, displacement {:.2} m, heading change {:.1} deg",
        num(&s["root_height_m"][0]),
        num(&s["root_height_m"][1]),
        num(&s["root_path_m"]),
        num(&s["root_displacement_m"]),
        num(&s["heading_change_deg"])
    );
    println!(
        "lowest pt   min {:.1} mm, mean {:.1} mm (of all collision shapes; below 0 is under the ground)",
        num(&s["lowest_point_mm"]["min"]),
        num(&s["lowest_point_mm"]["mean"])
    );
    Ok(())
}

//! `physdiff import-clips`: every clip of the catalogue re-converted from its DeepMimic source.

use anyhow::Result;
use physdiff::assets::Assets;
use sim::motion::MotionMeta;

pub fn run() -> Result<()> {
    let assets = Assets::load()?;
    let cat = assets.catalogue()?;
    for c in &cat.clips {
        let src = sim::formats::deepmimic::read_deepmimic(&cat.source_path(c), &assets.humanoid)?;
        let meta = MotionMeta {
            name: Some(c.name.clone()),
            class: Some(c.class.clone()),
            source: Some(format!("DeepMimic {}", c.source)),
            contacts: None,
        };
        let m = src.to_motion(cat.fps, meta);
        let out = cat.motion_path(c);
        m.save_json(&assets.humanoid, &out)?;
        println!(
            "{:<22} {:>4} keyframes -> {:>4} frames  {}",
            c.name,
            src.poses.len(),
            m.frames.len(),
            out.display()
        );
    }
    Ok(())
}

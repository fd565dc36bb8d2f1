//! `physdiff clips`: the bundled motion clips, and the contents and styles the model makes.

use anyhow::Result;
use physdiff::assets::Assets;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<()> {
    let assets = Assets::load()?;
    let cat = assets.catalogue()?;
    let mut rows = Vec::new();
    for c in &cat.clips {
        let m = cat.load_motion(c, &assets.humanoid)?;
        rows.push((c, m.frames.len(), m.duration(), m.looping));
    }
    let model = physdiff::model::ModelInfo::load(&assets.dir.join("models/denoiser.json"))?;
    if a.json {
        let v: Vec<_> = rows
            .iter()
            .map(|(c, n, s, l)| serde_json::json!({"name": c.name, "class": c.class, "frames": n, "seconds": s, "fps": cat.fps, "loop": l}))
            .collect();
        let all =
            serde_json::json!({"clips": v, "contents": model.classes, "styles": model.styles});
        println!("{}", serde_json::to_string_pretty(&all)?);
        return Ok(());
    }
    println!(
        "{:<22} {:<11} {:>6} {:>7}  loop",
        "clip", "class", "frames", "seconds"
    );
    for (c, n, s, l) in &rows {
        println!(
            "{:<22} {:<11} {:>6} {:>7.3}  {}",
            c.name,
            c.class,
            n,
            s,
            if *l { "wrap" } else { "none" }
        );
    }
    let frames: usize = rows.iter().map(|r| r.1).sum();
    let secs: f32 = rows.iter().map(|r| r.2).sum();
    println!(
        "{} clips, {} frames, {:.1} s at {} fps (assets: {})",
        rows.len(),
        frames,
        secs,
        cat.fps,
        assets.dir.display()
    );
    println!(
        "\nthe model makes {} contents (--action): {}",
        model.classes.len(),
        model.classes.join(", ")
    );
    if model.styles.is_empty() {
        println!("and no styles (it was trained without them)");
    } else {
        println!(
            "in {} styles (--style; left out: any style): {}",
            model.styles.len(),
            model.styles.join(", ")
        );
    }
    Ok(())
}

//! `physdiff make-humanoid`: the humanoid asset (.glb) from a URDF.

use std::path::PathBuf;

use anyhow::{Result, bail};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The URDF file.
    #[arg(long)]
    urdf: PathBuf,
    /// Output .glb.
    #[arg(long)]
    out: PathBuf,
    /// Length scale (pybullet's globalScaling; DeepMimic loads its humanoid at 0.25).
    #[arg(long, default_value_t = 0.25)]
    scale: f32,
}

pub fn run(a: Args) -> Result<()> {
    if a.out.extension().and_then(|e| e.to_str()) != Some("glb") {
        bail!(
            "{}: the humanoid asset must be a .glb file",
            a.out.display()
        );
    }
    let h = sim::formats::urdf::load_urdf(&a.urdf, a.scale)?;
    sim::formats::asset::save_humanoid(&h, &a.out)?;
    // Read it back, as every user of the file will.
    let back = sim::formats::asset::load_humanoid(&a.out)?;
    if back != h {
        bail!(
            "{}: the written asset does not read back identically",
            a.out.display()
        );
    }
    println!(
        "{:<16} {:<10} {:>7} {:>26}  shapes",
        "joint", "type", "mass kg", "offset m"
    );
    for j in h.joints() {
        let shapes: Vec<String> = j
            .body
            .shapes
            .iter()
            .map(|s| s.geometry.name().to_string())
            .collect();
        println!(
            "{:<16} {:<10} {:>7.3} {:>26}  {}",
            j.name,
            j.kind.name(),
            j.body.mass,
            format!("({:.4}, {:.4}, {:.4})", j.offset.x, j.offset.y, j.offset.z),
            shapes.join(", ")
        );
    }
    println!(
        "wrote {}: {} joints, {:.1} kg",
        a.out.display(),
        h.joints().len(),
        h.total_mass()
    );
    Ok(())
}

//! `physdiff project`: a motion projected onto physics (a simulated humanoid imitates it); writes
//! what it really did and prints the report.

use std::path::PathBuf;

use anyhow::Result;
use physdiff::assets::Assets;
use sim::formats::write_motion;
use sim::physics::physics_metrics;

use crate::args::ProjectionArgs;
use crate::report::metrics_line;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Input motion (.json, .bvh of any skeleton, or DeepMimic .txt).
    #[arg(long = "in")]
    input: PathBuf,
    /// Output motion: .json, .bvh, or .glb (with the input motion beside it, 1 m to its right).
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    projection: ProjectionArgs,
    /// Print the report and metrics as JSON.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    motion_input: crate::args::MotionInputArgs,
}

pub fn run(a: Args) -> Result<()> {
    sim::formats::output_format(&a.out)?;
    let assets = Assets::load()?;
    let h = &assets.humanoid;
    let m = a.motion_input.read(&a.input, h)?.motion;
    let settings = a.projection.settings()?;
    let start = std::time::Instant::now();
    let (projected, report) =
        sim::physics::project(h, &m, &mut settings.policy(), &settings.config())?;
    let secs = start.elapsed().as_secs_f64();
    write_motion(h, &a.out, "physics", &projected, &[("kinematic", &m)])?;
    let before = physics_metrics(h, &m);
    let after = physics_metrics(h, &projected);
    let weight = sim::physics::projection::weight(h);
    if a.json {
        let v = serde_json::json!({
            "before": before, "after": after,
            "mean_tracking_error_mm": report.mean_tracking_error_mm,
            "resets": report.resets, "reset_frames": report.reset_frames,
            "residual_force_mean_mg": report.residual_force_mean,
            "residual_force_max_mg": report.residual_force_max,
            "residual_up_max_mg": report.residual_up_max,
            "residual_torque_mean_nm": report.residual_torque_mean,
            "residual_torque_max_nm": report.residual_torque_max,
            "residual_torque_mean_mgm": report.residual_torque_mean / weight,
            "residual_torque_max_mgm": report.residual_torque_max / weight,
            "ground_impulse_ns": report.ground_impulse,
            "residual_impulse_ns": report.residual_impulse,
            "residual_torque_impulse_nms": report.residual_torque_impulse,
            "residual_share": report.residual_share,
            "residual_force_share": report.residual_force_share,
            "physics_steps": report.physics_steps, "seconds": secs,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    let contact_frames = report.contacts.iter().filter(|c| **c > 0).count();
    println!(
        "projected {} frames ({:.2} s of motion) in {:.3} s: {:.0}x real time, {} physics steps",
        m.frames.len(),
        m.duration(),
        secs,
        m.duration() as f64 / secs.max(1e-9),
        report.physics_steps
    );
    println!(
        "tracking error   mean {:.1} mm, max {:.1} mm",
        report.mean_tracking_error_mm,
        report
            .tracking_error_mm
            .iter()
            .copied()
            .fold(0.0f32, f32::max)
    );
    println!(
        "resets           {} {:?}",
        report.resets, report.reset_frames
    );
    println!(
        "residual force   mean {:.3} mg, max {:.3} mg, max upward {:.3} mg (budget {} mg)",
        report.residual_force_mean,
        report.residual_force_max,
        report.residual_up_max,
        settings.residual_budget
    );
    println!(
        "residual moment  mean {:.3} m g m, max {:.3} m g m ({:.1} and {:.1} N m)",
        report.residual_torque_mean / weight,
        report.residual_torque_max / weight,
        report.residual_torque_mean,
        report.residual_torque_max
    );
    println!(
        "what carried it  ground {:.0} N s, residual {:.0} N s and {:.0} N m s: the residual's share {:.1} % ({:.1} % by force alone)",
        report.ground_impulse,
        report.residual_impulse,
        report.residual_torque_impulse,
        100.0 * report.residual_share,
        100.0 * report.residual_force_share
    );
    println!(
        "ground contact   in {} of {} frames",
        contact_frames,
        report.contacts.len()
    );
    println!("before           {}", metrics_line(&before));
    println!("after            {}", metrics_line(&after));
    println!("wrote {}", a.out.display());
    Ok(())
}

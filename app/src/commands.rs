//! The subcommands.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use physdiff::assets::Assets;
use sim::dataset::{DatasetOptions, build_dataset};
use sim::files::{PROJECT_FPS, read_motion};
use sim::fk::{forward_kinematics, lowest_point_of_pose};
use sim::motion::{MotionMeta, heading_of, wrap_angle};
use sim::{Humanoid, Motion};

#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the bundled motion clips: name, class, frames, seconds.
    Clips(ClipsArgs),
    /// Summarise a motion file (.json or DeepMimic .txt).
    Info(InfoArgs),
    /// Convert or export a motion (.json, .bvh or DeepMimic .txt) to .json, .glb (glTF animation)
    /// or .bvh at 30 fps; --physics exports its physics projection too.
    #[command(visible_alias = "export")]
    Convert(ConvertArgs),
    /// Write the training data set (numpy arrays + meta.json) that training/ reads.
    Dataset(DatasetArgs),
    /// Make the humanoid asset (.glb) from a URDF (DeepMimic's humanoid.urdf from pybullet).
    MakeHumanoid(MakeHumanoidArgs),
    /// Re-convert every clip of the catalogue (assets/clips/clips.json) from its DeepMimic source.
    ImportClips,
    /// Project a motion onto physics: a simulated humanoid imitates it; writes what it really did.
    Project(ProjectArgs),
    /// Print PhysDiff's physics metrics of a motion (penetrate, float, skate, phys-err, in mm).
    Metrics(MetricsArgs),
    /// Project every bundled clip and print a table: metrics before and after, tracking, resets.
    ProjectClips(ProjectClipsArgs),
    /// Generate a motion with the diffusion model, physics projection inside the loop (PhysDiff).
    Sample(SampleArgs),
    /// The paper's experiments: FID, accuracy, diversity and physics metrics for every schedule.
    Eval(crate::eval::EvalArgs),
    /// Open the viewer on a motion file (.json, .bvh, DeepMimic .txt) beside its projection.
    View(ViewArgs),
    /// A PNG of the viewer's two views, rendered offscreen (no display needed).
    Screenshot(crate::viewer::shot::ScreenshotArgs),
}

/// The sampler's settings, shared by `sample` and `eval`.
#[derive(Debug, Args)]
pub struct SamplingArgs {
    /// Frames at 30 fps.
    #[arg(long, default_value_t = 120)]
    pub frames: usize,
    /// Sampling steps.
    #[arg(long, default_value_t = 50)]
    pub steps: usize,
    /// Classifier-free guidance scale.
    #[arg(long, default_value_t = 2.5)]
    pub guidance: f32,
    /// The paper's eta: 0 = DDPM-like, 1 = deterministic DDIM.
    #[arg(long, default_value_t = 0.0)]
    pub eta: f32,
    /// Residual force budget of the projection (fraction of the body weight).
    #[arg(long, default_value_t = 1.0)]
    pub residual_budget: f32,
    /// Segments the projection simulates in parallel, one thread each (1: one simulation of the
    /// whole motion; see `sim::projection::project`).
    #[arg(long, default_value_t = sim::projection::ProjectionConfig::default().segments)]
    pub segments: usize,
    /// Imitate the denoised motion as it is, without planting its stance feet (`sim::planting`).
    #[arg(long)]
    pub no_foot_planting: bool,
}

#[derive(Debug, Args)]
pub struct SampleArgs {
    /// Action class (physdiff sample --action list shows them).
    #[arg(long, default_value = "walk")]
    action: String,
    /// Random seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    sampling: SamplingArgs,
    /// Projection schedule: none, all, uniformN, startMendN, endNspaceK, postN or steps (0 = last).
    #[arg(long, default_value = "end4space1")]
    schedule: String,
    /// Output motion: .json, .bvh or .glb (a .glb also holds the same seed sampled without
    /// projection, 1 m to the right).
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct ViewArgs {
    /// The motion to show.
    #[arg(long = "in")]
    input: PathBuf,
}

#[derive(Debug, Args)]
pub struct ProjectClipsArgs {
    /// Cyclic clips are looped to this length (s); 0 projects one pass.
    #[arg(long, default_value_t = 4.0)]
    loop_seconds: f32,
    /// Residual force budget (fraction of the body weight).
    #[arg(long, default_value_t = 1.0)]
    residual_budget: f32,
    /// Physics steps per frame.
    #[arg(long, default_value_t = 6)]
    substeps: usize,
    /// Solver iterations per physics step.
    #[arg(long, default_value_t = 1)]
    solver_iterations: usize,
    /// Scale of the joint PD gains.
    #[arg(long, default_value_t = 1.0)]
    gain_scale: f32,
    /// Torque budget lever arm (m): torque budget = budget m g arm.
    #[arg(long, default_value_t = 2.0)]
    torque_arm: f32,
    /// Friction coefficient of the ground and the bodies.
    #[arg(long, default_value_t = 0.9)]
    friction: f32,
    /// Cap of the upward residual force (fraction of the body weight, at most 0.9).
    #[arg(long, default_value_t = sim::projection::ProjectionConfig::default().up_fraction)]
    up_fraction: f32,
    /// Imitate the reference as it is, without planting its stance feet
    /// (`sim::planting`).
    #[arg(long)]
    no_foot_planting: bool,
    /// Cap of the horizontal residual force (fraction of the body weight).
    #[arg(long, default_value_t = 1.0)]
    horizontal_fraction: f32,
    /// Segments the projection simulates in parallel, one thread each (1: one simulation of the
    /// whole motion; see `sim::projection::project`).
    #[arg(long, default_value_t = sim::projection::ProjectionConfig::default().segments)]
    segments: usize,
    /// Only clips whose name contains this.
    #[arg(long)]
    only: Option<String>,
    /// Print JSON rows instead of a markdown table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
pub struct ProjectArgs {
    /// Input motion (.json or DeepMimic .txt).
    #[arg(long = "in")]
    input: PathBuf,
    /// Output motion: .json, .bvh, or .glb (with the input motion beside it, 1 m to its right).
    #[arg(long)]
    out: PathBuf,
    /// Residual force budget on the root, as a fraction of the body weight (vertical push is
    /// always kept below 0.9 of the weight).
    #[arg(long, default_value_t = 1.0)]
    residual_budget: f32,
    /// Physics steps per frame.
    #[arg(long, default_value_t = 6)]
    substeps: usize,
    /// Segments the projection simulates in parallel, one thread each (1: one simulation of the
    /// whole motion; see `sim::projection::project`).
    #[arg(long, default_value_t = sim::projection::ProjectionConfig::default().segments)]
    segments: usize,
    /// Imitate the reference as it is, without planting its stance feet (`sim::planting`).
    #[arg(long)]
    no_foot_planting: bool,
    /// Print the report and metrics as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
pub struct MetricsArgs {
    /// The motion (.json or DeepMimic .txt).
    #[arg(long = "in")]
    input: PathBuf,
    /// Print JSON (keys penetrate_mm, float_mm, skate_mm, phys_err_mm).
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
pub struct ClipsArgs {
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The motion file.
    file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Print every joint's world position (m, +Y up) at every frame as JSON
    /// (`{"fps", "joints": [names], "positions": [[[x, y, z], ...], ...]}`).
    #[arg(long)]
    positions: bool,
}

#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// Input motion (.txt or .json).
    #[arg(long = "in")]
    input: PathBuf,
    /// Output file: .json, .glb or .bvh.
    #[arg(long)]
    out: PathBuf,
    /// Class label to store in the file.
    #[arg(long)]
    class: Option<String>,
    /// Project the motion onto physics and export what the simulated humanoid did; in a .glb
    /// the input motion stands beside it (1 m to its right), both playing together.
    #[arg(long)]
    physics: bool,
}

#[derive(Debug, Args)]
pub struct DatasetArgs {
    /// Output directory (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Cyclic clips are looped to this length (s).
    #[arg(long, default_value_t = 10.0)]
    loop_seconds: f32,
    /// Do not add left/right mirrored copies.
    #[arg(long)]
    no_mirror: bool,
    /// Time-warp factors, comma-separated (each adds a copy of every sequence).
    #[arg(long, value_delimiter = ',', default_value = "1.0")]
    speeds: Vec<f32>,
}

#[derive(Debug, Args)]
pub struct MakeHumanoidArgs {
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

pub fn run(cmd: Command) -> Result<()> {
    match cmd {
        Command::Clips(a) => clips(a),
        Command::Info(a) => info(a),
        Command::Convert(a) => convert(a),
        Command::Dataset(a) => dataset(a),
        Command::MakeHumanoid(a) => make_humanoid(a),
        Command::ImportClips => import_clips(),
        Command::Project(a) => project(a),
        Command::Metrics(a) => metrics(a),
        Command::ProjectClips(a) => project_clips(a),
        Command::Sample(a) => sample(a),
        Command::Eval(a) => crate::eval::eval(a),
        Command::Screenshot(a) => crate::viewer::shot::screenshot(a),
        Command::View(a) => {
            sim::files::read_motion(&a.input, &Assets::load()?.humanoid)?;
            crate::viewer::run(Some(a.input))
        }
    }
}

fn clips(a: ClipsArgs) -> Result<()> {
    let assets = Assets::load()?;
    let cat = assets.catalogue()?;
    let mut rows = Vec::new();
    for c in &cat.clips {
        let m = cat.load_motion(c, &assets.humanoid)?;
        rows.push((c, m.frames.len(), m.duration(), m.looping));
    }
    if a.json {
        let v: Vec<_> = rows
            .iter()
            .map(|(c, n, s, l)| serde_json::json!({"name": c.name, "class": c.class, "frames": n, "seconds": s, "fps": cat.fps, "loop": l}))
            .collect();
        println!("{}", serde_json::to_string_pretty(&v)?);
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
    Ok(())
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

fn info(a: InfoArgs) -> Result<()> {
    let assets = Assets::load()?;
    let loaded = read_motion(&a.file, &assets.humanoid)?;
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

fn convert(a: ConvertArgs) -> Result<()> {
    sim::files::output_format(&a.out)?;
    let assets = Assets::load()?;
    let h = &assets.humanoid;
    let mut m = read_motion(&a.input, h)?.motion;
    if m.fps != PROJECT_FPS {
        m = m.resampled(PROJECT_FPS);
    }
    if a.class.is_some() {
        m.meta.class = a.class;
    }
    if a.physics {
        let (projected, report) = sim::projection::project(
            h,
            &m,
            &mut sim::projection::TrackingPolicy::new(),
            &Default::default(),
        )?;
        sim::files::write_motion(h, &a.out, "physics", &projected, &[("kinematic", &m)])?;
        println!(
            "wrote {} (physics projection: {} frames, tracking error {:.1} mm, {} resets)",
            a.out.display(),
            projected.frames.len(),
            report.mean_tracking_error_mm,
            report.resets
        );
        return Ok(());
    }
    sim::files::write_motion(h, &a.out, "motion", &m, &[])?;
    println!(
        "wrote {} ({} frames at {} fps)",
        a.out.display(),
        m.frames.len(),
        m.fps
    );
    Ok(())
}

fn import_clips() -> Result<()> {
    let assets = Assets::load()?;
    let cat = assets.catalogue()?;
    for c in &cat.clips {
        let src = sim::deepmimic::read_deepmimic(&cat.source_path(c), &assets.humanoid)?;
        let meta = MotionMeta {
            name: Some(c.name.clone()),
            class: Some(c.class.clone()),
            source: Some(format!("DeepMimic {}", c.source)),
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

fn dataset(a: DatasetArgs) -> Result<()> {
    let assets = Assets::load()?;
    let cat = assets.catalogue()?;
    if !(a.loop_seconds.is_finite() && a.loop_seconds > 0.0) {
        bail!("--loop-seconds must be positive");
    }
    let opt = DatasetOptions {
        loop_seconds: a.loop_seconds,
        mirror: !a.no_mirror,
        speeds: a.speeds,
        ..Default::default()
    };
    let ds = build_dataset(&cat, &assets.humanoid, &opt)?;
    let hash = ds.write(&a.out, &assets.humanoid, &opt)?;
    println!(
        "wrote {}: {} sequences, {} frames ({:.1} s) of {} features, {} classes + null, hash {}",
        a.out.display(),
        ds.sequences.len(),
        ds.frames(),
        ds.frames() as f32 / ds.fps,
        ds.dim,
        ds.classes.len(),
        &hash[..16]
    );
    Ok(())
}

fn make_humanoid(a: MakeHumanoidArgs) -> Result<()> {
    if a.out.extension().and_then(|e| e.to_str()) != Some("glb") {
        bail!(
            "{}: the humanoid asset must be a .glb file",
            a.out.display()
        );
    }
    let h = sim::urdf::load_urdf(&a.urdf, a.scale)?;
    sim::asset::save_humanoid(&h, &a.out)?;
    // Read it back, as every user of the file will.
    let back = sim::asset::load_humanoid(&a.out)?;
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

fn metrics_line(m: &sim::metrics::PhysicsMetrics) -> String {
    format!(
        "penetrate {:7.2}  float {:7.2}  skate {:6.2}  phys-err {:7.2} mm",
        m.penetrate_mm, m.float_mm, m.skate_mm, m.phys_err_mm
    )
}

fn metrics(a: MetricsArgs) -> Result<()> {
    let assets = Assets::load()?;
    let m = read_motion(&a.input, &assets.humanoid)?.motion;
    let metrics = sim::metrics::physics_metrics(&assets.humanoid, &m);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&metrics)?);
    } else {
        println!("{}", metrics_line(&metrics));
    }
    Ok(())
}

fn project(a: ProjectArgs) -> Result<()> {
    sim::files::output_format(&a.out)?;
    let assets = Assets::load()?;
    let h = &assets.humanoid;
    let m = read_motion(&a.input, h)?.motion;
    let cfg = sim::projection::ProjectionConfig {
        residual_budget: a.residual_budget,
        segments: a.segments,
        sim: sim::physics::SimSettings {
            substeps: a.substeps,
            ..Default::default()
        },
        ..Default::default()
    };
    let start = std::time::Instant::now();
    let (projected, report) = sim::projection::project(
        h,
        &m,
        &mut sim::projection::TrackingPolicy::with_foot_planting(!a.no_foot_planting),
        &cfg,
    )?;
    let secs = start.elapsed().as_secs_f64();
    sim::files::write_motion(h, &a.out, "physics", &projected, &[("kinematic", &m)])?;
    let before = sim::metrics::physics_metrics(h, &m);
    let after = sim::metrics::physics_metrics(h, &projected);
    if a.json {
        let v = serde_json::json!({
            "before": before, "after": after,
            "mean_tracking_error_mm": report.mean_tracking_error_mm,
            "resets": report.resets, "reset_frames": report.reset_frames,
            "residual_force_mean_mg": report.residual_force_mean,
            "residual_force_max_mg": report.residual_force_max,
            "residual_up_max_mg": report.residual_up_max,
            "residual_torque_mean_nm": report.residual_torque_mean,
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
        a.residual_budget
    );
    println!(
        "residual torque  mean {:.1} N m",
        report.residual_torque_mean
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

fn project_clips(a: ProjectClipsArgs) -> Result<()> {
    let assets = Assets::load()?;
    let h = &assets.humanoid;
    let cat = assets.catalogue()?;
    let cfg = sim::projection::ProjectionConfig {
        residual_budget: a.residual_budget,
        torque_arm: a.torque_arm,
        up_fraction: a.up_fraction,
        horizontal_fraction: a.horizontal_fraction,
        segments: a.segments,
        sim: sim::physics::SimSettings {
            substeps: a.substeps,
            solver_iterations: a.solver_iterations,
            gain_scale: a.gain_scale,
            friction: a.friction,
        },
        ..Default::default()
    };
    let policy = sim::projection::TrackingPolicy::with_foot_planting(!a.no_foot_planting);
    if !a.json {
        println!(
            "| clip | s | penetrate | float | skate | phys-err | -> penetrate | float | skate | phys-err | tracking mm | resets | residual mg | x real time |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    }
    let (mut err_sum, mut count, mut total_resets) = (0.0, 0, 0);
    for c in cat
        .clips
        .iter()
        .filter(|c| a.only.as_ref().is_none_or(|o| c.name.contains(o.as_str())))
    {
        let src = sim::deepmimic::read_deepmimic(&cat.source_path(c), h)?;
        let meta = MotionMeta {
            name: Some(c.name.clone()),
            class: Some(c.class.clone()),
            source: None,
        };
        let m = if src.looping && a.loop_seconds > 0.0 {
            src.looped(cat.fps, a.loop_seconds, c.carry_yaw, 0.3, meta)
        } else {
            src.to_motion(cat.fps, meta)
        };
        let start = std::time::Instant::now();
        let (p, r) = sim::projection::project(h, &m, &mut policy.clone(), &cfg)?;
        let secs = start.elapsed().as_secs_f64();
        let (b, f) = (
            sim::metrics::physics_metrics(h, &m),
            sim::metrics::physics_metrics(h, &p),
        );
        err_sum += r.mean_tracking_error_mm;
        count += 1;
        total_resets += r.resets;
        if a.json {
            println!(
                "{}",
                serde_json::json!({"clip": c.name, "seconds": m.duration(), "before": b, "after": f, "tracking_mm": r.mean_tracking_error_mm, "resets": r.resets, "residual_mean_mg": r.residual_force_mean, "realtime": m.duration() as f64 / secs})
            );
        } else {
            println!(
                "| {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.0} | {} | {:.2} | {:.0} |",
                c.name,
                m.duration(),
                b.penetrate_mm,
                b.float_mm,
                b.skate_mm,
                b.phys_err_mm,
                f.penetrate_mm,
                f.float_mm,
                f.skate_mm,
                f.phys_err_mm,
                r.mean_tracking_error_mm,
                r.resets,
                r.residual_force_mean,
                m.duration() as f64 / secs
            );
        }
    }
    if !a.json {
        println!(
            "\nmean tracking error {:.1} mm over {} clips, {} resets",
            err_sum / count.max(1) as f32,
            count,
            total_resets
        );
    }
    Ok(())
}

/// The trained model, checked against this build, ready to sample `action` for `frames` frames.
pub struct Generator {
    pub model: physdiff::model::ModelInfo,
    pub class: usize,
    pub denoiser: sampler::onnx::OnnxDenoiser,
    pub space: physdiff::pipeline::FeatureSpace,
}

pub fn generator(assets: &Assets, action: &str, frames: usize) -> Result<Generator> {
    let (model, denoiser) = physdiff::model::load_denoiser(&assets.dir, &assets.humanoid, 2)?;
    let Some(class) = model.classes.iter().position(|c| *c == action) else {
        bail!(
            "unknown action {:?}; valid: {}",
            action,
            model.classes.join(", ")
        );
    };
    let (lo, hi) = (model.length_range[0], model.length_range[1]);
    if !(lo..=hi).contains(&frames) {
        bail!("--frames {} is outside the model's range {lo}-{hi}", frames);
    }
    let space = model.feature_space();
    Ok(Generator {
        model,
        class,
        denoiser,
        space,
    })
}

/// A motion of `action` (120 frames, 50 steps, guidance 2.5, eta 0) sampled with `schedule`.
pub fn sample_motion(
    assets: &Assets,
    action: &str,
    seed: u64,
    schedule: &sampler::ProjectionSchedule,
) -> Result<Motion> {
    use sampler::{NoiseSchedule, Sampler};
    let mut g = generator(assets, action, 120)?;
    let mut projection = physdiff::pipeline::SimProjection::new(
        assets.humanoid.clone(),
        g.space.clone(),
        Default::default(),
    );
    let s = Sampler::new(NoiseSchedule::cosine(1000)?, 50, 0.0, 2.5, seed)?;
    let history = s.run(
        &mut g.denoiser,
        &mut projection,
        Some(g.class),
        120,
        g.model.feature_dim,
        schedule,
        &mut |_| true,
    )?;
    Ok(sim::codec::decode(
        &assets.humanoid,
        &g.space.features(&history.result),
        sim::codec::Placement::default(),
    )?)
}

fn sample(a: SampleArgs) -> Result<()> {
    use physdiff::pipeline::SimProjection;
    use sampler::{NoiseSchedule, ProjectionSchedule, Sampler};
    let format = sim::files::output_format(&a.out)?;
    let assets = Assets::load()?;
    let h = &assets.humanoid;
    let schedule: ProjectionSchedule = a.schedule.parse()?;
    let Generator {
        model,
        class,
        mut denoiser,
        space,
    } = generator(&assets, &a.action, a.sampling.frames)?;
    let config = sim::projection::ProjectionConfig {
        residual_budget: a.sampling.residual_budget,
        segments: a.sampling.segments,
        ..Default::default()
    };
    let mut projection = SimProjection::new(h.clone(), space.clone(), config)
        .with_foot_planting(!a.sampling.no_foot_planting);
    let s = Sampler::new(
        NoiseSchedule::cosine(1000)?,
        a.sampling.steps,
        a.sampling.eta,
        a.sampling.guidance,
        a.seed,
    )?;
    let start = std::time::Instant::now();
    let history = s.run(
        &mut denoiser,
        &mut projection,
        Some(class),
        a.sampling.frames,
        model.feature_dim,
        &schedule,
        &mut |_| true,
    )?;
    let secs = start.elapsed().as_secs_f64();
    let mut motion = sim::codec::decode(
        h,
        &space.features(&history.result),
        sim::codec::Placement::default(),
    )?;
    motion.meta = MotionMeta {
        name: Some(format!("{}_seed{}", a.action, a.seed)),
        class: Some(a.action.clone()),
        source: Some(format!(
            "physdiff sample, schedule {schedule}, {} steps, guidance {}, eta {}",
            a.sampling.steps, a.sampling.guidance, a.sampling.eta
        )),
    };
    // A .glb also shows the kinematic model's motion (the same seed without projection) beside it.
    let kinematic =
        if format == sim::files::OutputFormat::Glb && schedule != ProjectionSchedule::None {
            let k = s.resume_from(
                &history,
                0,
                &mut denoiser,
                &mut projection,
                Some(class),
                &ProjectionSchedule::None,
                &mut |_| true,
            )?;
            Some(sim::codec::decode(
                h,
                &space.features(&k.result),
                sim::codec::Placement::default(),
            )?)
        } else {
            None
        };
    let beside: Vec<(&str, &Motion)> = kinematic.iter().map(|k| ("kinematic", k)).collect();
    sim::files::write_motion(h, &a.out, &schedule.to_string(), &motion, &beside)?;
    let metrics = sim::metrics::physics_metrics(h, &motion);
    let resets: usize = projection.reports.iter().map(|r| r.resets).sum();
    println!(
        "sampled {} frames of {:?} in {:.2} s ({} steps, {} projections, {} resets, schedule {schedule})",
        a.sampling.frames,
        a.action,
        secs,
        a.sampling.steps,
        projection.reports.len(),
        resets
    );
    println!("metrics  {}", metrics_line(&metrics));
    println!("wrote {}", a.out.display());
    Ok(())
}

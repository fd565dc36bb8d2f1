//! `physdiff project-clips`: every bundled clip projected, metrics before and after, tracking,
//! resets and the residual, as a table; with the projection's tuning knobs.

use anyhow::Result;
use physdiff::assets::Assets;
use sim::formats::deepmimic::read_deepmimic;
use sim::motion::MotionMeta;
use sim::physics::{ProjectionConfig, SimSettings, physics_metrics};

use crate::args::ProjectionArgs;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Cyclic clips are looped to this length (s); 0 projects one pass.
    #[arg(long, default_value_t = 4.0)]
    loop_seconds: f32,
    #[command(flatten)]
    projection: ProjectionArgs,
    /// Solver iterations per physics step.
    #[arg(long, default_value_t = SimSettings::default().solver_iterations)]
    solver_iterations: usize,
    /// Scale of the joint PD gains.
    #[arg(long, default_value_t = SimSettings::default().gain_scale)]
    gain_scale: f32,
    /// Friction coefficient of the ground and the bodies.
    #[arg(long, default_value_t = SimSettings::default().friction)]
    friction: f32,
    /// Torque budget lever arm (m): torque budget = budget m g arm.
    #[arg(long, default_value_t = ProjectionConfig::default().torque_arm)]
    torque_arm: f32,
    /// Cap of the upward residual force (fraction of the body weight, at most 0.9).
    #[arg(long, default_value_t = ProjectionConfig::default().up_fraction)]
    up_fraction: f32,
    /// Cap of the horizontal residual force (fraction of the body weight).
    #[arg(long, default_value_t = ProjectionConfig::default().horizontal_fraction)]
    horizontal_fraction: f32,
    /// Cap of the residual force while no body touches the ground (fraction of the body weight;
    /// `sim::physics::ProjectionConfig::flight_fraction`).
    #[arg(long, default_value_t = ProjectionConfig::default().flight_fraction)]
    flight_fraction: f32,
    /// The share of the budget the residual may use while the root tracks its target (it grows
    /// to the whole budget as the root strays; 1: the whole budget always).
    #[arg(long, default_value_t = ProjectionConfig::default().residual_floor)]
    residual_floor: f32,
    /// How far ahead of each physics step's time the PD and root targets are, as a fraction of
    /// a frame (1: the next frame's targets for every step of the frame;
    /// `sim::physics::ProjectionConfig::target_lead`).
    #[arg(long, default_value_t = ProjectionConfig::default().target_lead)]
    target_lead: f32,
    /// The stance legs carry none of the root tracker's wrench: the residual carries all of it
    /// (`sim::physics::stance`).
    #[arg(long)]
    no_stance_legs: bool,
    /// Only the feet carry the root's wrench, not a hand, a knee or the back on the ground
    /// (`sim::physics::stance::StanceSettings::other_bodies`).
    #[arg(long)]
    feet_only: bool,
    /// No joint holds the weight of what is off the ground below it: the PD springs alone do
    /// (`sim::physics::stance::StanceSettings::hold_weight`).
    #[arg(long)]
    no_weight_hold: bool,
    /// The most pitch and roll moment the upper body lends the pelvis, in m g m (0: none;
    /// `sim::physics::stance::lend_moment`).
    #[arg(long, default_value_t = sim::physics::stance::StanceSettings::default().trunk_moment)]
    trunk_moment: f32,
    /// Solve with rapier's semi-implicit gyroscopic and Coriolis terms and its energy guard (by
    /// default the plain mass matrix: `SimSettings::implicit_coriolis`).
    #[arg(long)]
    implicit_coriolis: bool,
    /// Only clips whose name contains this.
    #[arg(long)]
    only: Option<String>,
    /// Print JSON rows instead of a markdown table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<()> {
    let assets = Assets::load()?;
    let h = &assets.humanoid;
    let cat = assets.catalogue()?;
    let settings = a.projection.settings()?;
    let mut cfg = settings.config();
    cfg.torque_arm = a.torque_arm;
    cfg.up_fraction = a.up_fraction;
    cfg.horizontal_fraction = a.horizontal_fraction;
    cfg.flight_fraction = a.flight_fraction;
    cfg.sim.solver_iterations = a.solver_iterations;
    cfg.sim.gain_scale = a.gain_scale;
    cfg.sim.friction = a.friction;
    cfg.sim.implicit_coriolis = a.implicit_coriolis;
    cfg.stance.enabled = !a.no_stance_legs;
    cfg.stance.other_bodies = !a.feet_only;
    cfg.stance.hold_weight = !a.no_weight_hold;
    cfg.stance.trunk_moment = a.trunk_moment;
    cfg.residual_floor = a.residual_floor;
    cfg.target_lead = a.target_lead;
    cfg.validate()?;
    let most = sim::formats::deepmimic::MAX_DURATION_S;
    if !(0.0..=most).contains(&f64::from(a.loop_seconds)) {
        anyhow::bail!(
            "--loop-seconds must be 0 (one pass) to {most:.0}, got {}",
            a.loop_seconds
        );
    }
    let policy = settings.policy();
    // The unit of the residual's moment: m g times a metre (N m).
    let weight = sim::physics::projection::weight(h);
    if !a.json {
        println!(
            "| clip | s | penetrate | float | skate | phys-err | -> penetrate | float | skate | phys-err | tracking mm | resets | residual mean / peak mg | residual moment mean / peak m g m | residual share, moment counted / force alone | x real time |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    }
    let (mut err_sum, mut count, mut total_resets) = (0.0, 0, 0);
    let (mut residual_sum, mut residual_peak) = (0.0f32, 0.0f32);
    let (mut moment_sum, mut moment_peak) = (0.0f32, 0.0f32);
    let (mut flight_peak, mut flight_steps) = (0.0f32, 0usize);
    for c in cat
        .clips
        .iter()
        .filter(|c| a.only.as_ref().is_none_or(|o| c.name.contains(o.as_str())))
    {
        let src = read_deepmimic(&cat.source_path(c), h)?;
        let meta = MotionMeta {
            name: Some(c.name.clone()),
            class: Some(c.class.clone()),
            source: None,
            contacts: None,
        };
        let m = if src.looping && a.loop_seconds > 0.0 {
            src.looped(cat.fps, a.loop_seconds, c.carry_yaw, 0.3, meta)
        } else {
            src.to_motion(cat.fps, meta)
        };
        let start = std::time::Instant::now();
        let (p, r) = sim::physics::project(h, &m, &mut policy.clone(), &cfg)?;
        let secs = start.elapsed().as_secs_f64();
        let (b, f) = (physics_metrics(h, &m), physics_metrics(h, &p));
        err_sum += r.mean_tracking_error_mm;
        count += 1;
        total_resets += r.resets;
        residual_sum += r.residual_force_mean;
        residual_peak = residual_peak.max(r.residual_force_max);
        moment_sum += r.residual_torque_mean / weight;
        moment_peak = moment_peak.max(r.residual_torque_max / weight);
        flight_peak = flight_peak.max(r.residual_flight_max);
        flight_steps += r.flight_steps;
        if a.json {
            println!(
                "{}",
                serde_json::json!({"clip": c.name, "seconds": m.duration(), "before": b, "after": f, "tracking_mm": r.mean_tracking_error_mm, "resets": r.resets, "residual_mean_mg": r.residual_force_mean, "residual_max_mg": r.residual_force_max, "residual_torque_mean_nm": r.residual_torque_mean, "residual_torque_max_nm": r.residual_torque_max, "residual_torque_mean_mgm": r.residual_torque_mean / weight, "residual_torque_max_mgm": r.residual_torque_max / weight, "flight_steps": r.flight_steps, "residual_flight_max_mg": r.residual_flight_max, "ground_impulse_ns": r.ground_impulse, "residual_impulse_ns": r.residual_impulse, "residual_torque_impulse_nms": r.residual_torque_impulse, "residual_share": r.residual_share, "residual_force_share": r.residual_force_share, "realtime": m.duration() as f64 / secs})
            );
        } else {
            println!(
                "| {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.0} | {} | {:.2} / {:.2} | {:.3} / {:.2} | {:.1} / {:.1} % | {:.0} |",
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
                r.residual_force_max,
                r.residual_torque_mean / weight,
                r.residual_torque_max / weight,
                100.0 * r.residual_share,
                100.0 * r.residual_force_share,
                m.duration() as f64 / secs
            );
        }
    }
    if !a.json {
        println!(
            "\nmean tracking error {:.1} mm over {} clips, {} resets; residual mean {:.3} mg, peak {:.3} mg; its moment mean {:.3} m g m, peak {:.2} m g m; in flight (no body on the ground, {} physics steps) peak {:.3} mg",
            err_sum / count.max(1) as f32,
            count,
            total_resets,
            residual_sum / count.max(1) as f32,
            residual_peak,
            moment_sum / count.max(1) as f32,
            moment_peak,
            flight_steps,
            flight_peak
        );
    }
    Ok(())
}

//! The segments of a parallel projection joined into one motion and one report.

use super::poses::pose_distance;
use super::report::ProjectionReport;
use crate::humanoid::Humanoid;
use crate::motion::Pose;

/// Joins the segments of a parallel projection (see [`project`]): every output frame from the
/// segment that owns it, crossfaded over the `blend` frames after each cut; the report's per-frame
/// figures are those of the output frames, its means over every physics step of every segment.
pub(super) fn stitch(
    h: &Humanoid,
    frames: &[Pose],
    cuts: &[usize],
    ranges: &[(usize, usize)],
    blend: usize,
    segments: Vec<(Vec<Pose>, ProjectionReport)>,
) -> (Vec<Pose>, ProjectionReport) {
    let n = frames.len();
    let k = segments.len();
    let mut out = Vec::with_capacity(n);
    let mut report = ProjectionReport {
        segments: k,
        ..Default::default()
    };
    let (mut force_sum, mut torque_sum, mut steps) = (0.0f64, 0.0f64, 0usize);
    for (j, (poses, r)) in segments.iter().enumerate() {
        let (start, _) = ranges[j];
        let own_end = cuts[j + 1];
        for t in cuts[j]..own_end {
            let mine = &poses[t - start];
            // A crossfaded frame is new and measured again; the others keep their segment's error.
            let (pose, error) = match j.checked_sub(1) {
                Some(p) if t < cuts[j] + blend => {
                    let (pstart, _) = ranges[p];
                    let w = (t - cuts[j] + 1) as f32 / (blend + 1) as f32;
                    let pose = segments[p].0[t - pstart].lerp(mine, w);
                    let error = pose_distance(h, &pose, &frames[t]) * 1000.0;
                    (pose, error)
                }
                _ => (mine.clone(), r.tracking_error_mm[t - start]),
            };
            report.tracking_error_mm.push(error);
            report.contacts.push(r.contacts[t - start]);
            report.residual_mg.push(r.residual_mg[t - start]);
            report
                .forces
                .push(r.forces.get(t - start).cloned().unwrap_or_default());
            out.push(pose);
        }
        report.reset_frames.extend(
            r.reset_frames
                .iter()
                .copied()
                .filter(|&f| f >= cuts[j] && f < own_end),
        );
        let w = r.physics_steps as f64;
        force_sum += r.residual_force_mean as f64 * w;
        torque_sum += r.residual_torque_mean as f64 * w;
        steps += r.physics_steps;
        report.residual_force_max = report.residual_force_max.max(r.residual_force_max);
        report.residual_up_max = report.residual_up_max.max(r.residual_up_max);
        report.residual_torque_max = report.residual_torque_max.max(r.residual_torque_max);
        report.residual_flight_max = report.residual_flight_max.max(r.residual_flight_max);
        report.flight_steps += r.flight_steps;
        report.ground_impulse += r.ground_impulse;
        report.residual_impulse += r.residual_impulse;
        report.residual_torque_impulse += r.residual_torque_impulse;
    }
    report.set_shares(
        report.residual_impulse as f64,
        report.residual_torque_impulse as f64,
        report.ground_impulse as f64,
    );
    report.physics_steps = steps;
    report.resets = report.reset_frames.len();
    report.mean_tracking_error_mm = report.tracking_error_mm.iter().sum::<f32>() / n.max(1) as f32;
    if steps > 0 {
        report.residual_force_mean = (force_sum / steps as f64) as f32;
        report.residual_torque_mean = (torque_sum / steps as f64) as f32;
    }
    (out, report)
}

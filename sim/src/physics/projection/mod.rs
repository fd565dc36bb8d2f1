//! The physics-based motion projection `P(x)` of PhysDiff (Sec. 3.2): a simulated humanoid tries to
//! imitate a motion, and what it actually does is the projected motion.
//!
//! An imitation [`Policy`] maps the state (simulated pose and root velocity, the next reference pose
//! and its velocity) to an [`Action`]: PD targets for every joint and a target for the root. From
//! the root target the tracker computes the wrench it wants on the pelvis (RFC's wrench,
//! [`SimCharacter::root_wrench_wanted`]); the stance legs carry what the ground can give of it
//! through joint torques ([`stance`]), and the residual force on the root carries the rest, within
//! the budget (PhysDiff and RFC-implicit's residual, the "hand of god"). The projection owns the
//! budget `b` (a fraction of the body weight `m g`), whatever a policy asks for: the residual force
//! at most `b m g` in norm (horizontal at most `b m g`, vertical within `[-b m g, min(b, up_fraction,
//! 0.9) m g]`, defaults: budget 1.0, up_fraction 0.3) and the torque at most `b m g * torque_arm` (1
//! m: its peak at most `b` m g m), all of it scaled by [`ProjectionConfig::residual_scale`] (a fifth of it while the root is on
//! its target, all of it 25 cm or 0.6 rad off), and horizontally at most `min(b, 0.5) m g` while
//! a foot stands on the ground ([`ProjectionConfig::stance_horizontal_fraction`]), and at most
//! [`ProjectionConfig::flight_fraction`] `m g` while no body touches it (the flight budget; what
//! the residual did in flight is reported either way). The residual
//! is an explicit force held over each physics step, so the applied force is the clipped one: the
//! budget is a hard bound by construction. The vertical push never reaches the body's weight, so
//! a floating reference is pulled down by gravity, not held up.
//!
//! The projection starts from the reference's first frame, lowered or lifted so that its lowest
//! point touches the ground, with finite-difference velocities; it steps the simulation
//! `substeps` times per frame, the targets moving from the frame before's to the frame's within
//! it ([`ProjectionConfig::target_lead`]), and records the simulated pose every frame, read back
//! from rapier.
//! When the character falls or is lost, it is reset to the reference pose of that frame (lifted out
//! of the ground, in the air if the reference flies) with half the reference's velocity, and the
//! reset is counted: its root more than
//! 0.5 m away horizontally from the policy's root target (2.0 m while it stands upright, its head
//! at least 0.75 of its standing height above its lowest point: an upright body that lags catches
//! up on its legs), its root orientation more than 1.2 rad off, its head 0.5 m lower above its own
//! lowest point than the reference's above the reference's (the posture, so that a reference that
//! floats or flies does not count as a fall of a body on the ground), or the simulation blown up.
//!
//! What carried the body is reported ([`ProjectionReport`]): the impulse of the ground's contacts
//! and of the residual over the motion, the residual's share of the two (its moment counted,
//! [`wrench_share`]; its force's share alone beside it), its mean and peak force and torque, and
//! per frame the residual (for the viewer's plot).

mod config;
mod poses;
mod report;
mod simulate;
mod stitch;
mod swing;

pub use config::{DEFAULT_TARGET_LEAD, MAX_VERTICAL_FRACTION, ProjectionConfig};
#[cfg(test)]
pub(crate) use poses::grounded;
pub use poses::pose_distance;
pub use report::{FrameForces, ProjectionReport, SHARE_LEVER, share_of, weight, wrench_share};

use super::character::{PoseVelocity, finite_difference_velocity};
use super::policy::Policy;
use crate::error::{Result, SimError};
use crate::humanoid::Humanoid;
use crate::motion::{Motion, MotionMeta, Pose};
use simulate::{Segment, simulate};
use stitch::stitch;

/// Projects `reference` onto what the simulated humanoid can do while `policy` imitates it.
///
/// With `cfg.segments = k > 1` (and a policy that can [`Policy::fork`]) the motion is cut at
/// `k - 1` frames `s_j` that give every segment as many frames to simulate, and the segments
/// are simulated at the same time, one thread each: segment `j` starts `segment_warmup` frames
/// before `s_j` from the grounded reference pose there (as the first segment starts at frame 0)
/// and runs `segment_blend` frames past `s_{j+1}`; frames before `s_j` come from segment
/// `j - 1`, and over `s_j .. s_j + blend` the output
/// crossfades from segment `j - 1` to segment `j` (`Pose::lerp`, weight `(t - s_j + 1) / (blend +
/// 1)`). Each segment is a simulation of its own, so the result is deterministic whatever the
/// threads do; the price is one restart per cut, hidden by the warm-up and the crossfade. Motions
/// too short for the cuts (under `k (warmup + blend + 30)` frames) run in one segment.
///
/// Fails (one line) on a motion that does not fit the humanoid or holds NaN/Inf, or when the
/// simulated pose stops being finite even after a reset.
pub fn project(
    h: &Humanoid,
    reference: &Motion,
    policy: &mut dyn Policy,
    cfg: &ProjectionConfig,
) -> Result<(Motion, ProjectionReport)> {
    reference.validate(h)?;
    cfg.validate()?;
    let frames = &reference.frames;
    let n = frames.len();
    let fps = reference.fps;
    let velocities: Vec<PoseVelocity> = (0..n)
        .map(|t| finite_difference_velocity(frames, t, fps))
        .collect();
    // A generated motion's contact labels, where they cover every frame.
    let contacts = reference
        .meta
        .contacts
        .as_ref()
        .filter(|c| c.points > 0 && c.flags.len() == n * c.points);
    let whole = Segment {
        frames,
        velocities: &velocities,
        offset: 0,
        history: &[],
        contacts,
        fps,
    };
    let (out, report) = match forks(policy, cfg, n) {
        None => simulate(h, &whole, policy, cfg)?,
        Some(forks) => segmented(h, &whole, policy, forks, cfg)?,
    };
    let mut motion = Motion {
        fps,
        looping: false,
        frames: out,
        meta: MotionMeta {
            name: reference
                .meta
                .name
                .as_ref()
                .map(|n| format!("{n}_projected")),
            class: reference.meta.class.clone(),
            source: Some(format!(
                "physdiff projection (budget {} mg)",
                cfg.residual_budget
            )),
            contacts: None,
        },
    };
    motion.make_sign_continuous();
    Ok((motion, report))
}

/// One fork of the policy per extra segment, where the motion is long enough for the cuts (see
/// [`project`]) and the policy can fork; None otherwise.
fn forks(
    policy: &mut dyn Policy,
    cfg: &ProjectionConfig,
    n: usize,
) -> Option<Vec<Box<dyn Policy + Send>>> {
    let k = cfg.segments;
    if k > 1 && n >= k * (cfg.segment_warmup + cfg.segment_blend + 30) {
        (1..k).map(|_| policy.fork()).collect()
    } else {
        None
    }
}

/// The motion simulated in segments, one thread each (see [`project`]), and stitched.
fn segmented(
    h: &Humanoid,
    whole: &Segment,
    policy: &mut dyn Policy,
    mut forks: Vec<Box<dyn Policy + Send>>,
    cfg: &ProjectionConfig,
) -> Result<(Vec<Pose>, ProjectionReport)> {
    let frames = whole.frames;
    let n = frames.len();
    let k = forks.len() + 1;
    let (warmup, blend) = (cfg.segment_warmup, cfg.segment_blend);
    // Cuts that give every segment the same number of frames `(n + (k - 1)(W + B)) / k`:
    // `c_j = W + j (n - W - B) / k`.
    let cuts: Vec<usize> = (0..=k)
        .map(|j| match j {
            0 => 0,
            j if j == k => n,
            j => warmup + j * (n - warmup - blend) / k,
        })
        .collect();
    let ranges: Vec<(usize, usize)> = (0..k)
        .map(|j| {
            let start = if j == 0 { 0 } else { cuts[j] - warmup };
            let end = if j + 1 == k { n } else { cuts[j + 1] + blend };
            (start, end)
        })
        .collect();
    let results: Vec<Result<(Vec<Pose>, ProjectionReport)>> = std::thread::scope(|scope| {
        let handles: Vec<_> = forks
            .iter_mut()
            .zip(&ranges[1..])
            .map(|(fork, &range)| {
                let seg = whole.part(range, frames.get(1..=range.0).unwrap_or(&[]));
                scope.spawn(move || simulate(h, &seg, fork.as_mut(), cfg))
            })
            .collect();
        let mut results = vec![simulate(h, &whole.part(ranges[0], &[]), policy, cfg)];
        for handle in handles {
            results.push(handle.join().unwrap_or_else(|_| {
                Err(SimError::Invalid(
                    "projection: a segment's thread panicked".into(),
                ))
            }));
        }
        results
    });
    let segments = results.into_iter().collect::<Result<Vec<_>>>()?;
    Ok(stitch(h, frames, &cuts, &ranges, blend, segments))
}

//! What a view shows of a motion at one frame: the character (over the renderer's sky and
//! ground), and its artifacts made
//! visible (parts below the ground are tinted red by the shader; the gap under a floating body is a
//! blue bar; feet in contact get a green mark, feet sliding while in contact an orange one).

use glam::Vec3;
use sim::Humanoid;
use sim::fk::{body_lowest_points, forward_kinematics};
use sim::motion::Motion;
use sim::physics::metrics::GROUND_TOLERANCE;

use super::{DrawList, Meshes};

/// The draw list of `motion` at `frame`; `ghost` is drawn translucent inside it.
pub fn scene(
    h: &Humanoid,
    meshes: Meshes,
    motion: &Motion,
    frame: usize,
    ghost: Option<&Motion>,
    show_contacts: bool,
) -> DrawList {
    let mut list = DrawList::default();
    let Some(pose) = motion
        .frames
        .get(frame.min(motion.frames.len().saturating_sub(1)))
    else {
        return list;
    };
    list.character(h, pose, 1.0, None);
    if let Some(g) = ghost
        && let Some(p) = g.frames.get(frame.min(g.frames.len().saturating_sub(1)))
    {
        list.character(h, p, 0.3, Some([0.55, 0.6, 0.7]));
    }
    let wfb = forward_kinematics(h, pose);
    let lows = body_lowest_points(h, &wfb);
    if let Some(low) = lows
        .iter()
        .flatten()
        .min_by(|a, b| a.y.total_cmp(&b.y))
        .copied()
        && low.y > GROUND_TOLERANCE
    {
        list.bar(
            meshes.unit_box,
            low,
            Vec3::new(low.x, 0.0, low.z),
            [0.2, 0.45, 0.95],
        );
    }
    if show_contacts {
        let prev = frame
            .checked_sub(1)
            .and_then(|f| motion.frames.get(f))
            .map(|p| forward_kinematics(h, p));
        for (i, j) in h.joints().iter().enumerate() {
            if !j.name.ends_with("ankle") {
                continue;
            }
            let Some(p) = lows[i] else { continue };
            if p.y >= GROUND_TOLERANCE {
                continue;
            }
            // Sliding: the foot's material point under it moved horizontally by > 2 mm since the
            // last frame while both frames were in contact (as the skate metric counts it).
            let slid = prev.as_ref().is_some_and(|pw| {
                body_lowest_points(h, pw)[i].is_some_and(|a| {
                    a.y < GROUND_TOLERANCE && {
                        let m = pw[i].inverse().transform_point(a);
                        let now = wfb[i].transform_point(m);
                        Vec3::new(now.x - a.x, 0.0, now.z - a.z).length() > 0.002
                    }
                })
            });
            let rgb = if slid {
                [1.0, 0.55, 0.0]
            } else {
                [0.1, 0.7, 0.25]
            };
            list.marker(meshes.unit_box, p, if slid { 0.07 } else { 0.05 }, rgb);
        }
    }
    list
}

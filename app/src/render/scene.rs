//! What a view shows of a motion at one frame: the character (over the renderer's sky and
//! ground), and its artifacts made
//! visible (parts below the ground are tinted red by the shader; the gap under a floating body is a
//! blue bar; in the physics views feet in contact get a green mark, feet sliding while in contact
//! an orange one; in the others the heels and toes that a generated motion's contact labels say
//! stand get a cyan mark), and,
//! for a projection, the forces that carried the body as arrows ([`ForceArrows`]): the residual
//! force on the pelvis in magenta, the ground's force on each body from its centre of pressure in
//! yellow, both at [`ARROW_M_PER_MG`].

use glam::Vec3;
use sim::Humanoid;
use sim::fk::{body_lowest_points, forward_kinematics};
use sim::motion::Motion;
use sim::physics::FrameForces;
use sim::physics::metrics::GROUND_TOLERANCE;

use super::{DrawList, Meshes};

/// Arrow length per body weight: a force of `m g` is drawn 0.8 m long.
pub const ARROW_M_PER_MG: f32 = 0.8;

/// The residual's colour (magenta: the help no leg gives).
pub const RESIDUAL_RGB: [f32; 3] = [0.85, 0.1, 0.75];
/// The ground forces' colour (yellow).
pub const GROUND_RGB: [f32; 3] = [0.95, 0.75, 0.05];
/// The colour of a sole point that the motion's contact labels say stands (cyan).
pub const LABEL_RGB: [f32; 3] = [0.0, 0.8, 0.9];

/// The forces of one frame of a projection to draw, and the body weight `m g` (N) that scales
/// them.
#[derive(Debug, Clone, Copy)]
pub struct ForceArrows<'a> {
    /// The frame's forces.
    pub forces: &'a FrameForces,
    /// The body weight (N).
    pub mg: f32,
}

impl ForceArrows<'_> {
    /// Draws the arrows: `F_r` from the pelvis's centre of mass, each ground force from its
    /// centre of pressure, length `|F| / (m g) * ARROW_M_PER_MG`.
    pub fn draw(&self, list: &mut DrawList, mesh: usize) {
        let k = ARROW_M_PER_MG / self.mg.max(1e-3);
        list.arrow(
            mesh,
            self.forces.residual_at,
            self.forces.residual * k,
            RESIDUAL_RGB,
        );
        for g in &self.forces.ground {
            list.arrow(mesh, g.cop, g.force * k, GROUND_RGB);
        }
    }
}

/// One line about a frame's forces, in body weights: `|F_r| / (m g)` of the residual and
/// `|sum F_ground| / (m g)` of the ground, e.g. "residual 0.03 mg  ground 0.98 mg".
pub fn forces_line(f: &FrameForces, mg: f32) -> String {
    format!(
        "residual {:.2} mg   ground {:.2} mg",
        f.residual.length() / mg,
        f.ground_force().length() / mg
    )
}

/// The draw list of `motion` at `frame`; `ghost` is drawn translucent inside it, `forces` (the
/// projection's at this frame) as arrows.
pub fn scene(
    h: &Humanoid,
    meshes: Meshes,
    motion: &Motion,
    frame: usize,
    ghost: Option<&Motion>,
    show_contacts: bool,
    forces: Option<ForceArrows<'_>>,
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
    if !show_contacts {
        // The views without the physics' marks (the kinematic x~, x_t) show what the model says.
        labelled_contacts(h, meshes, motion, frame, pose, &mut list);
    }
    if let Some(f) = forces {
        f.draw(&mut list, meshes.unit_box);
    }
    list
}

/// A cyan mark on every heel and toe that the motion's contact labels say stands at `frame`
/// (a generated motion's, [`sim::contact::FootContacts`]; nothing for a motion without).
fn labelled_contacts(
    h: &Humanoid,
    meshes: Meshes,
    motion: &Motion,
    frame: usize,
    pose: &sim::Pose,
    list: &mut DrawList,
) {
    let Some(labels) = &motion.meta.contacts else {
        return;
    };
    let points = sim::contact::sole_points(h);
    let at = sim::contact::sole_positions(h, &points, pose);
    for (p, &stands) in at.iter().zip(labels.frame(frame)) {
        if stands {
            list.marker(meshes.unit_box, *p, 0.05, LABEL_RGB);
        }
    }
}

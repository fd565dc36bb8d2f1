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

use super::framing::pose_at;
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

/// One line about a frame's forces, in body weights: `|F_r| / (m g)` of the residual, its
/// moment `|T_r| / (m g 1 m)` and `|sum F_ground| / (m g)` of the ground, e.g. "residual 0.03 mg
/// 0.10 m g m   ground 0.98 mg".
pub fn forces_line(f: &FrameForces, mg: f32) -> String {
    format!(
        "residual {:.2} mg {:.2} m g m   ground {:.2} mg",
        f.residual.length() / mg,
        f.residual_torque.length() / mg,
        f.ground_force().length() / mg
    )
}

/// How the character is drawn.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "lowercase")]
pub enum BodyStyle {
    /// The skinned mannequin ([`sim::mannequin`]).
    #[default]
    Mannequin,
    /// The simulated bodies: the collision shapes.
    Bodies,
    /// The shapes, with the mannequin translucent over them.
    Both,
}

impl BodyStyle {
    /// Every style, in the order of the viewer's choice.
    pub const ALL: [BodyStyle; 3] = [BodyStyle::Mannequin, BodyStyle::Bodies, BodyStyle::Both];

    /// The name a person reads.
    pub fn label(self) -> &'static str {
        match self {
            BodyStyle::Mannequin => "mannequin",
            BodyStyle::Bodies => "simulated bodies",
            BodyStyle::Both => "both",
        }
    }
}

/// How the kinematic views (x_t, x~) and the physics views (x^) draw the body: by default the
/// mannequin in the first and both in the second, so that a picture still shows what is
/// simulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct ViewBodies {
    /// The kinematic views'.
    pub kinematic: BodyStyle,
    /// The physics views'.
    pub physics: BodyStyle,
}

impl Default for ViewBodies {
    fn default() -> Self {
        Self {
            kinematic: BodyStyle::Mannequin,
            physics: BodyStyle::Both,
        }
    }
}

impl ViewBodies {
    /// One style for every view, or the defaults.
    pub fn all_or_default(style: Option<BodyStyle>) -> Self {
        style.map_or_else(Self::default, |s| Self {
            kinematic: s,
            physics: s,
        })
    }

    /// The style of a physics view (`physics`) or a kinematic one.
    pub fn of(&self, physics: bool) -> BodyStyle {
        if physics {
            self.physics
        } else {
            self.kinematic
        }
    }
}

/// The mannequin's alpha over the shapes in [`BodyStyle::Both`].
pub const BOTH_ALPHA: f32 = 0.4;
/// A ghost's alpha and tint.
const GHOST_ALPHA: f32 = 0.3;
const GHOST_RGB: [f32; 3] = [0.55, 0.6, 0.7];

/// What a view draws besides the motion's own pose.
#[derive(Debug, Clone, Copy, Default)]
pub struct Look<'a> {
    /// Drawn translucent inside the body (the kinematic reference in a physics view).
    pub ghost: Option<&'a Motion>,
    /// The physics marks (contacts, sliding feet) instead of the model's contact labels.
    pub contacts: bool,
    /// The projection's forces at this frame, as arrows.
    pub forces: Option<ForceArrows<'a>>,
    /// How the body is drawn.
    pub body: BodyStyle,
}

/// The character in `pose`, as `body` says; `ghost` draws it translucent and tinted.
fn character(list: &mut DrawList, h: &Humanoid, pose: &sim::Pose, body: BodyStyle, ghost: bool) {
    let [r, g, b, _] = sim::formats::MANNEQUIN_RGBA;
    match (body, ghost) {
        (BodyStyle::Mannequin, false) => list.mannequin(h, pose, [r, g, b, 1.0]),
        // A ghost is the translucent shapes in every style: inside an opaque body it shows only
        // where it parts from it, and it costs a CPU renderer a third of a mannequin.
        (_, true) => list.character(h, pose, GHOST_ALPHA, Some(GHOST_RGB)),
        (BodyStyle::Bodies, false) => list.character(h, pose, 1.0, None),
        (BodyStyle::Both, false) => {
            list.character(h, pose, 1.0, None);
            list.mannequin(h, pose, [r, g, b, BOTH_ALPHA]);
        }
    }
}

/// The draw list of `motion` at `frame`, with what `look` adds.
pub fn scene(
    h: &Humanoid,
    meshes: Meshes,
    motion: &Motion,
    frame: usize,
    look: &Look<'_>,
) -> DrawList {
    let mut list = DrawList::default();
    let Some(pose) = pose_at(motion, frame) else {
        return list;
    };
    character(&mut list, h, pose, look.body, false);
    if let Some(g) = look.ghost
        && let Some(p) = pose_at(g, frame)
    {
        character(&mut list, h, p, look.body, true);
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
    if look.contacts {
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
    if !look.contacts {
        // The views without the physics' marks (the kinematic x~, x_t) show what the model says.
        labelled_contacts(h, meshes, motion, frame, pose, &mut list);
    }
    if let Some(f) = look.forces {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_body_style_draws_what_it_names() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let h = sim::formats::asset::load_humanoid(&root.join("assets/humanoid.glb"))
            .unwrap_or_else(|e| panic!("{e}"));
        let walk = sim::formats::read_motion(&root.join("assets/clips/walk.json"), &h)
            .unwrap_or_else(|e| panic!("{e}"))
            .motion;
        let meshes = Meshes::of(&h);
        let drawn = |body: BodyStyle, ghost: bool| {
            let look = Look {
                body,
                ghost: ghost.then_some(&walk),
                ..Default::default()
            };
            let list = scene(&h, meshes, &walk, 5, &look);
            (list.mannequins(), list.shapes())
        };
        let (none, marks) = drawn(BodyStyle::Mannequin, false);
        assert_eq!(none, 1);
        let shapes = meshes.unit_box;
        assert_eq!(drawn(BodyStyle::Bodies, false), (0, marks + shapes));
        assert_eq!(drawn(BodyStyle::Both, false), (1, marks + shapes));
        // The ghost is the translucent shapes in every style.
        assert_eq!(drawn(BodyStyle::Mannequin, true), (1, marks + shapes));
        assert_eq!(drawn(BodyStyle::Both, true), (1, marks + 2 * shapes));
        assert_eq!(ViewBodies::default().of(false), BodyStyle::Mannequin);
        assert_eq!(ViewBodies::default().of(true), BodyStyle::Both);
        let all = ViewBodies::all_or_default(Some(BodyStyle::Bodies));
        assert_eq!(
            (all.of(false), all.of(true)),
            (BodyStyle::Bodies, BodyStyle::Bodies)
        );
    }
}

//! The physics metrics of PhysDiff (Sec. 4), computed from forward kinematics alone.
//!
//! Per frame `t` (motions are brought to 30 fps first), `y_t` is the height of the lowest point of
//! all collision shapes (exact for spheres, capsules and boxes, [`crate::fk::lowest_point`]):
//! - `penetrate_mm = mean_t(-y_t if y_t < -5 mm else 0)`: ground penetration depth;
//! - `float_mm = mean_t(y_t if y_t > +5 mm else 0)`: floating height;
//! - `skate_mm = mean over frame pairs (t-1, t) of the mean, over the feet that are within 5 mm of
//!   the ground (lowest point below +5 mm) in both frames, of the horizontal displacement of that
//!   foot's lowest point` (0 for pairs without such a foot): foot sliding, in mm per frame at 30 fps.
//!   The displacement follows the material point: the foot's lowest point at `t-1` is carried in the
//!   foot's own frame to `t`, so a rigid foot that rolls from heel to toe without slipping does not
//!   count as sliding (the lowest point of a box jumps between its corners when it tilts by a
//!   fraction of a degree);
//! - `phys_err_mm = penetrate_mm + float_mm + skate_mm`.
//!
//! Frames without an artifact count as 0 in every mean. All in millimetres. The feet are the bodies
//! of the joints whose names end in `ankle`.

use serde::{Deserialize, Serialize};

use crate::fk::{body_lowest_points, forward_kinematics};
use crate::humanoid::Humanoid;
use crate::motion::Motion;

/// Tolerance band around the ground (m): 5 mm.
pub const GROUND_TOLERANCE: f32 = 0.005;
/// Frame rate the metrics are defined at.
pub(crate) const METRICS_FPS: f32 = 30.0;

/// PhysDiff's physics metrics of one motion (mm; see the module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PhysicsMetrics {
    /// Mean ground penetration (mm).
    pub penetrate_mm: f32,
    /// Mean floating height (mm).
    pub float_mm: f32,
    /// Mean foot sliding while in contact (mm per frame at 30 fps).
    pub skate_mm: f32,
    /// The sum of the three.
    pub phys_err_mm: f32,
}

/// Per-frame lowest-point heights (m) of a motion, as the metrics see them.
pub fn lowest_heights(h: &Humanoid, m: &Motion) -> Vec<f32> {
    m.frames
        .iter()
        .map(|f| {
            body_lowest_points(h, &forward_kinematics(h, f))
                .into_iter()
                .flatten()
                .map(|p| p.y)
                .fold(f32::INFINITY, f32::min)
        })
        .collect()
}

/// `m` at [`METRICS_FPS`]: itself, or resampled if it is at another rate.
pub(crate) fn at_metrics_fps(m: &Motion) -> std::borrow::Cow<'_, Motion> {
    if (m.fps - METRICS_FPS).abs() > 1e-3 {
        std::borrow::Cow::Owned(m.resampled(METRICS_FPS))
    } else {
        std::borrow::Cow::Borrowed(m)
    }
}

/// The metrics of a motion (resampled to 30 fps if it is at another rate).
pub fn physics_metrics(h: &Humanoid, m: &Motion) -> PhysicsMetrics {
    let m = &at_metrics_fps(m);
    let feet: Vec<usize> = h
        .joints()
        .iter()
        .enumerate()
        .filter(|(_, j)| j.name.ends_with("ankle"))
        .map(|(i, _)| i)
        .collect();
    let n = m.frames.len().max(1) as f64;
    let (mut pen, mut flo, mut skate) = (0.0f64, 0.0f64, 0.0f64);
    let mut prev: Option<(Vec<Option<glam::Vec3>>, Vec<crate::humanoid::Iso3>)> = None;
    for f in &m.frames {
        let world_from_body = forward_kinematics(h, f);
        let lows = body_lowest_points(h, &world_from_body);
        let y = lows
            .iter()
            .flatten()
            .map(|p| p.y)
            .fold(f32::INFINITY, f32::min);
        if y < -GROUND_TOLERANCE {
            pen += -y as f64;
        } else if y > GROUND_TOLERANCE {
            flo += y as f64;
        }
        let foot_points: Vec<Option<glam::Vec3>> = feet.iter().map(|&i| lows[i]).collect();
        if let Some((prev_points, prev_wfb)) = &prev {
            let mut sum = 0.0f64;
            let mut count = 0;
            for (k, (a, b)) in prev_points.iter().zip(&foot_points).enumerate() {
                if let (Some(a), Some(b)) = (a, b)
                    && a.y < GROUND_TOLERANCE
                    && b.y < GROUND_TOLERANCE
                {
                    let foot = feet[k];
                    let material = prev_wfb[foot].inverse().transform_point(*a);
                    let now = world_from_body[foot].transform_point(material);
                    sum += ((now.x - a.x).powi(2) + (now.z - a.z).powi(2)).sqrt() as f64;
                    count += 1;
                }
            }
            if count > 0 {
                skate += sum / count as f64;
            }
        }
        prev = Some((foot_points, world_from_body));
    }
    let pairs = (m.frames.len().saturating_sub(1)).max(1) as f64;
    let penetrate_mm = (pen / n * 1000.0) as f32;
    let float_mm = (flo / n * 1000.0) as f32;
    let skate_mm = (skate / pairs * 1000.0) as f32;
    PhysicsMetrics {
        penetrate_mm,
        float_mm,
        skate_mm,
        phys_err_mm: penetrate_mm + float_mm + skate_mm,
    }
}

#[cfg(test)]
mod tests {
    use glam::{Quat, Vec3};

    use super::*;
    use crate::humanoid::{Body, Geometry, Iso3, Joint, JointKind, Shape};
    use crate::motion::{MotionMeta, Pose};

    /// A ball (the root, radius 0.1) with a box foot welded under it.
    fn ball_with_foot() -> Humanoid {
        let shape = |geometry| {
            vec![Shape {
                geometry,
                body_from_shape: Iso3::IDENTITY,
            }]
        };
        Humanoid::new(vec![
            Joint {
                name: "root".into(),
                parent: None,
                offset: Vec3::ZERO,
                kind: JointKind::Free,
                body: Body {
                    mass: 1.0,
                    com: Vec3::ZERO,
                    shapes: shape(Geometry::Sphere { radius: 0.1 }),
                },
            },
            Joint {
                name: "left_ankle".into(),
                parent: Some(0),
                offset: Vec3::new(0.0, -0.2, 0.0),
                kind: JointKind::Fixed,
                body: Body {
                    mass: 1.0,
                    com: Vec3::ZERO,
                    shapes: shape(Geometry::Cuboid {
                        half_extents: Vec3::new(0.1, 0.02, 0.05),
                    }),
                },
            },
        ])
        .expect("valid humanoid")
    }

    fn motion(root: impl Fn(usize) -> Vec3, n: usize) -> Motion {
        let frames = (0..n)
            .map(|t| Pose {
                root_pos: root(t),
                root_rot: Quat::IDENTITY,
                joints: vec![],
            })
            .collect();
        Motion {
            fps: 30.0,
            looping: false,
            frames,
            meta: MotionMeta::default(),
        }
    }

    #[test]
    fn float_penetrate_and_skate_follow_their_definitions() {
        let h = ball_with_foot();
        // The sole is 0.22 m below the root.
        let standing = physics_metrics(&h, &motion(|_| Vec3::new(0.0, 0.22, 0.0), 10));
        assert!(standing.phys_err_mm.abs() < 1e-3, "{standing:?}");
        let floating = physics_metrics(&h, &motion(|_| Vec3::new(0.0, 0.32, 0.0), 10));
        assert!((floating.float_mm - 100.0).abs() < 1e-2 && floating.penetrate_mm == 0.0);
        let sunk = physics_metrics(&h, &motion(|_| Vec3::new(0.0, 0.19, 0.0), 10));
        assert!((sunk.penetrate_mm - 30.0).abs() < 1e-2 && sunk.float_mm == 0.0);
        // Within the 5 mm band: neither.
        let band = physics_metrics(&h, &motion(|_| Vec3::new(0.0, 0.224, 0.0), 10));
        assert_eq!((band.penetrate_mm, band.float_mm), (0.0, 0.0));
        // Sliding 1 cm a frame on the ground: skate 10 mm; the same slide 2 cm up: no contact.
        let sliding = physics_metrics(&h, &motion(|t| Vec3::new(0.01 * t as f32, 0.22, 0.0), 10));
        assert!((sliding.skate_mm - 10.0).abs() < 1e-2, "{sliding:?}");
        let flying = physics_metrics(&h, &motion(|t| Vec3::new(0.01 * t as f32, 0.24, 0.0), 10));
        assert_eq!(flying.skate_mm, 0.0);
        assert!((flying.phys_err_mm - flying.float_mm).abs() < 1e-6);
    }
}

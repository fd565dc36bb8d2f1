//! Glide: how far the standing foot slides while the body walks, the artefact of a generator whose
//! root moves faster than its legs step.
//!
//! Over the frame pairs `(t, t+1)` (at 30 fps) in which the root moves faster than
//! [`GLIDE_ROOT_SPEED`] horizontally, the slower of the ankles' horizontal displacements:
//!
//! `glide_mm = mean_{t: |dp_root,xz| fps > 0.3 m/s} min_i |dp_ankle_i,xz|` (mm per frame).
//!
//! In a walk one foot stands at every moment, so the slower ankle barely moves (real walks: 2-4
//! mm per frame); a gliding motion's feet both slide with the root. Unlike skate it needs no foot
//! near the ground, so it also sees feet that slide a little above it.

use serde::{Deserialize, Serialize};

use crate::fk::joint_positions;
use crate::humanoid::Humanoid;
use crate::legs::legs;
use crate::motion::Motion;

use super::metrics::{METRICS_FPS, at_metrics_fps};

/// The root speed above which a frame pair counts (m/s).
pub(crate) const GLIDE_ROOT_SPEED: f32 = 0.3;

/// The glide of a motion (see the module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Glide {
    /// Mean slower-ankle displacement over the moving pairs (mm per frame at 30 fps); `None`
    /// when the root never moves that fast or the humanoid has no legs.
    pub glide_mm: Option<f32>,
    /// The frame pairs that counted.
    pub moving_pairs: usize,
}

/// The glide of `m` (resampled to 30 fps if it is at another rate).
pub fn glide(h: &Humanoid, m: &Motion) -> Glide {
    let m = &at_metrics_fps(m);
    let ankles: Vec<usize> = legs(h).iter().map(|l| l.ankle).collect();
    if ankles.is_empty() {
        return Glide::default();
    }
    let positions: Vec<Vec<glam::Vec3>> = m.frames.iter().map(|f| joint_positions(h, f)).collect();
    let planar = |a: glam::Vec3, b: glam::Vec3| ((b.x - a.x).powi(2) + (b.z - a.z).powi(2)).sqrt();
    let (mut sum, mut pairs) = (0.0f64, 0usize);
    for w in positions.windows(2) {
        if planar(w[0][0], w[1][0]) * METRICS_FPS <= GLIDE_ROOT_SPEED {
            continue;
        }
        let slower = ankles
            .iter()
            .map(|&a| planar(w[0][a], w[1][a]))
            .fold(f32::INFINITY, f32::min);
        sum += f64::from(slower);
        pairs += 1;
    }
    Glide {
        glide_mm: (pairs > 0).then(|| (sum / pairs as f64 * 1000.0) as f32),
        moving_pairs: pairs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::read_motion;

    fn humanoid() -> Humanoid {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        crate::formats::asset::load_humanoid(&root.join("assets/humanoid.glb"))
            .unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn a_real_walk_barely_glides_and_a_sliding_one_does() {
        let h = humanoid();
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let walk = read_motion(&root.join("assets/clips/walk.json"), &h)
            .unwrap_or_else(|e| panic!("{e}"))
            .motion;
        let real = glide(&h, &walk).glide_mm.unwrap_or(f32::NAN);
        assert!(real < 5.0, "DeepMimic's walk glides {real} mm per frame");
        // The same walk with the root pushed forward 1 m/s more: both feet slide with it.
        let mut pushed = walk.clone();
        for (t, f) in pushed.frames.iter_mut().enumerate() {
            f.root_pos.x += t as f32 / walk.fps;
        }
        let slid = glide(&h, &pushed).glide_mm.unwrap_or(f32::NAN);
        assert!(slid > real + 25.0, "pushed walk {slid}, real {real}");
        // Standing still: nothing counts.
        let mut still = walk.clone();
        still
            .frames
            .iter_mut()
            .for_each(|f| *f = walk.frames[0].clone());
        assert_eq!(glide(&h, &still).glide_mm, None);
    }
}

//! Where the source's feet stand: the frames in which each foot is most planted, and the toe's
//! elevation there (the source's flat foot).

use super::RETARGET_FPS;
use super::geometry::median;
use super::source_points::{ANKLE, Points, SIDE, SLOTS, TOE};

/// Per foot, the 20 % of frames (at least one) in which it is most planted: the smallest sum over
/// its toe and ankle of their heights above their minima over the motion plus 0.05 s times their
/// speed (m).
pub(super) fn most_planted(pos: &[Points], has: &[bool; SLOTS]) -> [Vec<usize>; 2] {
    let n = pos.len();
    [0, 1].map(|side| {
        let b = SIDE[side];
        let pts: Vec<usize> = if has[b + TOE] {
            vec![b + ANKLE, b + TOE]
        } else {
            vec![b + ANKLE]
        };
        let lows: Vec<f64> = pts
            .iter()
            .map(|&k| pos.iter().map(|p| p[k].y).fold(f64::INFINITY, f64::min))
            .collect();
        let score = |f: usize| -> f64 {
            let g = if f == 0 { 1.min(n - 1) } else { f - 1 };
            pts.iter()
                .zip(&lows)
                .map(|(&k, low)| {
                    (pos[f][k].y - low) + 0.05 * (pos[f][k] - pos[g][k]).length() * RETARGET_FPS
                })
                .sum()
        };
        let mut order: Vec<(f64, usize)> = (0..n).map(|f| (score(f), f)).collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        order.truncate((n / 5).max(1));
        order.into_iter().map(|x| x.1).collect()
    })
}

/// Per foot, the toe's median elevation (radians) over its most planted frames; None without a
/// toe.
pub(super) fn toe_pitch(
    pos: &[Points],
    has: &[bool; SLOTS],
    most_planted: &[Vec<usize>; 2],
) -> [Option<f64>; 2] {
    [0, 1].map(|side| {
        let b = SIDE[side];
        if !has[b + TOE] {
            return None;
        }
        let e: Vec<f64> = most_planted[side]
            .iter()
            .filter_map(|&f| (pos[f][b + TOE] - pos[f][b + ANKLE]).try_normalize())
            .map(|d| d.y.clamp(-1.0, 1.0).asin())
            .collect();
        (!e.is_empty()).then(|| median(e))
    })
}

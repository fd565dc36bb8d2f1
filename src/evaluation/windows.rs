//! Windows of the data set: the held-out takes' regions, each content's windows, a window as a
//! sample.

use sampler::Sample;
use sim::codec::Features;
use sim::dataset::Dataset;

use crate::model::Split;
use crate::pipeline::FeatureSpace;

/// A window of the data set: sequence, first frame, frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// Sequence index.
    pub sequence: usize,
    /// First frame.
    pub start: usize,
    /// Frames.
    pub len: usize,
}

/// A stretch of one sequence: sequence index, `[start, end)` frames.
pub type Region = (usize, usize, usize);

/// The contents that are split by take: those the split names (the evaluator's training data
/// had held-out takes of them), else those with at least one held-out take in `data`.
fn take_split_contents(data: &Dataset, split: &Split) -> Vec<bool> {
    if let Some(names) = &split.by_take {
        return data.classes.iter().map(|c| names.contains(c)).collect();
    }
    let mut out = vec![false; data.classes.len() + 1];
    for s in data.sequences.iter().filter(|s| s.held_out) {
        if let Some(x) = out.get_mut(s.class_id) {
            *x = true;
        }
    }
    out
}

/// The training (`heldout = false`) or held-out (`true`) regions of every sequence (the rule of
/// `training/physdiff_data.py`'s `regions`): a content with held-out takes is split by take (a
/// take is all on its side); a content without (DeepMimic's single takes) is split in time,
/// [`Split::heldout_range`] held out. Regions under 10 frames are left out.
pub fn regions(data: &Dataset, split: &Split, heldout: bool) -> Vec<Region> {
    let by_take = take_split_contents(data, split);
    let mut out = Vec::new();
    for (i, s) in data.sequences.iter().enumerate() {
        let n = s.frames;
        if by_take.get(s.class_id).copied().unwrap_or(false) {
            if s.held_out == heldout {
                out.push((i, 0, n));
            }
        } else {
            let (a, b) = split.heldout_range(n);
            if heldout {
                out.push((i, a, b));
            } else {
                out.extend([(i, 0, a), (i, b, n)]);
            }
        }
    }
    out.retain(|r| r.2 - r.1 >= 10);
    out
}

/// The held-out windows: crops of `min(window, region)` frames of every held-out region, every
/// `stride` frames in a sequence split in time, every `take_stride` in a held-out take (the same
/// recipe as the training script).
pub fn heldout_windows(data: &Dataset, split: &Split) -> Vec<Window> {
    let by_take = take_split_contents(data, split);
    let mut out = Vec::new();
    for (i, a, b) in regions(data, split, true) {
        let len = split.window.min(b - a);
        let whole = by_take
            .get(data.sequences[i].class_id)
            .copied()
            .unwrap_or(false);
        let stride = if whole {
            split.take_stride
        } else {
            split.stride
        };
        let mut start = a;
        while len > 0 && start + len <= b {
            out.push(Window {
                sequence: i,
                start,
                len,
            });
            start += stride.max(1);
        }
    }
    out
}

/// `per_class` windows of `min(frames, region)` frames per class, evenly spaced over all of the
/// class's `regions` (window k at `k / per_class` of the way).
pub fn class_windows(
    data: &Dataset,
    regions: &[Region],
    frames: usize,
    per_class: usize,
) -> Vec<Window> {
    let mut out = Vec::new();
    for c in 0..data.classes.len() {
        let mine: Vec<&Region> = regions
            .iter()
            .filter(|r| data.sequences[r.0].class_id == c)
            .collect();
        let spans: Vec<(usize, usize)> = mine
            .iter()
            .map(|&&(_, a, b)| {
                let len = frames.min(b - a);
                (len, b - a - len + 1)
            })
            .collect();
        let total: usize = spans.iter().map(|s| s.1).sum();
        if total == 0 {
            continue;
        }
        for k in 0..per_class {
            let mut pos = ((k as f64 / per_class as f64) * total as f64) as usize;
            for (j, &(len, starts)) in spans.iter().enumerate() {
                if pos < starts {
                    out.push(Window {
                        sequence: mine[j].0,
                        start: mine[j].1 + pos,
                        len,
                    });
                    break;
                }
                pos -= starts;
            }
        }
    }
    out
}

/// The styles each content has among the training takes of `data` (sorted; empty for a content
/// recorded without styles): what the evaluation asks the model for, seed by seed.
pub fn content_styles(data: &Dataset) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new(); data.classes.len()];
    for s in data.sequences.iter().filter(|s| !s.held_out) {
        if s.style_id < data.styles.len()
            && let Some(v) = out.get_mut(s.class_id)
            && !v.contains(&s.style_id)
        {
            v.push(s.style_id);
        }
    }
    for v in &mut out {
        v.sort_unstable();
    }
    out
}

/// The normalised features of a window.
pub fn window_sample(data: &Dataset, space: &FeatureSpace, w: &Window) -> Sample {
    let offset: usize = data.sequences[..w.sequence].iter().map(|s| s.frames).sum();
    let rows = &data.features[(offset + w.start) * data.dim..(offset + w.start + w.len) * data.dim];
    space.sample(&Features {
        dim: data.dim,
        fps: data.fps,
        data: rows.to_vec(),
    })
}

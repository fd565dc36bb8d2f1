//! Where a projection moves the evaluator (`eval --attribute`): the result judged again with one
//! group of its features restored from the motion the last projection was given.
//!
//! With `x^` the result and `x~` what its last projection was given (the last step's denoised
//! motion, or the sampler's result before its post-processing projections), group `G`'s
//! restored result is `r_G = x^` with `r_G[t, k] = x~[t, k]` for every frame `t` and feature
//! `k in G`. The report's attribution table gives `FID(r_G)` beside `FID(x^)`: the FID that group
//! alone costs (a difference of FIDs does not add up over groups, since FID is not linear).

use serde::{Deserialize, Serialize};

use sampler::evaluator::OnnxEvaluator;
use sampler::{History, Sample};
use sim::Humanoid;
use sim::codec::feature_names;

use super::methods::Method;
use super::{EvalError, Outcome};
use crate::stats::fid;

/// Features of the codec that describe one part of the motion.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FeatureGroup {
    /// The part: `root height`, `root velocity`, `root tilt`, a joint's name without its side
    /// (`hip` for `left_hip` and `right_hip`), or `contact labels`.
    pub name: String,
    /// Its feature indices, ascending.
    pub features: Vec<usize>,
}

/// The embedding of a result with one group restored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Restored {
    /// The group's name ([`FeatureGroup::name`]).
    pub group: String,
    /// The evaluator's embedding of the result with that group restored.
    pub embed: Vec<f32>,
}

/// One method's attribution: its FID, and its FID with each group restored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AttributionRow {
    /// Method name.
    pub method: String,
    /// FID of its results.
    pub fid: f64,
    /// Per group (in [`feature_groups`] order): its name and the FID with it restored.
    pub restored: Vec<(String, f64)>,
}

/// The attribution of every method in `methods` whose outcomes all hold restored embeddings
/// (the projected methods of an `--attribute` run), against the `reference` embeddings.
pub fn attribution_rows(
    methods: &[Method],
    outcomes: &[Outcome],
    reference: &[Vec<f32>],
) -> Vec<AttributionRow> {
    methods
        .iter()
        .filter_map(|m| {
            let mine: Vec<&Outcome> = outcomes.iter().filter(|o| o.method == m.name).collect();
            let first = mine.first()?;
            let groups: Vec<&str> = first.restored.iter().map(|r| r.group.as_str()).collect();
            let complete = |o: &&Outcome| {
                o.restored.len() == groups.len()
                    && o.restored.iter().zip(&groups).all(|(r, g)| r.group == *g)
            };
            if groups.is_empty() || !mine.iter().all(complete) {
                return None;
            }
            let embeds: Vec<Vec<f32>> = mine.iter().map(|o| o.embed.clone()).collect();
            let restored = (0..groups.len())
                .map(|k| {
                    let e: Vec<Vec<f32>> =
                        mine.iter().map(|o| o.restored[k].embed.clone()).collect();
                    (groups[k].to_string(), fid(&e, reference))
                })
                .collect();
            Some(AttributionRow {
                method: m.name.clone(),
                fid: fid(&embeds, reference),
                restored,
            })
        })
        .collect()
}

/// The group a feature of [`feature_names`] belongs to.
fn group_of(feature: &str) -> String {
    if feature.ends_with("_contact") {
        return "contact labels".into();
    }
    match feature {
        "root_height" => return "root height".into(),
        "vel_forward" | "vel_right" | "heading_rate" => return "root velocity".into(),
        _ => {}
    }
    let part = feature.split('.').next().unwrap_or(feature);
    if part == "root_tilt" {
        return "root tilt".into();
    }
    let side = ["left_", "right_", "l_", "r_"]
        .iter()
        .find_map(|p| part.strip_prefix(p));
    side.unwrap_or(part).to_string()
}

/// The first `dim` features of `h`'s codec in groups, in the order each group first appears.
pub fn feature_groups(h: &Humanoid, dim: usize) -> Vec<FeatureGroup> {
    let mut groups: Vec<FeatureGroup> = Vec::new();
    for (k, name) in feature_names(h).iter().take(dim).enumerate() {
        let g = group_of(name);
        match groups.iter_mut().find(|x| x.name == g) {
            Some(x) => x.features.push(k),
            None => groups.push(FeatureGroup {
                name: g,
                features: vec![k],
            }),
        }
    }
    groups
}

/// What the last projection of `history` was given: the sampler's result before its
/// post-processing projections, or the last step's denoised motion when that step projected,
/// else the result itself.
pub(super) fn unprojected(history: &History) -> &Sample {
    if history.schedule.post() > 0 {
        return &history.kinematic_result;
    }
    match history.steps.last() {
        Some(s) if s.projected.is_some() => &s.denoised,
        _ => &history.result,
    }
}

/// `result` with `group`'s features taken from `before` (the same shape).
pub(super) fn restored(result: &Sample, before: &Sample, group: &FeatureGroup) -> Sample {
    let mut out = result.clone();
    let dim = out.dim;
    if before.dim != dim || before.frames != out.frames {
        return out;
    }
    for (row, b) in out.data.chunks_mut(dim).zip(before.data.chunks(dim)) {
        for &k in group.features.iter().filter(|&&k| k < dim) {
            row[k] = b[k];
        }
    }
    out
}

/// The evaluator's embedding of `history`'s result with each group restored, in `groups` order.
pub(super) fn restored_embeds(
    evaluator: &mut OnnxEvaluator,
    groups: &[FeatureGroup],
    history: &History,
) -> Result<Vec<Restored>, EvalError> {
    let before = unprojected(history);
    let windows: Vec<Sample> = groups
        .iter()
        .map(|g| restored(&history.result, before, g))
        .collect();
    let judged = evaluator.judge(&windows)?;
    if judged.len() != groups.len() {
        return Err(EvalError::Settings(
            "the evaluator judged fewer windows than it was given".into(),
        ));
    }
    Ok(groups
        .iter()
        .zip(judged)
        .map(|(g, j)| Restored {
            group: g.name.clone(),
            embed: j.embed,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn humanoid() -> Humanoid {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/humanoid.glb");
        sim::formats::asset::load_humanoid(&path).expect("the bundled humanoid")
    }

    /// Every feature of the codec is in exactly one group, the two sides of a joint together.
    #[test]
    fn the_groups_partition_the_features() {
        let h = humanoid();
        let dim = sim::codec::feature_dim(&h);
        let groups = feature_groups(&h, dim);
        let mut all: Vec<usize> = groups.iter().flat_map(|g| g.features.clone()).collect();
        all.sort_unstable();
        assert_eq!(all, (0..dim).collect::<Vec<_>>());
        let names: Vec<&str> = groups.iter().map(|g| g.name.as_str()).collect();
        for want in ["root height", "root velocity", "root tilt", "knee", "ankle"] {
            assert!(names.contains(&want), "{names:?}");
        }
        let knee = groups
            .iter()
            .find(|g| g.name == "knee")
            .map(|g| g.features.len());
        assert_eq!(knee, Some(2), "both knees, one angle each");
        let contacts = groups.iter().find(|g| g.name == "contact labels");
        assert_eq!(
            contacts.map(|g| g.features.len()),
            Some(sim::codec::contact_count(&h))
        );
        // A version 1 width has no contact labels.
        let v1 = feature_groups(&h, sim::codec::feature_dim_v1(&h));
        assert!(v1.iter().all(|g| g.name != "contact labels"));
    }

    /// Restoring a group changes those features and no other.
    #[test]
    fn a_restored_group_is_the_given_motions_and_the_rest_the_results() {
        let (frames, dim) = (3, 5);
        let result = Sample {
            frames,
            dim,
            data: vec![1.0; frames * dim],
        };
        let before = Sample {
            frames,
            dim,
            data: (0..frames * dim).map(|i| i as f32).collect(),
        };
        let g = FeatureGroup {
            name: "x".into(),
            features: vec![1, 3],
        };
        let r = restored(&result, &before, &g);
        for (i, v) in r.data.iter().enumerate() {
            let want = if [1, 3].contains(&(i % dim)) {
                i as f32
            } else {
                1.0
            };
            assert_eq!(*v, want, "feature {i}");
        }
    }
}

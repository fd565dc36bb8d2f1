//! Skeleton maps: which joint of a source skeleton stands where each joint of the humanoid sits.
//!
//! A map file is JSON in exactly this form (docs/formats.md documents it):
//! `{"format": "physdiff-skeleton-map", "version": 1, "joints": {"root": "Hips",
//! "chest": ["Spine", "Chest"], ...}}`. Keys are the humanoid's joint names as in the JSON motion
//! format plus `root`; a value is the source joint at the humanoid joint's place, or a list naming
//! the chain of source joints that the one humanoid joint stands for, the first at its place.
//! Built-in maps cover the Bandai-Namco skeleton, CMU-style names, Mixamo (`mixamorig:`) and 3ds
//! Max Biped (`Bip01 L Thigh`).

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::error::{Result, SimError};
use crate::formats::bvh_source::SourceMotion;
use crate::formats::read_text_limited;

/// The `format` field of a skeleton map file.
pub(crate) const MAP_FORMAT: &str = "physdiff-skeleton-map";
/// The largest skeleton map file read (1 MiB).
pub(crate) const MAX_MAP_FILE_BYTES: u64 = 1 << 20;

/// The humanoid joints every map names (`root` plus the humanoid's animated joints).
pub(crate) const REQUIRED_KEYS: [&str; 13] = [
    "root",
    "chest",
    "neck",
    "right_hip",
    "right_knee",
    "right_ankle",
    "right_shoulder",
    "right_elbow",
    "left_hip",
    "left_knee",
    "left_ankle",
    "left_shoulder",
    "left_elbow",
];
/// Joints a map may name besides: the wrists (else the elbow's child gives the forearm).
pub(crate) const OPTIONAL_KEYS: [&str; 2] = ["right_wrist", "left_wrist"];

/// A skeleton map: per humanoid joint (or `root`), the chain of source joint names.
#[derive(Debug, Clone, PartialEq)]
pub struct SkeletonMap {
    /// Where it came from: a built-in's name (`bandai-namco`, `cmu`, `mixamo`) or the file.
    pub name: String,
    /// Humanoid joint -> source joints (the first at the humanoid joint's place).
    pub joints: BTreeMap<String, Vec<String>>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum OneOrMany {
    One(String),
    Many(Vec<String>),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    format: String,
    version: u32,
    joints: BTreeMap<String, OneOrMany>,
}

impl SkeletonMap {
    /// Parses a map file's text; one line saying what is wrong otherwise (another format or
    /// version, an unknown humanoid joint, a missing one, an empty name or chain).
    pub fn from_json(text: &str, name: &str) -> std::result::Result<SkeletonMap, String> {
        let f: MapFile = serde_json::from_str(text).map_err(|e| {
            format!("not a skeleton map ({{\"format\": \"{MAP_FORMAT}\", \"version\": 1, \"joints\": {{...}}}}): {e}")
        })?;
        if f.format != MAP_FORMAT {
            return Err(format!("format {:?}, expected {MAP_FORMAT:?}", f.format));
        }
        if f.version != 1 {
            return Err(format!(
                "version {} (this physdiff reads version 1)",
                f.version
            ));
        }
        let mut joints = BTreeMap::new();
        for (k, v) in f.joints {
            if !REQUIRED_KEYS.contains(&k.as_str()) && !OPTIONAL_KEYS.contains(&k.as_str()) {
                return Err(format!(
                    "{k:?} is not a humanoid joint (the keys are {} and optionally {})",
                    REQUIRED_KEYS.join(", "),
                    OPTIONAL_KEYS.join(", ")
                ));
            }
            let chain = match v {
                OneOrMany::One(s) => vec![s],
                OneOrMany::Many(v) => v,
            };
            if chain.is_empty() || chain.iter().any(|s| s.trim().is_empty()) {
                return Err(format!("{k:?}: an empty joint name or chain"));
            }
            if chain.len() > 64 {
                return Err(format!("{k:?}: a chain of more than 64 joints"));
            }
            joints.insert(k, chain);
        }
        let missing: Vec<&str> = REQUIRED_KEYS
            .iter()
            .copied()
            .filter(|k| !joints.contains_key(*k))
            .collect();
        if !missing.is_empty() {
            return Err(format!("the map does not name {}", missing.join(", ")));
        }
        Ok(SkeletonMap {
            name: name.to_string(),
            joints,
        })
    }

    /// Reads a map file (at most [`MAX_MAP_FILE_BYTES`]).
    pub fn read(path: &Path) -> Result<SkeletonMap> {
        let text = read_text_limited(path, MAX_MAP_FILE_BYTES)?;
        SkeletonMap::from_json(&text, &path.display().to_string())
            .map_err(|m| SimError::format(path, m))
    }

    /// The map as a map file's JSON.
    pub fn to_json(&self) -> String {
        let joints: serde_json::Map<String, serde_json::Value> = self
            .joints
            .iter()
            .map(|(k, v)| {
                let v = if v.len() == 1 {
                    serde_json::Value::from(v[0].clone())
                } else {
                    serde_json::Value::from(v.clone())
                };
                (k.clone(), v)
            })
            .collect();
        serde_json::json!({"format": MAP_FORMAT, "version": 1, "joints": joints}).to_string()
    }

    /// The map's source joints as indices into `src`; one line naming what the file lacks or
    /// where the chains do not follow the file's tree.
    pub(crate) fn resolve(&self, src: &SourceMotion) -> std::result::Result<ResolvedMap, String> {
        let mut out = BTreeMap::new();
        for (k, chain) in &self.joints {
            if chain.is_empty() {
                return Err(format!(
                    "the skeleton map ({}) names no joint for {k}",
                    self.name
                ));
            }
            let ids =
                chain
                    .iter()
                    .map(|n| {
                        src.joint_index(n).filter(|&i| !src.joints[i].end_site).ok_or_else(|| {
                        format!(
                            "the skeleton map ({}) names {n:?} for {k}, which the file lacks",
                            self.name
                        )
                    })
                    })
                    .collect::<std::result::Result<Vec<usize>, String>>()?;
            out.insert(k.clone(), ids);
        }
        let r = ResolvedMap {
            name: self.name.clone(),
            joints: out,
        };
        let below = [
            ("chest", "root"),
            ("neck", "chest"),
            ("right_hip", "root"),
            ("left_hip", "root"),
            ("right_knee", "right_hip"),
            ("right_ankle", "right_knee"),
            ("left_knee", "left_hip"),
            ("left_ankle", "left_knee"),
            ("right_shoulder", "chest"),
            ("left_shoulder", "chest"),
            ("right_elbow", "right_shoulder"),
            ("left_elbow", "left_shoulder"),
            ("right_wrist", "right_elbow"),
            ("left_wrist", "left_elbow"),
        ];
        for (child, parent) in below {
            let (Some(c), Some(p)) = (r.joints.get(child), r.joints.get(parent)) else {
                continue;
            };
            let (Some(&c), Some(&p)) = (c.first(), p.first()) else {
                continue;
            };
            if !is_below(src, c, p) {
                return Err(format!(
                    "the skeleton map ({}) puts {child} ({}) where it is not below {parent} ({}) in the file's joint tree",
                    self.name, src.joints[c].name, src.joints[p].name
                ));
            }
        }
        Ok(r)
    }
}

/// Whether joint `c` lies below joint `p` in the tree (a strict descendant).
fn is_below(src: &SourceMotion, c: usize, p: usize) -> bool {
    let mut j = src.joints[c].parent;
    while let Some(i) = j {
        if i == p {
            return true;
        }
        j = src.joints[i].parent;
    }
    false
}

/// A map resolved against one file: per humanoid joint, the indices of its source chain.
#[derive(Debug, Clone)]
pub struct ResolvedMap {
    /// The map's name.
    pub name: String,
    /// Humanoid joint -> source joint indices (valid indices into the file it was resolved
    /// against, every chain non-empty).
    pub(crate) joints: BTreeMap<String, Vec<usize>>,
}

impl ResolvedMap {
    /// The source joint at the humanoid joint `key`'s place.
    pub fn at(&self, key: &str) -> Option<usize> {
        self.joints.get(key).and_then(|c| c.first().copied())
    }

    /// The source joint that ends the chain of `key` (its last element).
    pub fn last(&self, key: &str) -> Option<usize> {
        self.joints.get(key).and_then(|c| c.last().copied())
    }
}

/// A built-in map: per key the chain of names, the first required, the rest kept where present.
struct Builtin {
    name: &'static str,
    joints: &'static [(&'static str, &'static [&'static str])],
}

const BANDAI_NAMCO: Builtin = Builtin {
    name: "bandai-namco",
    joints: &[
        ("root", &["Hips"]),
        ("chest", &["Spine", "Chest"]),
        ("neck", &["Neck"]),
        ("right_hip", &["UpperLeg_R"]),
        ("right_knee", &["LowerLeg_R"]),
        ("right_ankle", &["Foot_R"]),
        ("right_shoulder", &["UpperArm_R"]),
        ("right_elbow", &["LowerArm_R"]),
        ("right_wrist", &["Hand_R"]),
        ("left_hip", &["UpperLeg_L"]),
        ("left_knee", &["LowerLeg_L"]),
        ("left_ankle", &["Foot_L"]),
        ("left_shoulder", &["UpperArm_L"]),
        ("left_elbow", &["LowerArm_L"]),
        ("left_wrist", &["Hand_L"]),
    ],
};

/// CMU-style names (the CMU BVH conversions, MotionBuilder, Mixamo without its prefix).
const CMU: Builtin = Builtin {
    name: "cmu",
    joints: &[
        ("root", &["Hips"]),
        ("chest", &["Spine", "Spine1", "Spine2", "Spine3"]),
        ("neck", &["Neck", "Neck1"]),
        ("right_hip", &["RightUpLeg"]),
        ("right_knee", &["RightLeg"]),
        ("right_ankle", &["RightFoot"]),
        ("right_shoulder", &["RightArm"]),
        ("right_elbow", &["RightForeArm"]),
        ("right_wrist", &["RightHand"]),
        ("left_hip", &["LeftUpLeg"]),
        ("left_knee", &["LeftLeg"]),
        ("left_ankle", &["LeftFoot"]),
        ("left_shoulder", &["LeftArm"]),
        ("left_elbow", &["LeftForeArm"]),
        ("left_wrist", &["LeftHand"]),
    ],
};

/// 3ds Max Biped names after their `Bip01 ` (or `Bip001 `) prefix: `Bip01 Pelvis`,
/// `Bip01 L Thigh`, ... (the `Bip01` bone above the pelvis is ignored).
const BIPED: Builtin = Builtin {
    name: "biped",
    joints: &[
        ("root", &["Pelvis"]),
        ("chest", &["Spine", "Spine1", "Spine2", "Spine3"]),
        ("neck", &["Neck", "Neck1"]),
        ("right_hip", &["R Thigh"]),
        ("right_knee", &["R Calf"]),
        ("right_ankle", &["R Foot"]),
        ("right_shoulder", &["R UpperArm"]),
        ("right_elbow", &["R Forearm"]),
        ("right_wrist", &["R Hand"]),
        ("left_hip", &["L Thigh"]),
        ("left_knee", &["L Calf"]),
        ("left_ankle", &["L Foot"]),
        ("left_shoulder", &["L UpperArm"]),
        ("left_elbow", &["L Forearm"]),
        ("left_wrist", &["L Hand"]),
    ],
};

impl Builtin {
    /// The map with every name prefixed by `prefix`, keeping the optional chain elements the file
    /// has; `Err` lists the required keys whose first joint the file lacks.
    fn fit(
        &self,
        name: String,
        prefix: &str,
        src: &SourceMotion,
    ) -> std::result::Result<SkeletonMap, Vec<String>> {
        let has = |n: &str| src.joint_index(n).is_some_and(|i| !src.joints[i].end_site);
        let mut joints = BTreeMap::new();
        let mut missing = Vec::new();
        for (k, chain) in self.joints {
            let first = format!("{prefix}{}", chain[0]);
            if !has(&first) {
                if REQUIRED_KEYS.contains(k) {
                    missing.push(format!("{k} ({first})"));
                }
                continue;
            }
            let names: Vec<String> = chain
                .iter()
                .map(|n| format!("{prefix}{n}"))
                .filter(|n| has(n))
                .collect();
            joints.insert(k.to_string(), names);
        }
        if missing.is_empty() {
            Ok(SkeletonMap { name, joints })
        } else {
            Err(missing)
        }
    }
}

/// The built-in map that fits the file's joint names (Bandai-Namco, CMU-style, Mixamo with a
/// `mixamorig...:` prefix, 3ds Max Biped with its `Bip01 ` prefix); else one line naming the
/// humanoid joints the closest one could not match.
pub fn detect_map(src: &SourceMotion) -> std::result::Result<SkeletonMap, String> {
    // A namespace prefix (`mixamorig:`, `Character1:`) taken from the joint called `...:Hips`.
    let prefix = src
        .joints
        .iter()
        .filter_map(|j| j.name.strip_suffix("Hips"))
        .find(|p| p.ends_with(':'))
        .unwrap_or("")
        .to_string();
    let cmu_name = if prefix.to_ascii_lowercase().starts_with("mixamorig") {
        "mixamo".to_string()
    } else if prefix.is_empty() {
        "cmu".to_string()
    } else {
        format!("cmu ({prefix} prefix)")
    };
    // Biped's prefix from the joint called `... Pelvis`.
    let biped_prefix = src
        .joints
        .iter()
        .filter_map(|j| j.name.strip_suffix("Pelvis"))
        .find(|p| p.ends_with(' '))
        .unwrap_or("Bip01 ")
        .to_string();
    let tries = [
        BANDAI_NAMCO.fit("bandai-namco".into(), "", src),
        CMU.fit(cmu_name, &prefix, src),
        BIPED.fit("biped".into(), &biped_prefix, src),
    ];
    let mut closest: Option<(&str, Vec<String>)> = None;
    for (t, b) in tries
        .into_iter()
        .zip([BANDAI_NAMCO.name, CMU.name, BIPED.name])
    {
        match t {
            Ok(m) => return Ok(m),
            Err(missing) => {
                if closest.as_ref().is_none_or(|c| missing.len() < c.1.len()) {
                    closest = Some((b, missing));
                }
            }
        }
    }
    let (name, missing) = closest.unwrap_or_default();
    Err(format!(
        "no built-in skeleton map fits this file (closest, {name}, finds no joint for {}): give --skeleton-map FILE",
        missing.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXAMPLE: &str = r#"{ "format": "physdiff-skeleton-map", "version": 1,
      "joints": { "root": "Hips", "chest": ["Spine", "Chest"], "neck": "Neck",
                  "right_hip": "UpperLeg_R", "right_knee": "LowerLeg_R", "right_ankle": "Foot_R",
                  "right_shoulder": "UpperArm_R", "right_elbow": "LowerArm_R",
                  "left_hip": "UpperLeg_L", "left_knee": "LowerLeg_L", "left_ankle": "Foot_L",
                  "left_shoulder": "UpperArm_L", "left_elbow": "LowerArm_L" } }"#;

    #[test]
    fn the_documented_example_reads_and_round_trips() {
        let m = SkeletonMap::from_json(EXAMPLE, "example").unwrap();
        assert_eq!(m.joints["chest"], vec!["Spine", "Chest"]);
        assert_eq!(m.joints["neck"], vec!["Neck"]);
        let again = SkeletonMap::from_json(&m.to_json(), "example").unwrap();
        assert_eq!(m, again);
    }

    #[test]
    fn bad_maps_are_one_line() {
        let cases = [
            (EXAMPLE.replace("physdiff-skeleton-map", "other"), "format"),
            (
                EXAMPLE.replace("\"version\": 1", "\"version\": 2"),
                "version",
            ),
            (
                EXAMPLE.replace("\"neck\": \"Neck\",", ""),
                "does not name neck",
            ),
            (
                EXAMPLE.replace("\"neck\"", "\"nose\""),
                "not a humanoid joint",
            ),
            (EXAMPLE.replace("[\"Spine\", \"Chest\"]", "[]"), "empty"),
            ("[1, 2]".to_string(), "not a skeleton map"),
        ];
        for (text, want) in cases {
            let e = SkeletonMap::from_json(&text, "t").unwrap_err();
            assert!(e.contains(want), "{e:?} should say {want:?}");
            assert!(!e.contains('\n'));
        }
    }
}

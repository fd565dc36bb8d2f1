//! The Bandai-Namco Research Motion Dataset's folders: its takes, their content and style labels,
//! and the deterministic train / held-out split by take.
//!
//! A set folder holds `cfg/content_label.txt` and `cfg/style_label.txt` (one label per line,
//! `dataset-1_walk`) and `data/<take>.bvh`, each with a `<take>.json` beside it
//! (`{"content": i, "style": j}`, indices into those lists). Labels are used without the
//! `dataset-N_` prefix.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{Result, SimError};
use crate::formats::read_text_limited;

/// One take: where it is and what it shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Take {
    /// The set it belongs to (`bandai-namco-1`, from the folder name's last number).
    pub set: String,
    /// The BVH file.
    pub path: PathBuf,
    /// The file stem (`dataset-1_walk_happy_001`).
    pub name: String,
    /// The content label (`walk`).
    pub content: String,
    /// The style label (`happy`).
    pub style: String,
    /// Held out of training (see [`split_takes`]).
    pub held_out: bool,
}

#[derive(Deserialize)]
struct Label {
    content: usize,
    style: usize,
}

fn labels(path: &Path) -> Result<Vec<String>> {
    let text = read_text_limited(path, 1 << 20)?;
    let v: Vec<String> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(|l| match l.split_once('_') {
            Some((prefix, rest)) if prefix.starts_with("dataset") => rest.to_string(),
            _ => l.to_string(),
        })
        .collect();
    if v.is_empty() {
        return Err(SimError::format(path, "no labels"));
    }
    Ok(v)
}

/// The set folders under `root` (itself if it is one): folders with `cfg/content_label.txt`
/// and `data/`, sorted.
fn set_folders(root: &Path, out: &mut Vec<PathBuf>, depth: usize) -> Result<()> {
    if root.join("cfg/content_label.txt").is_file() && root.join("data").is_dir() {
        out.push(root.to_path_buf());
        return Ok(());
    }
    if depth == 0 {
        return Ok(());
    }
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root)
        .map_err(|e| SimError::io(root, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    for d in dirs {
        set_folders(&d, out, depth - 1)?;
    }
    Ok(())
}

/// Every take under `root` (a set folder or a folder above the sets), labelled, split by
/// [`split_takes`], in a fixed order (set, then file name). One line naming the file for a label
/// that is missing, unreadable or out of range.
pub(crate) fn find_takes(root: &Path) -> Result<Vec<Take>> {
    let mut sets = Vec::new();
    set_folders(root, &mut sets, 3)?;
    if sets.is_empty() {
        return Err(SimError::format(
            root,
            "no Bandai-Namco set folder here (one with cfg/content_label.txt and data/)",
        ));
    }
    let mut takes = Vec::new();
    for dir in sets {
        let contents = labels(&dir.join("cfg/content_label.txt"))?;
        let styles = labels(&dir.join("cfg/style_label.txt"))?;
        let number = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .and_then(|n| n.rsplit('-').next().map(str::to_string))
            .filter(|n| n.chars().all(|c| c.is_ascii_digit()))
            .unwrap_or_else(|| "x".into());
        let set = format!("bandai-namco-{number}");
        let data = dir.join("data");
        let mut files: Vec<PathBuf> = std::fs::read_dir(&data)
            .map_err(|e| SimError::io(&data, e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "bvh"))
            .collect();
        files.sort();
        for path in files {
            let label_path = path.with_extension("json");
            let text = read_text_limited(&label_path, 1 << 16)?;
            let l: Label = serde_json::from_str(&text).map_err(|e| {
                SimError::format(&label_path, format!("not a {{content, style}} label: {e}"))
            })?;
            let (Some(content), Some(style)) = (contents.get(l.content), styles.get(l.style))
            else {
                return Err(SimError::format(
                    &label_path,
                    format!(
                        "label {{content {}, style {}}} outside the set's {} contents and {} styles",
                        l.content,
                        l.style,
                        contents.len(),
                        styles.len()
                    ),
                ));
            };
            takes.push(Take {
                set: set.clone(),
                name: path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                path,
                content: content.clone(),
                style: style.clone(),
                held_out: false,
            });
        }
    }
    split_takes(&mut takes);
    Ok(takes)
}

/// The split by take: within every (set, content, style) group, takes in file-name order, the
/// last take of a group of at least two is held out, and so is every tenth (the 10th, 20th, ...);
/// all other takes train. Deterministic, and a take's mirrored copy goes where the take goes.
pub(crate) fn split_takes(takes: &mut [Take]) {
    let mut groups: BTreeMap<(String, String, String), Vec<usize>> = BTreeMap::new();
    for (i, t) in takes.iter().enumerate() {
        groups
            .entry((t.set.clone(), t.content.clone(), t.style.clone()))
            .or_default()
            .push(i);
    }
    for ids in groups.values_mut() {
        ids.sort_by(|&a, &b| takes[a].name.cmp(&takes[b].name));
        let n = ids.len();
        for (k, &i) in ids.iter().enumerate() {
            takes[i].held_out = n >= 2 && (k == n - 1 || k % 10 == 9);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn take(name: &str, content: &str) -> Take {
        Take {
            set: "bandai-namco-2".into(),
            path: PathBuf::new(),
            name: name.into(),
            content: content.into(),
            style: "normal".into(),
            held_out: false,
        }
    }

    #[test]
    fn split_holds_out_every_tenth_and_the_last_take_of_each_group() {
        let mut t: Vec<Take> = (1..=23)
            .map(|k| take(&format!("walk_{k:03}"), "walk"))
            .chain([take("bow_001", "bow")])
            .chain([take("run_001", "run"), take("run_002", "run")])
            .collect();
        t.reverse();
        split_takes(&mut t);
        let held: Vec<&str> = t
            .iter()
            .filter(|t| t.held_out)
            .map(|t| t.name.as_str())
            .collect();
        assert_eq!(held, ["run_002", "walk_023", "walk_020", "walk_010"]);
    }
}

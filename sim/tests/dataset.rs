//! The training data set: what it holds, that it is deterministic, and that numpy reads it.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use sim::dataset::{DatasetOptions, build_dataset};

#[test]
fn dataset_holds_every_clip_mirrored_with_a_null_class() {
    let h = common::humanoid();
    let cat = common::catalogue();
    let ds = build_dataset(&cat, &h, &DatasetOptions::default()).expect("builds");
    assert_eq!(ds.sequences.len(), 40, "20 clips and their mirror images");
    assert_eq!(ds.classes.len(), 15);
    assert!(
        ds.classes.contains(&"turn_left".to_string())
            && ds.classes.contains(&"turn_right".to_string())
    );
    for s in &ds.sequences {
        let expect = if s.mirrored {
            sim::motion::mirror_class(&cat.get(&s.clip).expect("clip").class)
        } else {
            cat.get(&s.clip).expect("clip").class.clone()
        };
        assert_eq!(s.class, expect);
        assert_eq!(ds.classes[s.class_id], s.class);
    }
    let mirrored_left = ds
        .sequences
        .iter()
        .find(|s| s.clip == "walker_turn_left0" && s.mirrored)
        .expect("mirrored turn");
    assert_eq!(mirrored_left.class, "turn_right");
    // Cyclic clips are looped to 10 s; the others keep their length.
    let walk = ds
        .sequences
        .iter()
        .find(|s| s.clip == "walk")
        .expect("walk");
    assert_eq!(walk.frames, 301);
    let kick = ds
        .sequences
        .iter()
        .find(|s| s.clip == "kick")
        .expect("kick");
    assert_eq!(kick.frames, 47);
    assert_eq!(ds.features.len(), ds.frames() * ds.dim);
    assert!(ds.features.iter().all(|x| x.is_finite()));
    assert!(ds.std.iter().all(|s| *s >= 1e-3) && ds.mean.iter().all(|m| m.is_finite()));
}

#[test]
fn dataset_is_deterministic_and_numpy_reads_it() {
    let h = common::humanoid();
    let cat = common::catalogue();
    let opt = DatasetOptions {
        speeds: vec![0.9, 1.0],
        ..Default::default()
    };
    let a = common::temp_dir("dataset-a");
    let b = common::temp_dir("dataset-b");
    let ha = build_dataset(&cat, &h, &opt)
        .expect("builds")
        .write(&a, &h, &opt)
        .expect("writes");
    let hb = build_dataset(&cat, &h, &opt)
        .expect("builds")
        .write(&b, &h, &opt)
        .expect("writes");
    assert_eq!(ha, hb, "same inputs, same content hash");
    for f in [
        "features.npy",
        "lengths.npy",
        "class_ids.npy",
        "mean.npy",
        "std.npy",
        "meta.json",
    ] {
        assert_eq!(
            std::fs::read(a.join(f)).expect("a"),
            std::fs::read(b.join(f)).expect("b"),
            "{f} differs"
        );
    }
    // The Python side reads it with numpy alone and checks the hash.
    let out = std::process::Command::new("python3")
        .arg(common::repo().join("training/physdiff_data.py"))
        .arg(&a)
        .output()
        .expect("python3 runs (the data set reader needs python3 with numpy: pip install numpy)");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "python reader failed: {}{}",
        stdout,
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("80 sequences") && stdout.contains("hash") && stdout.ends_with("ok\n"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

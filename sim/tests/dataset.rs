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
    let stdout = python_reader(&a);
    assert!(
        stdout.contains("80 sequences") && stdout.contains("hash") && stdout.ends_with("ok\n"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

/// What `training/physdiff_data.py DIR` prints (it reads the data set with numpy alone and checks
/// its hash); the test fails if it does not succeed.
fn python_reader(dir: &std::path::Path) -> String {
    let out = std::process::Command::new("python3")
        .arg(common::repo().join("training/physdiff_data.py"))
        .arg(dir)
        .output()
        .expect("python3 runs (the data set reader needs python3 with numpy: pip install numpy)");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "python reader failed: {}{}",
        stdout,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

#[test]
fn bandai_namco_takes_join_the_clips_with_contents_styles_and_mirrored_labels() {
    let h = common::humanoid();
    let cat = common::catalogue();
    let opt = DatasetOptions {
        bandai_namco: vec![common::bandai_fixtures()],
        ..Default::default()
    };
    let ds = build_dataset(&cat, &h, &opt).expect("builds");
    assert_eq!(
        ds,
        build_dataset(&cat, &h, &opt).expect("builds again"),
        "deterministic"
    );
    // 20 clips and 4 takes, each mirrored.
    assert_eq!(ds.sequences.len(), 48);
    // The DeepMimic classes stay first, in their order; new contents follow, with mirrors.
    assert_eq!(ds.classes[..cat.classes().len()], cat.classes()[..]);
    for c in [
        "wave-left-hand",
        "wave-right-hand",
        "walk-turn-left",
        "walk-turn-right",
    ] {
        assert!(ds.classes.iter().any(|x| x == c), "{c} in {:?}", ds.classes);
    }
    assert_eq!(ds.styles, ["normal"]);
    let takes: Vec<_> = ds
        .sequences
        .iter()
        .filter(|s| s.source.starts_with("bandai-namco"))
        .collect();
    assert_eq!(takes.len(), 8);
    for s in &takes {
        assert_eq!(s.style.as_deref(), Some("normal"));
        assert_eq!(s.style_id, 0);
        assert_eq!(ds.classes[s.class_id], s.class);
        // One take per group: nothing to hold out.
        assert!(!s.held_out);
    }
    let wave = |mirrored: bool| {
        takes
            .iter()
            .find(|s| s.clip == "dataset-2_wave-left-hand_normal_001" && s.mirrored == mirrored)
            .map(|s| s.class.clone())
    };
    assert_eq!(wave(false).as_deref(), Some("wave-left-hand"));
    assert_eq!(wave(true).as_deref(), Some("wave-right-hand"));
    // Walk and kick merge with the DeepMimic contents of the same name.
    let walk = ds.classes.iter().position(|c| c == "walk").unwrap();
    assert!(takes.iter().any(|s| s.class_id == walk));
    for s in ds.sequences.iter().filter(|s| s.source == "deepmimic") {
        assert_eq!(s.style, None);
        assert_eq!(s.style_id, ds.styles.len());
    }
    // Written and read back by the Python reader, hash checked.
    let dir = common::temp_dir("dataset-bandai");
    ds.write(&dir, &h, &opt).expect("writes");
    let stdout = python_reader(&dir);
    assert!(
        stdout.contains("48 sequences") && stdout.contains("1 styles"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_bandai_namco_label_is_one_line() {
    let h = common::humanoid();
    let cat = common::catalogue();
    let dir = common::temp_dir("dataset-bandai-bad");
    common::copy_tree(&common::bandai_fixtures(), &dir);
    let label =
        dir.join("Bandai-Namco-Research-Motiondataset-1/data/dataset-1_walk_normal_001.json");
    for (text, want) in [
        (r#"{"content": 99, "style": 0}"#, "outside"),
        (r#"{"content": 0}"#, "label"),
    ] {
        std::fs::write(&label, text).unwrap();
        let opt = DatasetOptions {
            bandai_namco: vec![dir.clone()],
            ..Default::default()
        };
        let e = build_dataset(&cat, &h, &opt).unwrap_err().to_string();
        assert!(
            e.contains(want) && e.contains("dataset-1_walk_normal_001.json") && !e.contains('\n'),
            "{e}"
        );
    }
    let opt = DatasetOptions {
        bandai_namco: vec![dir.join("nowhere")],
        ..Default::default()
    };
    assert!(build_dataset(&cat, &h, &opt).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

//! The readers under test, each through the function the command line and the viewer call, on a
//! file with the extension they dispatch on, and what they do next with what they accept.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{Context, Result};
use sim::Humanoid;

/// What every target needs: the humanoid the readers read for and the assets folder.
#[derive(Debug)]
pub struct Ctx {
    /// The character of `assets/humanoid.glb`.
    pub humanoid: Humanoid,
    /// The assets folder (the corpus of most targets).
    pub assets: PathBuf,
    /// This crate's folder (`fuzz/corpus`, `fuzz/regressions`).
    pub crate_dir: PathBuf,
}

impl Ctx {
    /// The context of the project's assets ([`physdiff::assets::Assets::load`]).
    pub fn load() -> Result<Self> {
        let assets = physdiff::assets::Assets::load()?;
        Ok(Self {
            humanoid: assets.humanoid,
            assets: assets.dir,
            crate_dir: PathBuf::from(env!("CARGO_MANIFEST_DIR")),
        })
    }
}

/// One reader under test.
#[derive(Debug, Clone, Copy)]
pub struct Target {
    /// Its name on the command line.
    pub name: &'static str,
    /// The extension of the file it is given.
    pub ext: &'static str,
    /// What it reads, in words.
    pub about: &'static str,
    /// The real files its mutations start from.
    pub corpus: fn(&Ctx) -> Result<Vec<Vec<u8>>>,
    /// Reads the file and uses what it read; `Err` is a refusal (fine), a panic is a finding.
    pub run: fn(&Ctx, &Path) -> Result<(), String>,
}

/// Every target.
pub fn targets() -> Vec<Target> {
    vec![
        Target {
            name: "motion-json",
            ext: "json",
            about: "the JSON motion file (read_motion), then its physics metrics and JSON again",
            corpus: |c| files(&c.assets.join("clips"), "json", &["clips.json"]),
            run: |c, p| motion_then_use(c, p),
        },
        Target {
            name: "deepmimic",
            ext: "txt",
            about: "a DeepMimic clip (read_motion on .txt: keyframes resampled to 30 fps), then its metrics",
            corpus: |c| files(&c.assets.join("clips").join("deepmimic"), "txt", &[]),
            run: |c, p| motion_then_use(c, p),
        },
        Target {
            name: "bvh",
            ext: "bvh",
            about: "a BVH file (read_motion on .bvh), then its metrics; corpus: the 20 clips as `export` writes them",
            corpus: bvh_corpus,
            run: |c, p| motion_then_use(c, p),
        },
        Target {
            name: "model-metadata",
            ext: "json",
            about: "the denoiser's metadata (ModelInfo::load), then its feature space and a class look-up",
            corpus: |c| one(&c.assets.join("models").join("denoiser.json")),
            run: |_, p| {
                let m = physdiff::model::ModelInfo::load(p).map_err(|e| e.to_string())?;
                let _ = m.feature_space();
                let _ = m.class_id("walk");
                Ok(())
            },
        },
        Target {
            name: "evaluator-metadata",
            ext: "json",
            about: "the evaluator's metadata (EvaluatorInfo::load), then its held-out split of 1 to 10,000 frames",
            corpus: |c| one(&c.assets.join("models").join("evaluator.json")),
            run: |_, p| {
                let m = physdiff::model::EvaluatorInfo::load(p).map_err(|e| e.to_string())?;
                for len in [1, 2, 61, 1_000, 10_000] {
                    let _ = m.split.heldout_range(len);
                }
                Ok(())
            },
        },
        Target {
            name: "eval-cache",
            ext: "json",
            about: "an eval cache entry (read_cache_entry: the outcome and its checksum); one that reads must equal a corpus outcome",
            corpus: |c| files(&c.crate_dir.join("corpus").join("eval-cache"), "json", &[]),
            run: |c, p| {
                let o = physdiff::evaluation::read_cache_entry(p).map_err(|e| e.to_string())?;
                // The oracle: an entry that reads must hold one of the real outcomes unchanged.
                let real = real_outcomes(c)?;
                assert!(
                    real.contains(&o),
                    "a cache entry with changed numbers was accepted"
                );
                Ok(())
            },
        },
        Target {
            name: "viewer-settings",
            ext: "ron",
            about: "the settings the viewer persists (read_viewer_settings: RON, then checked)",
            corpus: |c| own_corpus(c, "viewer-settings", "ron"),
            run: |_, p| {
                let text = std::fs::read_to_string(p).map_err(|e| e.to_string())?;
                physdiff_app::read_viewer_settings(&text).map(|_| ())
            },
        },
        Target {
            name: "humanoid-glb",
            ext: "glb",
            about: "the character asset (load_humanoid: glTF binary with the physics in extras)",
            corpus: |c| one(&c.assets.join("humanoid.glb")),
            run: |_, p| {
                sim::formats::asset::load_humanoid(p)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            },
        },
        Target {
            name: "foreign-bvh",
            ext: "bvh",
            about: "a BVH of another skeleton (read_motion on .bvh: parsed, skeleton map detected, retargeted), then its metrics; corpus: the Bandai-Namco fixture takes, each whole and cut to 40 frames",
            corpus: foreign_bvh_corpus,
            run: |c, p| motion_then_use(c, p),
        },
        Target {
            name: "skeleton-map",
            ext: "json",
            about: "a skeleton map file (SkeletonMap::read), then a Bandai-Namco take (40 frames) retargeted with it",
            corpus: |c| own_corpus(c, "skeleton-map", "json"),
            run: |c, p| {
                let map = sim::retarget::SkeletonMap::read(p).map_err(|e| e.to_string())?;
                let src = short_take(c)?;
                let opt = sim::retarget::RetargetOptions {
                    map: Some(map),
                    ..Default::default()
                };
                let (m, _) = sim::retarget::retarget(src, &c.humanoid, &opt)?;
                m.to_json(&c.humanoid).map_err(|e| e.to_string())?;
                Ok(())
            },
        },
        Target {
            name: "urdf",
            ext: "urdf",
            about: "the character's source (load_urdf: DeepMimic's humanoid URDF)",
            corpus: |c| one(&c.assets.join("source").join("humanoid.urdf")),
            run: |_, p| {
                sim::formats::urdf::load_urdf(p, 1.0)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            },
        },
    ]
}

/// The target called `name`.
pub fn target(name: &str) -> Option<Target> {
    targets().into_iter().find(|t| t.name == name)
}

/// A motion through `read_motion`, then what `info` and `export` do with it.
fn motion_then_use(c: &Ctx, p: &Path) -> Result<(), String> {
    let h = &c.humanoid;
    let m = sim::formats::read_motion(p, h)
        .map_err(|e| e.to_string())?
        .motion;
    let _ = sim::physics::physics_metrics(h, &m);
    m.to_json(h).map_err(|e| e.to_string())?;
    Ok(())
}

/// The outcomes of the eval-cache corpus, read once (by the reader under test: they are real).
fn real_outcomes(c: &Ctx) -> Result<&'static [physdiff::evaluation::Outcome], String> {
    static REAL: OnceLock<Result<Vec<physdiff::evaluation::Outcome>, String>> = OnceLock::new();
    REAL.get_or_init(|| {
        let dir = c.crate_dir.join("corpus").join("eval-cache");
        paths(&dir, "json", &[])
            .map_err(|e| e.to_string())?
            .iter()
            .map(|p| physdiff::evaluation::read_cache_entry(p).map_err(|e| e.to_string()))
            .collect()
    })
    .as_deref()
    .map_err(Clone::clone)
}

/// The paths of the files of `dir` with extension `ext`, sorted, but for `skip`.
fn paths(dir: &Path, ext: &str, skip: &[&str]) -> Result<Vec<PathBuf>> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("corpus {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some(ext))
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            !skip.contains(&name)
        })
        .collect();
    paths.sort();
    Ok(paths)
}

/// The files of `dir` with extension `ext`, sorted, but for `skip`.
fn files(dir: &Path, ext: &str, skip: &[&str]) -> Result<Vec<Vec<u8>>> {
    let out = paths(dir, ext, skip)?
        .iter()
        .map(|p| std::fs::read(p).with_context(|| format!("corpus {}", p.display())))
        .collect::<Result<Vec<_>>>()?;
    anyhow::ensure!(!out.is_empty(), "corpus {} is empty", dir.display());
    Ok(out)
}

/// The files of `fuzz/corpus/<name>/` ending in `.ext`.
fn own_corpus(c: &Ctx, name: &str, ext: &str) -> Result<Vec<Vec<u8>>> {
    files(&c.crate_dir.join("corpus").join(name), ext, &[])
}

fn one(path: &Path) -> Result<Vec<Vec<u8>>> {
    Ok(vec![
        std::fs::read(path).with_context(|| format!("corpus {}", path.display()))?,
    ])
}

/// The Bandai-Namco fixture takes of `sim/tests/fixtures/bandai-namco`.
fn bandai_takes(c: &Ctx) -> Result<Vec<String>> {
    let root = c
        .crate_dir
        .parent()
        .unwrap_or(&c.crate_dir)
        .join("sim/tests/fixtures/bandai-namco");
    let mut out = Vec::new();
    for set in [
        "Bandai-Namco-Research-Motiondataset-1",
        "Bandai-Namco-Research-Motiondataset-2",
    ] {
        for f in files(&root.join(set).join("data"), "bvh", &[])? {
            out.push(String::from_utf8(f)?);
        }
    }
    Ok(out)
}

/// A BVH cut to its first `n` frames.
fn cut(text: &str, n: usize) -> Option<String> {
    let at = text.find("MOTION")?;
    let mut lines = text[at..].lines();
    let mut out = text[..at].to_string();
    out.push_str(lines.next()?);
    out.push('\n');
    lines.next()?; // Frames:
    out.push_str(&format!("Frames: {n}\n"));
    for l in lines.take(n + 1) {
        out.push_str(l);
        out.push('\n');
    }
    Some(out)
}

/// The fixture takes whole and cut to 40 frames.
fn foreign_bvh_corpus(c: &Ctx) -> Result<Vec<Vec<u8>>> {
    let mut out = Vec::new();
    for t in bandai_takes(c)? {
        out.push(
            cut(&t, 40)
                .context("a fixture take without MOTION")?
                .into_bytes(),
        );
        out.push(t.into_bytes());
    }
    Ok(out)
}

/// The walk take, 40 frames, parsed once.
fn short_take(c: &Ctx) -> Result<&'static sim::formats::bvh_source::SourceMotion, String> {
    static TAKE: OnceLock<Result<sim::formats::bvh_source::SourceMotion, String>> = OnceLock::new();
    TAKE.get_or_init(|| {
        let takes = bandai_takes(c).map_err(|e| e.to_string())?;
        let walk = takes
            .iter()
            .find(|t| t.contains("UpperLeg_R"))
            .ok_or("no fixture take")?;
        sim::formats::bvh_source::SourceMotion::parse(&cut(walk, 40).ok_or("no MOTION")?)
    })
    .as_ref()
    .map_err(Clone::clone)
}

/// The 20 clips as BVH, as `physdiff export` writes them.
fn bvh_corpus(c: &Ctx) -> Result<Vec<Vec<u8>>> {
    let mut out = Vec::new();
    for json in files(&c.assets.join("clips"), "json", &["clips.json"])? {
        let text = String::from_utf8(json)?;
        let m = sim::Motion::from_json(&text, &c.humanoid).map_err(anyhow::Error::msg)?;
        out.push(sim::formats::bvh::motion_to_bvh(&c.humanoid, &m)?.into_bytes());
    }
    Ok(out)
}

//! What the physics (and mannequin) unit tests share: the humanoid asset and the walk clip of
//! the repository.

use crate::formats::asset::load_humanoid;
use crate::formats::deepmimic::read_deepmimic;
use crate::humanoid::Humanoid;
use crate::motion::Motion;

/// The repository's root (the sim crate's parent).
pub fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The humanoid of `assets/humanoid.glb`.
pub fn humanoid() -> Humanoid {
    load_humanoid(&root().join("assets/humanoid.glb")).expect("the humanoid asset")
}

/// DeepMimic's walk clip as captured, at 30 fps.
pub fn walk(h: &Humanoid) -> Motion {
    read_deepmimic(&root().join("assets/clips/deepmimic/walk.txt"), h)
        .expect("walk clip")
        .to_motion(30.0, Default::default())
}

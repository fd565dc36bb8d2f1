"""Writes the kinematics test's fixture from a data set that `physdiff dataset` wrote: its
skeleton tables and, of the first `--sequences` sequences that its FK check (`fk_check.npy`)
holds, the features and the Rust positions.

    python training/tools/kinematics_fixture.py --data /tmp/physdiff-data --out training/tests/fixtures/kinematics
"""

import argparse
import json
import pathlib
import shutil

import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--sequences", type=int, default=3)
    args = ap.parse_args()
    data, out = pathlib.Path(args.data), pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    shutil.copy(data / "skeleton.json", out / "skeleton.json")
    check = json.loads((data / "fk_check.json").read_text())
    positions = np.load(data / "fk_check.npy")
    features = np.load(data / "features.npy", mmap_mode="r")
    offsets = np.load(data / "offsets.npy")
    fps = json.loads((data / "meta.json").read_text())["fps"]
    picked = check["sequences"][: args.sequences]
    frames = check["frames"]
    x = np.stack([np.asarray(features[offsets[i]:offsets[i] + frames]) for i in picked]).astype(np.float32)
    np.savez_compressed(out / "fk_check.npz", features=x, positions=positions[: len(picked)], fps=np.float32(fps))
    print(f"wrote {out}: {len(picked)} sequences of {frames} frames")


if __name__ == "__main__":
    main()

"""Reads the training data set that `physdiff dataset --out DIR` writes, with numpy alone.

    data = load("DIR")           # verifies the content hash
    data["sequences"][i]         # float32 array (frames, feature_dim), un-normalised
    data["class_ids"][i]         # int, index into data["classes"] (the contents); data["null_class_id"] is the null class
    data["style_ids"][i]         # int, index into data["styles"]; data["null_style_id"] is the null style
    data["held_out"][i]          # bool: a held-out take (not for training)
    (x - data["mean"]) / data["std"]   # normalisation used for training

Run as a script to print a summary: python3 training/physdiff_data.py DIR
"""

import hashlib
import json
import pathlib
import struct
import sys

import numpy as np

ARRAYS = ["features.npy", "lengths.npy", "offsets.npy", "class_ids.npy", "mean.npy", "std.npy",
          "style_ids.npy", "held_out.npy"]
# Data sets written before styles and the split (no "styles" in meta.json).
ARRAYS_V1 = ARRAYS[:6]
CODEC_VERSION = 1


def content_hash(directory, classes, codec_version, styles=None):
    """SHA-256 over the codec version (u32 LE), each array file's name and bytes, the class
    names (each followed by a NUL byte) and, where the data set has styles, the bytes b"styles\0"
    and the style names (each followed by a NUL byte): the same recipe as the Rust writer."""
    h = hashlib.sha256()
    h.update(struct.pack("<I", codec_version))
    for name in (ARRAYS if styles is not None else ARRAYS_V1):
        h.update(name.encode())
        h.update((directory / name).read_bytes())
    for c in classes:
        h.update(c.encode() + b"\0")
    if styles is not None:
        h.update(b"styles\0")
        for c in styles:
            h.update(c.encode() + b"\0")
    return h.hexdigest()


def load(directory, verify=True):
    directory = pathlib.Path(directory)
    meta = json.loads((directory / "meta.json").read_text())
    if meta.get("format") != "physdiff-dataset":
        raise ValueError(f"{directory}: not a physdiff data set")
    if meta["codec_version"] != CODEC_VERSION:
        raise ValueError(f"{directory}: codec version {meta['codec_version']}, this reader knows {CODEC_VERSION}")
    if verify:
        got = content_hash(directory, meta["classes"], meta["codec_version"], meta.get("styles"))
        if got != meta["hash"]:
            raise ValueError(f"{directory}: content hash mismatch ({got} != {meta['hash']})")
    names = ARRAYS if "styles" in meta else ARRAYS_V1
    arr = {name[:-4]: np.load(directory / name) for name in names}
    feats = arr["features"]
    if feats.dtype != np.float32 or feats.ndim != 2 or feats.shape[1] != meta["feature_dim"]:
        raise ValueError(f"{directory}: features have shape {feats.shape} and type {feats.dtype}")
    if int(arr["lengths"].sum()) != feats.shape[0]:
        raise ValueError(f"{directory}: lengths do not add up to the number of frames")
    sequences = [feats[o:o + n] for o, n in zip(arr["offsets"], arr["lengths"])]
    return {
        "sequences": sequences,
        "class_ids": arr["class_ids"].astype(np.int64),
        "classes": meta["classes"],
        "null_class_id": meta["null_class_id"],
        "style_ids": arr["style_ids"].astype(np.int64) if "style_ids" in arr else None,
        "styles": meta.get("styles", []),
        "null_style_id": meta.get("null_style_id", 0),
        "held_out": arr["held_out"].astype(bool) if "held_out" in arr else np.zeros(len(sequences), bool),
        "mean": arr["mean"],
        "std": arr["std"],
        "fps": meta["fps"],
        "feature_names": meta["feature_names"],
        "meta": meta,
    }


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    data = load(sys.argv[1])
    n = sum(len(s) for s in data["sequences"])
    print(f"{len(data['sequences'])} sequences, {n} frames ({n / data['fps']:.1f} s), "
          f"{len(data['feature_names'])} features, classes {data['classes']} + null {data['null_class_id']}, "
          f"{len(data['styles'])} styles, {int(data['held_out'].sum())} held out, "
          f"hash {data['meta']['hash'][:16]} ok")


if __name__ == "__main__":
    main()

"""Reads the training data set that `physdiff dataset --out DIR` writes, with numpy alone.

    data = load("DIR")           # verifies the content hash
    data["sequences"][i]         # float32 array (frames, feature_dim), un-normalised
    data["features"]             # all of them in one array, sequence i at data["offsets"][i]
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
CODEC_VERSION = 2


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
        "features": feats,  # every frame, the sequences one after another
        "offsets": arr["offsets"],
        "lengths": arr["lengths"],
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


# --- The split and the sampling shared by the two training scripts --------------------------------

def heldout_range(length, test_fraction=0.3, min_test=24, short=120):
    """[start, end) of the held-out frames of a sequence without held-out takes (DeepMimic's clips,
    one take each): test = max(min_test, round(length f)) frames (at most half), at the end of a
    long sequence, in the middle of one shorter than `short` frames (whose end is mostly standing
    still, like any other class's)."""
    test = min(max(min_test, int(round(length * test_fraction))), length // 2)
    if length < short:
        start = (length - test) // 2
        return start, start + test
    return length - test, length


def take_split_contents(data):
    """The content ids that have held-out takes (computed once per data set)."""
    if "_take_split" not in data:
        data["_take_split"] = {int(c) for c, h in zip(data["class_ids"], data["held_out"]) if h}
    return data["_take_split"]


def by_take(data, i):
    """True where sequence i is split by take: its content has held-out takes (most of
    Bandai-Namco's), so the whole take is either trained on or held out. False where its content
    has none (DeepMimic's single takes; the Bandai-Namco contents recorded once per style): such a
    sequence is split in time (`heldout_range`)."""
    return int(data["class_ids"][i]) in take_split_contents(data)


def regions(data, heldout, split_singles=True, test_fraction=0.3, min_test=24):
    """[(sequence, start, end)]: the training frames (heldout False) or the held-out frames
    (heldout True). A take split by take is whole on its side; a single take (DeepMimic) is split
    in time when `split_singles`, else all training."""
    out = []
    for i, s in enumerate(data["sequences"]):
        n = len(s)
        if by_take(data, i):
            if bool(data["held_out"][i]) == heldout:
                out.append((i, 0, n))
        elif not split_singles:
            if not heldout:
                out.append((i, 0, n))
        else:
            a, b = heldout_range(n, test_fraction, min_test)
            out += [(i, a, b)] if heldout else [(i, 0, a), (i, b, n)]
    return [r for r in out if r[2] - r[1] >= 10]


def balanced_weights(data, regs):
    """Sampling weights of the regions: every content (class) gets the same share, spread over its
    regions in proportion to their frames (the data has 40 minutes of some contents and 20 seconds
    of others)."""
    import collections
    frames = np.array([r[2] - r[1] for r in regs], dtype=np.float64)
    cls = [int(data["class_ids"][r[0]]) for r in regs]
    total = collections.Counter()
    for c, f in zip(cls, frames):
        total[c] += f
    w = np.array([f / total[c] for c, f in zip(cls, frames)])
    return w / w.sum()


def balanced_stats(data, regs, weights, floor=0.01):
    """The feature mean and standard deviation under the balanced sampling (every frame of region r
    weighted weights[r] / frames(r)), the standard deviation at least `floor`: the normalisation
    the denoiser trains in. The data set's own statistics weight every frame the same, so the
    contents with 40 minutes set them and the 20-second DeepMimic clips (flips, rolls) would
    sit up to 8 standard deviations out, where the noise schedule no longer fits them."""
    dim = data["sequences"][0].shape[1]
    total, s1, s2 = 0.0, np.zeros(dim), np.zeros(dim)
    for (i, a, b), w in zip(regs, weights):
        x = data["sequences"][i][a:b].astype(np.float64)
        k = w / (b - a)
        total += w
        s1 += k * x.sum(0)
        s2 += k * (x * x).sum(0)
    mean = s1 / total
    std = np.sqrt(np.maximum(s2 / total - mean * mean, 0.0))
    return mean.astype(np.float32), np.maximum(std, floor).astype(np.float32)


def model_stats(data):
    """The normalisation both networks use (the Rust side checks that they agree): the balanced
    statistics of every frame but the held-out takes."""
    regs = regions(data, False, split_singles=False)
    return balanced_stats(data, regs, balanced_weights(data, regs))


def heldout_windows(data, window=60, stride=10, take_stride=30, **split):
    """[(sequence, start, frames)]: crops of min(window, region) frames of every held-out region,
    every `stride` frames in a time-split single take, every `take_stride` in a held-out take."""
    out = []
    for i, a, b in regions(data, True, **split):
        n = min(window, b - a)
        step = take_stride if by_take(data, i) else stride
        out += [(i, start, n) for start in range(a, b - n + 1, step)]
    return out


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

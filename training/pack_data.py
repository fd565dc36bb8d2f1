"""Packs a training data set (`physdiff dataset --out DIR`) small enough to travel, and unpacks it.

    python3 training/pack_data.py pack DIR PACK.npz      # DIR as the Rust side wrote it
    python3 training/pack_data.py unpack PACK.npz DIR2   # a data set physdiff_data.load() reads

The features are the bulk (frames x 66 float32). Each column is quantised to 16 bits over its own
range, `q = round((x - lo) / step)`, `step = (hi - lo) / 65535`, so the error is at most
`step / 2` (about 1e-4 of the column's standard deviation on this data: far below the noise the
denoiser learns to remove). Within each sequence the frames are stored as differences from the
frame before (motion is smooth, so they are small), modulo 2^16 so that unpacking is exact, laid
out column by column, low bytes then high bytes (15 % smaller under LZMA than frame by frame),
and compressed with LZMA. A mirrored sequence (the data set's left-right mirror of the
sequence before it) whose features are a signed permutation of its original's, `x'[:, j] = s_j
x[:, p_j]` (left and right joints swapped, lateral components negated: the permutation is read
off the data, not assumed), travels as that rule, which halves the pack. Everything else
(meta.json, skeleton.json, the small arrays) travels unchanged. An unpacked set is another data set: its `hash` is its own, and `source_hash`
names the set it was packed from, which the trained model records.
"""

import json
import lzma
import pathlib
import shutil
import sys
import zipfile

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import physdiff_data  # noqa: E402

FORMAT = "physdiff-dataset-pack"
SMALL = [a for a in physdiff_data.ARRAYS if a != "features.npy"]
TEXT = ["meta.json", "skeleton.json"]


def quantise(features):
    """(q uint16 frames x dim, lo float64 dim, step float64 dim)."""
    x = features.astype(np.float64)
    lo, hi = x.min(0), x.max(0)
    step = np.where(hi > lo, (hi - lo) / 65535.0, 1.0)
    q = np.clip(np.rint((x - lo) / step), 0, 65535).astype(np.uint16)
    return q, lo, step


def delta(q, offsets, lengths):
    """Each sequence's first frame as it is, every later frame minus the one before, mod 2^16."""
    d = q.copy()
    for o, n in zip(offsets, lengths):
        d[o + 1:o + n] = q[o + 1:o + n] - q[o:o + n - 1]
    return d


def undelta(d, offsets, lengths):
    q = d.copy()
    for o, n in zip(offsets, lengths):
        q[o:o + n] = np.cumsum(d[o:o + n], axis=0, dtype=np.uint16)
    return q


MIRROR_TOLERANCE = 1e-4


def mirror_pairs(meta, sequences):
    """[(original, mirrored)]: each sequence that meta.json marks mirrored, after its original
    (the same clip, not mirrored, as long)."""
    seqs = meta.get("sequences", [])
    return [(i - 1, i) for i in range(1, len(seqs))
            if seqs[i].get("mirrored") and not seqs[i - 1].get("mirrored")
            and seqs[i].get("clip") == seqs[i - 1].get("clip")
            and len(sequences[i]) == len(sequences[i - 1])]


def mirror_rule(sequences, pairs, sample=200):
    """(perm, sign): for each column j of a mirror, the column p_j of its original and the sign
    s_j that fit (within MIRROR_TOLERANCE of the column's spread) in the most of up to `sample`
    pairs, the column itself with + first where several fit as often (a constant column); None
    without pairs. A pair marked mirrored that is no mirror only loses its vote."""
    if not pairs:
        return None
    dim = sequences[pairs[0][0]].shape[1]
    spread = np.maximum(np.concatenate([sequences[i] for i, _ in pairs[:sample]]).std(0), 1e-6)
    votes = np.zeros((2, dim, dim))  # [sign, mirror column, original column]
    for i, j in pairs[:sample]:
        a, b = sequences[i].astype(np.float64), sequences[j].astype(np.float64)
        for s, sgn in enumerate((1.0, -1.0)):
            err = np.abs(b[:, :, None] - sgn * a[:, None, :]).max(0) / spread[:, None]
            votes[s] += err <= MIRROR_TOLERANCE
    votes[0][np.diag_indices(dim)] += 0.5  # the tie-break: the column itself, unchanged
    best = votes.transpose(1, 0, 2).reshape(dim, -1).argmax(1)
    sign, perm = np.divmod(best, dim)
    return perm.astype(np.int64), np.where(sign == 0, 1.0, -1.0)


def mirrored_by_rule(sequences, pairs, rule):
    """mirror_of[j] = i where sequence j is sequence i under the rule (within MIRROR_TOLERANCE
    of its column's spread), else -1."""
    mirror_of = np.full(len(sequences), -1, np.int64)
    if rule is None:
        return mirror_of
    perm, sign = rule
    spread = np.maximum(np.concatenate(sequences).std(0), 1e-6)
    for i, j in pairs:
        err = np.abs(sequences[i][:, perm] * sign - sequences[j]) / spread
        if err.max() <= MIRROR_TOLERANCE:
            mirror_of[j] = i
    return mirror_of


def packed_offsets(lengths, kept):
    """Where each kept sequence starts among the kept frames (the mirrors left out)."""
    return np.concatenate([[0], np.cumsum(lengths[kept])[:-1]]).astype(np.int64)


def to_planes(d):
    """uint16 frames x dim -> bytes: column-major, every low byte, then every high byte."""
    cols = np.ascontiguousarray(d.T)
    return (cols & 0xFF).astype(np.uint8).tobytes() + (cols >> 8).astype(np.uint8).tobytes()


def from_planes(buf, dim):
    b = np.frombuffer(buf, np.uint8)
    half = len(b) // 2
    cols = b[:half].astype(np.uint16) | (b[half:].astype(np.uint16) << 8)
    return np.ascontiguousarray(cols.reshape(dim, -1).T)


def pack(directory, out):
    directory = pathlib.Path(directory)
    data = physdiff_data.load(directory)  # verifies the hash: only a whole data set is packed
    features, offsets, lengths = data["features"], data["offsets"], data["lengths"]
    pairs = mirror_pairs(data["meta"], data["sequences"])
    rule = mirror_rule(data["sequences"], pairs)
    mirror_of = mirrored_by_rule(data["sequences"], pairs, rule)
    keep = np.concatenate([np.arange(o, o + n) for o, n, m in zip(offsets, lengths, mirror_of) if m < 0])
    kept_offsets = packed_offsets(lengths, mirror_of < 0)
    q, lo, step = quantise(features[keep])
    stream = lzma.compress(to_planes(delta(q, kept_offsets, lengths[mirror_of < 0])),
                           preset=9 | lzma.PRESET_EXTREME)
    entries = {
        "format": np.frombuffer(FORMAT.encode(), np.uint8),
        "shape": np.array(features.shape, np.int64),
        "lo": lo, "step": step,
        "features_lzma": np.frombuffer(stream, np.uint8),
        "mirror_of": mirror_of,
    }
    if rule is not None:
        entries["mirror_perm"], entries["mirror_sign"] = rule
    for name in SMALL:
        if (directory / name).exists():
            entries["array:" + name] = np.load(directory / name)
    for name in TEXT:
        if (directory / name).exists():
            entries["text:" + name] = np.frombuffer(lzma.compress((directory / name).read_bytes()), np.uint8)
    out = pathlib.Path(out)
    tmp = out.with_name(out.name + ".tmp")
    with open(tmp, "wb") as f:
        np.savez(f, **entries)
    tmp.replace(out)
    err = float(np.max(np.abs(lo + q * step - features[keep].astype(np.float64)) / data["std"]))
    print(f"{out}: {out.stat().st_size / 2**20:.1f} MiB from {features.nbytes / 2**20:.1f} MiB of "
          f"features ({features.shape[0]} frames x {features.shape[1]}; {int((mirror_of >= 0).sum())} "
          f"of {len(mirror_of)} sequences as mirrors); worst error {err:.2e} std")


def unpack(pack_file, out_dir):
    z = np.load(pack_file)
    if "format" not in z or bytes(z["format"]).decode() != FORMAT:
        raise ValueError(f"{pack_file}: not a {FORMAT} file")
    final = pathlib.Path(out_dir)
    out = final.with_name(final.name + ".tmp")  # built here, then put in place whole
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    try:
        shape = tuple(int(s) for s in z["shape"])
        offsets, lengths, mirror_of = z["array:offsets.npy"], z["array:lengths.npy"], z["mirror_of"]
        kept = mirror_of < 0
        d = from_planes(lzma.decompress(bytes(z["features_lzma"])), shape[1])
        kept_offsets = packed_offsets(lengths, kept)
        x = z["lo"] + undelta(d, kept_offsets, lengths[kept]) * z["step"]
        features = np.empty(shape, np.float64)
        for o, n, ko in zip(offsets[kept], lengths[kept], kept_offsets):
            features[o:o + n] = x[ko:ko + n]
        for j in np.flatnonzero(~kept):
            i, o, n = mirror_of[j], offsets[j], lengths[j]
            features[o:o + n] = features[offsets[i]:offsets[i] + lengths[i]][:, z["mirror_perm"]] * z["mirror_sign"]
        np.save(out / "features.npy", features.astype(np.float32))
        for key in z.files:
            if key.startswith("array:"):
                np.save(out / key[6:], z[key])
        for key in z.files:
            if key.startswith("text:") and key != "text:meta.json":
                (out / key[5:]).write_bytes(lzma.decompress(bytes(z[key])))
        meta = json.loads(lzma.decompress(bytes(z["text:meta.json"])).decode())
        meta["source_hash"] = meta.get("source_hash", meta["hash"])
        meta["hash"] = physdiff_data.content_hash(out, meta["classes"], meta["codec_version"],
                                                  meta.get("styles"))
        (out / "meta.json").write_text(json.dumps(meta, indent=1))
        shutil.rmtree(final, ignore_errors=True)
        out.rename(final)
        out = final
    except BaseException:
        shutil.rmtree(out, ignore_errors=True)
        raise
    print(f"{out}: {shape[0]} frames x {shape[1]} unpacked (packed from {meta['source_hash'][:16]})")


def main():
    if len(sys.argv) != 4 or sys.argv[1] not in ("pack", "unpack"):
        print(__doc__)
        sys.exit(2)
    try:
        (pack if sys.argv[1] == "pack" else unpack)(sys.argv[2], sys.argv[3])
    except (OSError, ValueError, KeyError, lzma.LZMAError, zipfile.BadZipFile) as e:
        # One line, no traceback; nothing half-written (both write beside and rename).
        sys.exit(f"pack_data: error: {sys.argv[2]}: {e}")


if __name__ == "__main__":
    main()

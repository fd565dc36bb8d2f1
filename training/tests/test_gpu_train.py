"""The travelling data set and the prepared training run (training/pack_data.py,
training/gpu_train.sh), at a tiny size on the CPU: what a GPU session runs at once."""

import json
import pathlib
import subprocess
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE / "tests"))
import pack_data  # noqa: E402
import physdiff_data  # noqa: E402
from test_ddp import tiny_dataset  # noqa: E402


def test_differences_mod_2_16_come_back_exactly():
    rng = np.random.default_rng(3)
    q = rng.integers(0, 65536, (40, 5)).astype(np.uint16)  # wraps in both directions
    offsets, lengths = np.array([0, 7, 30]), np.array([7, 23, 10])
    d = pack_data.delta(q, offsets, lengths)
    assert np.array_equal(pack_data.undelta(d, offsets, lengths), q)
    assert np.array_equal(d[7], q[7]), "a sequence's first frame is stored as it is"


def test_a_packed_data_set_unpacks_to_the_same_frames_within_the_quantum(tmp_path):
    (tmp_path / "data").mkdir()
    tiny_dataset(tmp_path / "data", real=True)
    pack_data.pack(tmp_path / "data", tmp_path / "data.npz")
    pack_data.unpack(tmp_path / "data.npz", tmp_path / "back")
    a, b = physdiff_data.load(tmp_path / "data"), physdiff_data.load(tmp_path / "back")  # hashes hold
    x = np.concatenate(a["sequences"]).astype(np.float64)
    y = np.concatenate(b["sequences"]).astype(np.float64)
    step = (x.max(0) - x.min(0)) / 65535
    assert np.all(np.abs(x - y) <= step / 2 + 1e-6 * (1 + np.abs(x))), "more than half a quantum off"
    for key in ["class_ids", "style_ids", "held_out", "mean", "std"]:
        assert np.array_equal(a[key], b[key]), key
    assert (tmp_path / "back" / "skeleton.json").read_bytes() == (tmp_path / "data" / "skeleton.json").read_bytes()
    assert b["meta"]["source_hash"] == a["meta"]["hash"] != b["meta"]["hash"]
    # The contact labels (codec 2's last four numbers, 0 or 1) come back exactly.
    assert set(np.unique(x[:, 62:])) <= {0.0, 1.0}
    assert np.array_equal(x[:, 62:], y[:, 62:])


def test_the_prepared_run_trains_exports_and_leaves_what_comes_back(tmp_path):
    (tmp_path / "data").mkdir()
    tiny_dataset(tmp_path / "data", real=True)
    pack_data.pack(tmp_path / "data", tmp_path / "data.npz")
    out = tmp_path / "out"
    cmd = ["bash", str(HERE / "gpu_train.sh"), str(tmp_path / "data.npz"), str(out), "5",
           "--max-steps", "3", "--batch", "4", "--min-len", "10", "--max-len", "20", "--device", "cpu",
           "--threads", "1"]
    env = {"PATH": "/usr/bin:/bin", "WORK": str(tmp_path / "work"), "INIT": "none", "MEASURE": "0",
           "PYTHON": sys.executable}
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=900, env=env)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    names = {p.name for p in out.iterdir()}
    assert {"denoiser.onnx", "denoiser.json", "denoiser-train.log"} <= names, names
    # The resumable checkpoint of the shipped model's size, whole or (over 15 MiB) in parts.
    size = json.loads((HERE.parent / "assets/models/denoiser.json").read_text())["size"]
    parts = sorted(n for n in names if n.startswith(f"denoiser-{size}.pt"))
    assert parts in ([f"denoiser-{size}.pt"], [f"denoiser-{size}.pt.part{i:02}" for i in range(len(parts))]), names
    assert b"".join((out / n).read_bytes() for n in parts) == (tmp_path / "work" / "ck" / f"denoiser-{size}.pt").read_bytes()
    meta = json.loads((out / "denoiser.json").read_text())
    original = json.loads((tmp_path / "data" / "meta.json").read_text())
    assert meta["dataset_hash"] == original["hash"], "the model names the data set it was packed from"
    assert meta["feature_dim"] == 66
    assert all((out / n).stat().st_size < 16 << 20 for n in names), "a file too large to come back"


def test_mirrored_sequences_travel_as_the_rule_and_come_back(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    tiny_dataset(data, real=True)
    x = np.load(data / "features.npy")
    n = len(x) // 6
    # Sequence 1 is sequence 0 mirrored (left and right legs and arms swapped, lateral parts
    # negated); sequence 4 is marked mirrored but is not sequence 3's mirror: it travels whole.
    perm = np.arange(66)
    perm[22:42], perm[42:62], perm[62:64], perm[64:66] = range(42, 62), range(22, 42), range(64, 66), range(62, 64)
    sign = np.ones(66, np.float32)
    sign[[2, 3]] = -1
    sign[[c for c in range(22, 62) if c not in (28, 41, 48, 61) and (c - 22) % 20 in (2, 5, 9, 12, 15, 18)]] = -1
    x[n:2 * n] = x[:n][:, perm] * sign
    np.save(data / "features.npy", x)
    meta = json.loads((data / "meta.json").read_text())
    meta["sequences"] = [{"clip": f"c{i // 2 if i < 2 else i}", "mirrored": i in (1, 4)} for i in range(6)]
    meta["sequences"][4]["clip"] = meta["sequences"][3]["clip"]
    meta["hash"] = physdiff_data.content_hash(data, meta["classes"], meta["codec_version"], meta["styles"])
    (data / "meta.json").write_text(json.dumps(meta))
    pack_data.pack(data, tmp_path / "data.npz")
    z = np.load(tmp_path / "data.npz")
    assert list(z["mirror_of"]) == [-1, 0, -1, -1, -1, -1]
    pack_data.unpack(tmp_path / "data.npz", tmp_path / "back")
    y = np.load(tmp_path / "back" / "features.npy")
    step = (x.max(0) - x.min(0)) / 65535
    assert np.all(np.abs(x.astype(np.float64) - y) <= step[perm] / 2 + step / 2 + 1e-6 * (1 + np.abs(x)))


def test_bad_input_is_one_line_and_leaves_nothing(tmp_path):
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a pack at all")
    for args in (["unpack", str(junk), str(tmp_path / "out")],
                 ["pack", str(tmp_path / "no-such-dir"), str(tmp_path / "p.npz")]):
        done = subprocess.run([sys.executable, str(HERE / "pack_data.py"), *args],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode != 0
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("pack_data: error:"), done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["junk.npz"], "something was left behind"

"""train_denoiser.py under torchrun: two CPU processes (gloo) train a few steps on different
batches and end with the same weights, which differ from where they started (the gradients were
averaged across the processes, not skipped)."""

import json
import os
import shutil
import pathlib
import socket
import subprocess
import sys

import numpy as np
import torch

HERE = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(HERE))
from physdiff_data import ARRAYS, CODEC_VERSION, content_hash  # noqa: E402


def tiny_dataset(directory, feats=6, seqs=6, frames=50, real=False):
    """A data set in the physdiff layout: random features, two contents, two styles, one
    held-out take. `real`: the kinematics fixture's codec-2 frames instead (its three sequences
    twice, 66 features) with its skeleton tables, for the geometric losses."""
    rng = np.random.default_rng(0)
    features = rng.standard_normal((seqs * frames, feats)).astype(np.float32)
    if real:
        fixture = HERE / "tests" / "fixtures" / "kinematics"
        x = np.load(fixture / "fk_check.npz")["features"]
        frames, feats = x.shape[1], x.shape[2]
        features = np.concatenate([x, x])[:seqs].reshape(-1, feats)
        shutil.copy(fixture / "skeleton.json", directory / "skeleton.json")
    lengths = np.full(seqs, frames, dtype=np.int64)
    arrays = {
        "features.npy": features,
        "lengths.npy": lengths,
        "offsets.npy": np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64),
        "class_ids.npy": np.array([0, 0, 0, 1, 1, 1], dtype=np.int64),
        "mean.npy": np.zeros(feats, dtype=np.float32),
        "std.npy": np.ones(feats, dtype=np.float32),
        "style_ids.npy": np.array([0, 1, 0, 1, 0, 1], dtype=np.int64),
        "held_out.npy": np.array([False, False, True, False, False, False]),
    }
    for name in ARRAYS:
        np.save(directory / name, arrays[name])
    classes, styles = ["walk", "run"], ["happy", "sad"]
    meta = {"format": "physdiff-dataset", "codec_version": CODEC_VERSION, "feature_dim": feats,
            "feature_names": [f"f{i}" for i in range(feats)], "fps": 30.0, "classes": classes,
            "null_class_id": 2, "styles": styles, "null_style_id": 2,
            "hash": content_hash(directory, classes, CODEC_VERSION, styles)}
    (directory / "meta.json").write_text(json.dumps(meta))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_two_gloo_processes_end_with_identical_weights(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    tiny_dataset(data)
    weights = tmp_path / "weights"
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node", "2", "--master_addr", "127.0.0.1",
           "--master_port", str(free_port()), str(HERE / "train_denoiser.py"), "--data", str(data),
           "--out", str(tmp_path / "out"), "--checkpoints", str(tmp_path / "ck"), "--size", "small",
           "--max-steps", "4", "--batch", "4", "--min-len", "10", "--max-len", "20", "--threads", "1",
           "--device", "cpu", "--no-export", "--lambda-pos", "0", "--lambda-vel", "0", "--lambda-fc", "0", "--dump-weights", str(weights)]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    assert done.returncode == 0, done.stderr[-4000:]
    a = torch.load(weights / "rank0.pt")
    b = torch.load(weights / "rank1.pt")
    assert a.keys() == b.keys()
    for k in a:
        assert torch.equal(a[k], b[k]), f"{k} differs between the ranks"
    # Training moved the weights: the initial ones (same seed) are not the final ones.
    sys.path.insert(0, str(HERE))
    from model import Denoiser
    from train_denoiser import SIZES
    torch.manual_seed(0)
    start = Denoiser(6, 2, 2, **SIZES["small"]).state_dict()
    assert any(not torch.equal(start[k], a[k]) for k in a), "the weights did not change"
    log = (tmp_path / "out" / "denoiser-train.log").read_text()
    assert "2 process(es)" in log, log

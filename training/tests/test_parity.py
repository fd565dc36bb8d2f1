"""ONNX (Python onnxruntime) vs PyTorch on fixed inputs, for the denoiser and the evaluator.

    training/.venv/bin/python -m pytest training/tests

The PyTorch outputs are the shared test vectors in tests/fixtures/ (written by
export_testvector.py from the training checkpoints); when a checkpoint is present under
training/checkpoints/, PyTorch is also run live on the same input and must agree with the vector.
"""

import json
import pathlib
import sys

import numpy as np
import onnxruntime as ort
import pytest
import torch

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "training"))
from model import Denoiser, Evaluator  # noqa: E402

TOL = 1e-4


def load(name):
    return json.loads((ROOT / "tests" / "fixtures" / f"{name}_vector.json").read_text())


def session(name):
    return ort.InferenceSession(str(ROOT / "assets" / "models" / f"{name}.onnx"), providers=["CPUExecutionProvider"])


def meta(name):
    return json.loads((ROOT / "assets" / "models" / f"{name}.json").read_text())


def test_denoiser_onnx_matches_torch():
    v = load("denoiser")
    b, length, f = v["shape"]
    x = np.array(v["x"], dtype=np.float32).reshape(b, length, f)
    t = np.array(v["t"], dtype=np.int64)
    c = np.array(v["c"], dtype=np.int64)
    s = np.array(v["s"], dtype=np.int64)
    mask = np.ones((b, length), dtype=np.float32)
    (y,) = session("denoiser").run(None, {"x": x, "t": t, "c": c, "s": s, "mask": mask})
    want = np.array(v["x0"], dtype=np.float32).reshape(b, length, f)
    assert np.abs(y - want).max() < TOL
    m = meta("denoiser")
    ck = ROOT / "training" / "checkpoints" / f"denoiser-{m['size']}.pt"
    if ck.exists():
        model = Denoiser(m["feature_dim"], len(m["classes"]), len(m["styles"]), **m["model"])
        model.load_state_dict(torch.load(ck, weights_only=False)["model"])
        model.eval()
        with torch.no_grad():
            live = model(*(torch.from_numpy(a) for a in (x, t, c, s, mask))).numpy()
        assert np.abs(live - y).max() < TOL


def test_evaluator_onnx_matches_torch():
    v = load("evaluator")
    b, length, f = v["shape"]
    x = np.array(v["x"], dtype=np.float32).reshape(b, length, f)
    mask = np.array(v["mask"], dtype=np.float32).reshape(b, length)
    logits, embed, style = session("evaluator").run(None, {"x": x, "mask": mask})
    assert np.abs(logits - np.array(v["logits"], dtype=np.float32).reshape(logits.shape)).max() < TOL
    assert np.abs(embed - np.array(v["embed"], dtype=np.float32).reshape(embed.shape)).max() < TOL
    assert np.abs(style - np.array(v["style_logits"], dtype=np.float32).reshape(style.shape)).max() < TOL
    ck = ROOT / "training" / "checkpoints" / "evaluator.pt"
    if ck.exists():
        m = meta("evaluator")
        model = Evaluator(m["feature_dim"], len(m["classes"]), len(m["styles"]), **m["model"])
        model.load_state_dict(torch.load(ck, weights_only=False)["model"])
        model.eval()
        with torch.no_grad():
            live_logits, _, _ = model(torch.from_numpy(x), torch.from_numpy(mask))
        assert np.abs(live_logits.numpy() - logits).max() < TOL


@pytest.mark.parametrize("length", [30, 97, 180])
def test_denoiser_takes_any_length_and_batch(length):
    m = meta("denoiser")
    rng = np.random.default_rng(length)
    x = rng.standard_normal((3, length, m["feature_dim"])).astype(np.float32)
    (y,) = session("denoiser").run(None, {"x": x, "t": np.array([5, 500, 999]), "c": np.array([0, 3, m["null_class_id"]]),
                                          "s": np.array([m["null_style_id"], 2, m["null_style_id"]]),
                                          "mask": np.ones((3, length), dtype=np.float32)})
    assert y.shape == x.shape and np.isfinite(y).all()

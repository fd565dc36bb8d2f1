"""tools/checkpoint_from_onnx.py: the weights read back from an exported ONNX file are the
exported model's, bit for bit, and the checkpoint resumes training (train_denoiser.py reads it)."""

import json
import pathlib
import subprocess
import sys

import torch

HERE = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE / "tests"))
from model import Denoiser  # noqa: E402
from test_ddp import tiny_dataset  # noqa: E402
from train_denoiser import SIZES, export, widened  # noqa: E402


def test_weights_come_back_from_the_onnx_file_and_resume(tmp_path):
    feats, classes, styles = 6, 2, 2  # the tiny data set's
    cfg = SIZES["small"]
    torch.manual_seed(7)
    model = Denoiser(feats, classes, styles, **cfg).eval()
    # Weights as a trained model has them, all different: the exporter shares initializers of
    # equal values (a fresh model's layer norms are all ones), which the tool cannot tell apart.
    with torch.no_grad():
        for p in model.parameters():
            p.normal_(0.0, 0.05)
    export(model, feats, classes, styles, tmp_path / "denoiser.onnx")
    meta = {"model": cfg, "feature_dim": feats, "classes": ["walk", "run"], "styles": ["happy", "sad"],
            "size": "small", "training": {"steps": 11, "minutes_trained": 2.0, "final_loss": 0.5,
                                          "snapshot_minutes": 1.0}}
    (tmp_path / "denoiser.json").write_text(json.dumps(meta))
    ck = tmp_path / "ck" / "denoiser-small.pt"
    done = subprocess.run([sys.executable, str(HERE / "tools" / "checkpoint_from_onnx.py"), "--onnx",
                           str(tmp_path / "denoiser.onnx"), "--meta", str(tmp_path / "denoiser.json"),
                           "--out", str(ck)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-4000:]
    state = torch.load(ck, weights_only=False)
    want = model.state_dict()
    assert state["model"].keys() == want.keys()
    for k, v in want.items():
        assert torch.equal(state["model"][k], v), k
        assert torch.equal(state["ema"][k], v), k
    assert state["step"] == 11 and state["snapshots"] == 2
    # A wrong model size is refused, and nothing is written.
    bad = dict(meta, model=SIZES["medium"])
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    refused = subprocess.run([sys.executable, str(HERE / "tools" / "checkpoint_from_onnx.py"), "--onnx",
                              str(tmp_path / "denoiser.onnx"), "--meta", str(tmp_path / "bad.json"),
                              "--out", str(tmp_path / "bad.pt")], capture_output=True, text=True, timeout=600)
    assert refused.returncode != 0 and not (tmp_path / "bad.pt").exists()
    # train_denoiser.py resumes from it.
    (tmp_path / "data").mkdir()
    tiny_dataset(tmp_path / "data")
    cmd = [sys.executable, str(HERE / "train_denoiser.py"), "--data", str(tmp_path / "data"),
           "--out", str(tmp_path / "out"), "--checkpoints", str(ck.parent), "--size", "small",
           "--max-steps", "13", "--batch", "4", "--min-len", "10", "--max-len", "20",
           "--threads", "1", "--device", "cpu", "--no-export", "--ema", "0.5",
           "--lambda-pos", "0", "--lambda-vel", "0", "--lambda-fc", "0"]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-4000:]
    assert torch.load(ck, weights_only=False)["step"] == 13


def test_a_widened_model_starts_as_the_narrower_one():
    """--init-from a codec-1 model (fewer features): the widened model gives the old model's
    output on the old features, and zeros on the new ones, whatever the new inputs hold."""
    torch.manual_seed(3)
    cfg = SIZES["small"]
    old = Denoiser(6, 2, 2, **cfg).eval()
    new = Denoiser(8, 2, 2, **cfg).eval()
    new.load_state_dict(widened(old.state_dict(), new.state_dict()))
    x = torch.randn(2, 9, 6)
    t, c, s, mask = torch.tensor([3, 700]), torch.tensor([0, 2]), torch.tensor([1, 2]), torch.ones(2, 9)
    wide = torch.cat([x, torch.randn(2, 9, 2)], -1)
    with torch.no_grad():
        a, b = old(x, t, c, s, mask), new(wide, t, c, s, mask)
    assert torch.allclose(a, b[..., :6], atol=1e-6)
    assert torch.equal(b[..., 6:], torch.zeros_like(b[..., 6:]))

"""train_denoiser.py --ema: the checkpoint keeps an exponential moving average of the weights
beside them, e <- d e + (1 - d) w after every step, and a resumed run carries it on (the run
also decays its learning rate, --lr-final, and trains with the geometric losses on real codec-2
frames, which must not break the loop)."""

import pathlib
import subprocess
import sys

import torch

HERE = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(HERE / "tests"))
from test_ddp import tiny_dataset  # noqa: E402


def run(tmp_path, steps):
    cmd = [sys.executable, str(HERE / "train_denoiser.py"), "--data", str(tmp_path / "data"),
           "--out", str(tmp_path / "out"), "--checkpoints", str(tmp_path / "ck"), "--size", "small",
           "--max-steps", str(steps), "--batch", "4", "--min-len", "10", "--max-len", "20",
           "--threads", "1", "--device", "cpu", "--no-export", "--ema", "0.5", "--lr-final", "1e-5"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-4000:]
    return torch.load(tmp_path / "ck" / "denoiser-small.pt", weights_only=False)


def test_ema_is_kept_resumed_and_differs_from_the_weights(tmp_path):
    (tmp_path / "data").mkdir()
    tiny_dataset(tmp_path / "data", real=True)
    first = run(tmp_path, 3)
    assert first["step"] == 3 and "ema" in first
    w, e = first["model"], first["ema"]
    assert w.keys() == e.keys()
    floats = [k for k in w if w[k].dtype.is_floating_point]
    assert any(not torch.equal(w[k], e[k]) for k in floats), "the average is the weights"
    second = run(tmp_path, 5)
    assert second["step"] == 5
    # Resumed: the average moved on from the first run's, and stays between old and new weights
    # in the sense that it is not equal to either.
    assert any(not torch.equal(e[k], second["ema"][k]) for k in floats)
    assert any(not torch.equal(second["model"][k], second["ema"][k]) for k in floats)
    log = (tmp_path / "out" / "denoiser-train.log").read_text()
    assert "resumed at step 3" in log, log


def test_the_geometric_terms_can_be_kept_to_low_noise():
    sys.path.insert(0, str(HERE))
    from train_denoiser import geometric_weight
    abar = torch.linspace(1.0, 0.0, 1000)
    t = torch.tensor([0, 299, 300, 999])
    w = geometric_weight(abar, t, 300)
    assert torch.equal(w[2:], torch.zeros(2)) and torch.allclose(w[:2], abar[t[:2]])
    assert torch.equal(geometric_weight(abar, t, 1000), abar[t])

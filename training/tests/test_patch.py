"""The denoiser over tokens of several frames (`patch` > 1, sizes `patch4` and `patch4-fade`): a
window gives the same x0 alone as padded in a batch beside a longer one, whatever its length modulo
the patch, its ONNX export (the Rust sampler's interface) agrees with PyTorch at such lengths, and
the cross-fade leaves no jump where one token's frames end."""

import pathlib
import sys

import numpy as np
import onnxruntime as ort
import pytest
import torch

HERE = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(HERE))
from model import Denoiser  # noqa: E402
from train_denoiser import SIZES, export  # noqa: E402


def tiny(seed=3, size="patch4"):
    torch.manual_seed(seed)
    cfg = dict(SIZES[size], d_model=32, ff=64, layers=2)
    return Denoiser(6, 2, 2, **cfg).eval()


@pytest.mark.parametrize("size", ["patch4", "patch4-fade"])
def test_a_window_is_the_same_alone_and_padded_in_a_batch(size):
    model = tiny(size=size)
    x = torch.randn(2, 41, 6)
    t, c, s = torch.tensor([10, 700]), torch.tensor([0, 2]), torch.tensor([1, 2])
    mask = torch.ones(2, 41)
    mask[0, 30:] = 0.0  # the first item is 30 frames long: 7.5 tokens
    x[0, 30:] = 1e3  # what a caller leaves in padding must not matter
    with torch.no_grad():
        both = model(x, t, c, s, mask)
        alone = model(x[:1, :30], t[:1], c[:1], s[:1], torch.ones(1, 30))
    assert both.shape == x.shape
    assert (both[0, :30] - alone[0]).abs().max() < 1e-5


def test_the_fade_leaves_no_jump_at_a_token_boundary():
    """Tokens that predict constant but different frames: without the fade a block is its token's
    constant (a jump of the whole difference at each boundary); with it every step between frames
    is at most 1/p of the difference between neighbouring tokens."""
    from model import cross_faded
    n, p = 5, 4
    level = torch.arange(n, dtype=torch.float32) * 4.0
    out = level[None, :, None, None, None].expand(1, n, 2, p, 1).clone()
    frames = cross_faded(out, torch.ones(1, n)).reshape(-1)
    steps = frames[1:] - frames[:-1]
    assert steps.abs().max() <= 4.0 / p + 1e-6
    assert frames[0] > level[0] and frames[-1] == level[-1]


@pytest.mark.parametrize("size", ["patch4", "patch4-fade"])
def test_the_onnx_export_agrees_at_lengths_off_the_patch(tmp_path, size):
    model = tiny(5, size)
    export(model, 6, 2, 2, tmp_path / "denoiser.onnx")
    sess = ort.InferenceSession(str(tmp_path / "denoiser.onnx"), providers=["CPUExecutionProvider"])
    for length in (30, 33, 121):
        x = torch.randn(1, length, 6)
        args = (x, torch.tensor([400]), torch.tensor([1]), torch.tensor([0]), torch.ones(1, length))
        with torch.no_grad():
            want = model(*args).numpy()
        (got,) = sess.run(None, dict(zip(["x", "t", "c", "s", "mask"], (a.numpy() for a in args))))
        assert got.shape == (1, length, 6)
        assert np.abs(got - want).max() < 1e-4

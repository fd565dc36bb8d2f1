"""The PyTorch kinematics (kinematics.py) against the Rust FK of the data set's frames: every joint
and sole point within 0.1 mm, on the committed fixture (`tools/kinematics_fixture.py`) and, with
`PHYSDIFF_DATA` set to a data set that `physdiff dataset` wrote, on its own FK check. The geometric
losses (losses.py): positions and velocities zero on the target, the contact loss the data's own
creep, gradients finite and flowing to the features that move a
standing foot."""

import json
import os
import pathlib
import sys

import numpy as np
import pytest
import torch

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from kinematics import Skeleton  # noqa: E402
from losses import geometric_losses  # noqa: E402

FIXTURE = HERE / "fixtures" / "kinematics"


def fixture():
    f = np.load(FIXTURE / "fk_check.npz")
    return Skeleton.load(FIXTURE), torch.from_numpy(f["features"]), f["positions"], float(f["fps"])


def test_fk_equals_the_rust_fk_on_the_fixture():
    skeleton, x, want, fps = fixture()
    got = skeleton.positions(x, fps).numpy()
    assert got.shape == want.shape
    worst = float(np.abs(got - want).max())
    assert worst < 1e-4, f"{worst * 1000:.4f} mm"


@pytest.mark.skipif("PHYSDIFF_DATA" not in os.environ, reason="set PHYSDIFF_DATA to a data set")
def test_fk_equals_the_rust_fk_on_the_data_set():
    d = pathlib.Path(os.environ["PHYSDIFF_DATA"])
    skeleton = Skeleton.load(d)
    check = json.loads((d / "fk_check.json").read_text())
    want = np.load(d / "fk_check.npy")
    features = np.load(d / "features.npy", mmap_mode="r")
    offsets = np.load(d / "offsets.npy")
    fps = json.loads((d / "meta.json").read_text())["fps"]
    n = check["frames"]
    x = torch.from_numpy(np.stack([np.asarray(features[offsets[i]:offsets[i] + n]) for i in check["sequences"]]))
    worst = float(np.abs(skeleton.positions(x, fps).numpy() - want).max())
    assert worst < 1e-4, f"{worst * 1000:.4f} mm"


def test_losses_vanish_on_the_target_and_their_gradients_flow():
    skeleton, x, _, fps = fixture()
    mean = torch.zeros(x.shape[-1])
    std = torch.ones(x.shape[-1])
    mask = torch.ones(x.shape[:2])
    l_pos, l_vel, l_fc = geometric_losses(skeleton, x.clone(), x, mask, mean, std, fps)
    assert float(l_pos) < 1e-10 and float(l_vel) < 1e-10, (l_pos, l_vel)
    # The data's own standing feet creep a little (a few mm a frame): (0.1 m/s)^2 or so.
    assert float(l_fc) < 0.05, l_fc
    # Push the root forward 1 m/s more than the target: the standing feet now slide.
    pred = x.clone().requires_grad_(True)
    shifted = pred + torch.nn.functional.one_hot(torch.tensor(1), x.shape[-1]).float()
    l_pos, l_vel, l_fc = geometric_losses(skeleton, shifted, x, mask, mean, std, fps,
                                          weight=torch.tensor([1.0, 0.5, 0.0]))
    assert float(l_fc) > 0.1 and float(l_vel) > 0.1 and float(l_pos) > 0.01
    (l_pos + l_vel + l_fc).backward()
    g = pred.grad
    assert torch.isfinite(g).all()
    assert g[0, :, 1].abs().sum() > 0, "no gradient on the root's forward velocity"
    assert g[2].abs().sum() == 0, "an item of weight 0 got a gradient"
    # A padded frame gets none.
    pred.grad = None
    mask[:, 50:] = 0
    l_pos, l_vel, l_fc = geometric_losses(skeleton, pred + 0.1, x, mask, mean, std, fps)
    (l_pos + l_vel + l_fc).backward()
    assert pred.grad[:, 51:].abs().sum() == 0

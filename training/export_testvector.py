"""Writes a shared test vector for the Rust side: a fixed input to a trained network and the
output that PyTorch computes for it. The Rust tests run the ONNX export through ONNX Runtime on the
same input and compare.

    training/.venv/bin/python training/export_testvector.py --checkpoint training/checkpoints/denoiser.pt \\
        --meta assets/models/denoiser.json --out tests/fixtures/denoiser_vector.json
    training/.venv/bin/python training/export_testvector.py --evaluator \\
        --checkpoint training/checkpoints/evaluator.pt \\
        --meta assets/models/evaluator.json --out tests/fixtures/evaluator_vector.json
"""

import argparse
import json
import pathlib
import sys

import numpy as np
import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from model import Denoiser, Evaluator  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--meta", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--evaluator", action="store_true", help="the evaluator instead of the denoiser")
    args = ap.parse_args()
    meta = json.loads(pathlib.Path(args.meta).read_text())
    if args.evaluator:
        return evaluator_vector(args, meta)
    styles = len(meta.get("styles", []))
    model = Denoiser(meta["feature_dim"], len(meta["classes"]), styles, **meta["model"])
    state = torch.load(args.checkpoint, weights_only=False)
    # The exported ONNX holds the EMA weights when training kept them (train_denoiser.py --ema).
    model.load_state_dict(state["ema"] if isinstance(state.get("ema"), dict) else state["model"])
    model.eval()
    rng = np.random.default_rng(1234)
    # 10 frames: not a whole number of a patched model's 4-frame tokens, so that the padding and
    # the last block's fade are checked too.
    b, length, f = 2, 10, meta["feature_dim"]
    x = rng.standard_normal((b, length, f)).astype(np.float32)
    t = np.array([999, 10], dtype=np.int64)
    c = np.array([meta["classes"].index("walk"), meta["null_class_id"]], dtype=np.int64)
    # The first item asks for a style (the first one), the second is the unconditional pass.
    s = np.array([0, meta["null_style_id"]], dtype=np.int64)
    mask = np.ones((b, length), dtype=np.float32)
    with torch.no_grad():
        y = model(torch.from_numpy(x), torch.from_numpy(t), torch.from_numpy(c), torch.from_numpy(s),
                  torch.from_numpy(mask)).numpy()
    out = {"shape": [b, length, f], "x": x.ravel().tolist(), "t": t.tolist(), "c": c.tolist(), "s": s.tolist(),
           "x0": y.ravel().tolist()}
    pathlib.Path(args.out).write_text(json.dumps(out))
    print(f"wrote {args.out}")


def evaluator_vector(args, meta):
    model = Evaluator(meta["feature_dim"], len(meta["classes"]), len(meta.get("styles", [])), **meta["model"])
    model.load_state_dict(torch.load(args.checkpoint, weights_only=False)["model"])
    model.eval()
    rng = np.random.default_rng(4321)
    b, length, f = 2, 12, meta["feature_dim"]
    x = rng.standard_normal((b, length, f)).astype(np.float32)
    mask = np.ones((b, length), dtype=np.float32)
    mask[1, 9:] = 0.0  # the second window is 9 frames, padded to 12
    with torch.no_grad():
        logits, embed, style_logits = model(torch.from_numpy(x), torch.from_numpy(mask))
    out = {"shape": [b, length, f], "x": x.ravel().tolist(), "mask": mask.ravel().tolist(),
           "logits": logits.numpy().ravel().tolist(), "embed": embed.numpy().ravel().tolist(),
           "style_logits": style_logits.numpy().ravel().tolist()}
    pathlib.Path(args.out).write_text(json.dumps(out))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

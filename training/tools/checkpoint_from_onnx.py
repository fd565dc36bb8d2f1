"""Rebuild a resumable denoiser checkpoint from the shipped ONNX file, for when the training
checkpoint is gone (the machine that trained it was lost) and training must go on.

The dynamo exporter keeps most weights under their PyTorch names; the weights it pre-transposes
for MatMul (`inp`, each layer's `in_proj`, `linear1`, `linear2`, and `out.1`) become anonymous
`val_N` initializers, in the order the graph uses them. They are matched to the model's weights
by that order and shape, and the result is checked: the rebuilt PyTorch model must give the ONNX
file's output (ONNX Runtime) on random input to 1e-4, or nothing is written.

The checkpoint has the weights as both the model and its EMA (the ONNX holds the EMA), a fresh
optimiser state, and the step count and training minutes of the ONNX's metadata, so that
`train_denoiser.py --minutes M` resumes from there (M counts the time before, as always).

    python training/tools/checkpoint_from_onnx.py --onnx assets/models/denoiser.onnx \
        --meta assets/models/denoiser.json --out training/checkpoints/denoiser-small.pt
"""

import argparse
import json
import pathlib
import sys

import numpy as np
import onnx
import onnxruntime
import torch
from onnx import numpy_helper

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
from model import Denoiser  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--onnx", required=True)
    ap.add_argument("--meta", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--lr", type=float, default=2e-4, help="the optimiser's learning rate, which a resumed run keeps unless it sets --lr-final")
    args = ap.parse_args()
    meta = json.loads(pathlib.Path(args.meta).read_text())
    cfg = meta["model"]
    feats, classes, styles = meta["feature_dim"], len(meta["classes"]), len(meta["styles"])
    model = Denoiser(feats, classes, styles, **cfg)
    graph = onnx.load(args.onnx).graph
    inits = {i.name: numpy_helper.to_array(i) for i in graph.initializer}
    state = model.state_dict()
    named = {k: v for k, v in inits.items() if k in state}
    missing = [k for k in state if k not in named]
    anonymous = [(k, v) for k, v in inits.items() if k.startswith("val_") and v.ndim == 2]
    if len(missing) != len(anonymous):
        sys.exit(f"checkpoint_from_onnx: {len(missing)} weights without a name but {len(anonymous)} anonymous matrices "
                 "(the exporter shares initializers of equal values, as in an untrained model: those cannot be told apart)")
    rebuilt = {}
    for key, (name, value) in zip(missing, anonymous):
        want = tuple(state[key].shape)
        if value.T.shape != want:
            sys.exit(f"checkpoint_from_onnx: {key} {want} does not match {name} {value.shape} transposed")
        rebuilt[key] = torch.from_numpy(np.ascontiguousarray(value.T))
    for key, value in named.items():
        if tuple(value.shape) != tuple(state[key].shape):
            sys.exit(f"checkpoint_from_onnx: {key} has shape {value.shape} in the ONNX file, {tuple(state[key].shape)} in the model")
        rebuilt[key] = torch.from_numpy(np.array(value))
    model.load_state_dict(rebuilt)
    model.eval()
    # The check: the same output as the ONNX file.
    rng = np.random.default_rng(0)
    b, length = 3, 47
    x = rng.standard_normal((b, length, feats)).astype(np.float32)
    t = np.array([5, 400, 999], dtype=np.int64)
    c = np.array([0, classes, classes - 1], dtype=np.int64)
    s = np.array([styles, 0, styles - 1], dtype=np.int64)
    mask = np.ones((b, length), dtype=np.float32)
    mask[2, 40:] = 0
    ort = onnxruntime.InferenceSession(args.onnx, providers=["CPUExecutionProvider"])
    want = ort.run(None, {"x": x, "t": t, "c": c, "s": s, "mask": mask})[0]
    with torch.no_grad():
        got = model(*(torch.from_numpy(v) for v in (x, t, c, s, mask))).numpy()
    worst = float(np.abs(got - want)[mask.astype(bool)].max())
    if not worst < 1e-4:
        sys.exit(f"checkpoint_from_onnx: the rebuilt model differs from the ONNX file by {worst}")
    training = meta["training"]
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=0.01)
    weights = {k: v.clone() for k, v in model.state_dict().items()}
    snapshot_minutes = training.get("snapshot_minutes") or 0.0
    minutes = float(training["minutes_trained"])
    ck = {
        "model": weights,
        "opt": opt.state_dict(),
        "step": int(training["steps"]),
        "losses": [float(training["final_loss"])],
        "elapsed": minutes * 60.0,
        "snapshots": int(minutes // snapshot_minutes) if snapshot_minutes > 0 else 0,
        "size": meta["size"],
        "config": cfg,
        "ema": {k: v.clone() for k, v in weights.items()},
    }
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    torch.save(ck, tmp)
    tmp.replace(out)
    print(f"{out}: step {ck['step']}, {minutes} min, worst difference to the ONNX file {worst:.2e}")


if __name__ == "__main__":
    main()

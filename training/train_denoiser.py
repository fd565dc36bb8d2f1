"""Trains the denoiser on `physdiff dataset --out DIR` and exports it to ONNX.

    cargo run --release -- dataset --out /tmp/physdiff-data
    training/.venv/bin/python training/train_denoiser.py --data /tmp/physdiff-data --out assets/models

Writes DIR/denoiser.onnx (one self-contained file, dynamic batch and length), DIR/denoiser.json
(metadata: codec version, feature mean/std, classes, fps, length range, configuration, data-set
hash, losses) and DIR/denoiser-train.log; checkpoints to --checkpoints every few minutes, and
resumes from the newest one there.
"""

import argparse
import json
import pathlib
import sys
import time

import numpy as np
import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from model import Denoiser, cosine_alpha_bar  # noqa: E402
from physdiff_data import load  # noqa: E402


def windows(data, rng, batch, min_len, max_len):
    """A batch of random crops: (x0 normalised (B, max_len, F), mask (B, max_len), class (B,))."""
    seqs = data["sequences"]
    weights = np.array([len(s) for s in seqs], dtype=np.float64)
    weights /= weights.sum()
    feats = seqs[0].shape[1]
    x = np.zeros((batch, max_len, feats), dtype=np.float32)
    mask = np.zeros((batch, max_len), dtype=np.float32)
    cls = np.zeros(batch, dtype=np.int64)
    for b in range(batch):
        i = rng.choice(len(seqs), p=weights)
        s = seqs[i]
        length = int(min(len(s), rng.integers(min_len, max_len + 1)))
        start = int(rng.integers(0, len(s) - length + 1))
        x[b, :length] = (s[start:start + length] - data["mean"]) / data["std"]
        mask[b, :length] = 1.0
        cls[b] = data["class_ids"][i]
    return torch.from_numpy(x), torch.from_numpy(mask), torch.from_numpy(cls)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--checkpoints", default="training/checkpoints")
    ap.add_argument("--minutes", type=float, default=40.0)
    ap.add_argument("--max-steps", type=int, default=100000)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--min-len", type=int, default=30)
    ap.add_argument("--max-len", type=int, default=120)
    ap.add_argument("--lr", type=float, default=2e-4)
    ap.add_argument("--cond-drop", type=float, default=0.1)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    data = load(args.data)
    feats = data["sequences"][0].shape[1]
    classes = len(data["classes"])
    cfg = dict(d_model=192, layers=4, heads=4, ff=768, dropout=0.1)
    model = Denoiser(feats, classes, **cfg)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=0.01)
    abar = cosine_alpha_bar(1000).float()
    ckdir = pathlib.Path(args.checkpoints)
    ckdir.mkdir(parents=True, exist_ok=True)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log = open(out / "denoiser-train.log", "a")
    step, losses = 0, []
    ck = ckdir / "denoiser.pt"
    if ck.exists():
        state = torch.load(ck, weights_only=False)
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["opt"])
        step, losses = state["step"], state["losses"]
        rng = np.random.default_rng(args.seed + step)
        print(f"resumed at step {step}", file=log, flush=True)
    params = sum(p.numel() for p in model.parameters())
    print(f"denoiser: {params} parameters, {feats} features, {classes} classes + null; config {cfg}; args {vars(args)}",
          file=log, flush=True)
    start, last_ck = time.time(), time.time()
    model.train()
    while step < args.max_steps and time.time() - start < args.minutes * 60:
        x0, mask, cls = windows(data, rng, args.batch, args.min_len, args.max_len)
        drop = torch.from_numpy(rng.random(args.batch) < args.cond_drop)
        cls = torch.where(drop, torch.full_like(cls, classes), cls)
        t = torch.from_numpy(rng.integers(0, 1000, args.batch))
        a = abar[t][:, None, None]
        eps = torch.randn_like(x0)
        xt = a.sqrt() * x0 + (1 - a).sqrt() * eps
        pred = model(xt, t, cls, mask)
        err = ((pred - x0) ** 2).mean(-1)
        loss = (err * mask).sum() / mask.sum()
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        step += 1
        losses.append(float(loss))
        if step % 50 == 0:
            print(f"step {step} loss {np.mean(losses[-50:]):.4f} elapsed {time.time() - start:.0f}s", file=log, flush=True)
        if time.time() - last_ck > 180:
            torch.save({"model": model.state_dict(), "opt": opt.state_dict(), "step": step, "losses": losses}, ck)
            last_ck = time.time()
    torch.save({"model": model.state_dict(), "opt": opt.state_dict(), "step": step, "losses": losses}, ck)
    model.eval()
    export(model, feats, classes, out / "denoiser.onnx")
    meta = {
        "format": "physdiff-denoiser",
        "codec_version": data["meta"]["codec_version"],
        "dataset_hash": data["meta"]["hash"],
        "fps": data["fps"],
        "feature_dim": feats,
        "feature_mean": data["mean"].tolist(),
        "feature_std": data["std"].tolist(),
        "classes": data["classes"],
        "null_class_id": data["null_class_id"],
        "length_range": [args.min_len, args.max_len],
        "prediction": "x0",
        "noise": {"schedule": "cosine", "training_steps": 1000, "form": "variance-preserving"},
        "inputs": {"x": "float32 (B, L, F) noised normalised features", "t": "int64 (B,)",
                   "c": "int64 (B,)", "mask": "float32 (B, L), 1 = frame"},
        "model": cfg,
        "parameters": params,
        "training": {**vars(args), "steps": step, "final_loss": float(np.mean(losses[-200:]))},
    }
    (out / "denoiser.json").write_text(json.dumps(meta, indent=1))
    print(f"done: {step} steps, loss {meta['training']['final_loss']:.4f}", file=log, flush=True)


def export(model, feats, classes, path):
    b, length = torch.export.Dim("batch", min=1, max=1024), torch.export.Dim("length", min=2, max=600)
    x = torch.zeros(2, 60, feats)
    t = torch.tensor([10, 500])
    c = torch.tensor([0, classes])
    mask = torch.ones(2, 60)
    tmp = path.with_suffix(".onnx.tmp")
    torch.onnx.export(model, (x, t, c, mask), str(tmp), dynamo=True, external_data=False,
                      input_names=["x", "t", "c", "mask"], output_names=["x0"],
                      dynamic_shapes={"x": {0: b, 1: length}, "t": {0: b}, "c": {0: b}, "mask": {0: b, 1: length}})
    tmp.replace(path)


if __name__ == "__main__":
    main()

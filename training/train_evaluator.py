"""Trains the evaluator (action classifier; its penultimate layer gives FID and diversity features)
on `physdiff dataset --out DIR` and exports it to ONNX.

    training/.venv/bin/python training/train_evaluator.py --data /tmp/physdiff-data --out assets/models

Held-out split: `--test-fraction` of every sequence (at least `--min-test-frames` frames, at most
half) is never trained on: its end for sequences of 120 frames or more, its middle for shorter
ones (`heldout_range`). The held-out windows are the crops of
min(60, held-out frames) frames of that range every 10 frames (`heldout_windows`, the same recipe as the
Rust side's `physdiff eval`). Writes DIR/evaluator.onnx (inputs x (B, L, F) normalised features,
mask (B, L); outputs logits (B, C), embed (B, E)), DIR/evaluator.json and DIR/evaluator-train.log;
checkpoints to --checkpoints and resumes from there.
"""

import argparse
import json
import pathlib
import sys
import time

import numpy as np
import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from model import Evaluator  # noqa: E402
from physdiff_data import load  # noqa: E402


def heldout_range(length, test_fraction, min_test, short=120):
    """[start, end) of the held-out frames of a sequence of `length` frames: test =
    max(min_test, round(length f)) frames (at most half), at the end of a long sequence, in the
    middle of one shorter than `short` frames (whose end is mostly standing still, like any
    other class's)."""
    test = min(max(min_test, int(round(length * test_fraction))), length // 2)
    if length < short:
        start = (length - test) // 2
        return start, start + test
    return length - test, length


def heldout_windows(data, test_fraction, min_test, window=60, stride=10):
    """[(sequence index, start, length)] of the held-out windows."""
    out = []
    for i, s in enumerate(data["sequences"]):
        a, b = heldout_range(len(s), test_fraction, min_test)
        n = min(window, b - a)
        for start in range(a, b - n + 1, stride):
            out.append((i, start, n))
    return out


def train_batch(data, rng, batch, max_len, test_fraction, min_test, noise):
    seqs = data["sequences"]
    # The training regions: the frames before and after the held-out range.
    regions = []
    for i, s in enumerate(seqs):
        a, b = heldout_range(len(s), test_fraction, min_test)
        regions += [(i, 0, a), (i, b, len(s))]
    regions = [r for r in regions if r[2] - r[1] >= 10]
    weights = np.array([np.sqrt(r[2] - r[1]) for r in regions], dtype=np.float64)
    weights /= weights.sum()
    feats = seqs[0].shape[1]
    x = np.zeros((batch, max_len, feats), dtype=np.float32)
    mask = np.zeros((batch, max_len), dtype=np.float32)
    cls = np.zeros(batch, dtype=np.int64)
    for b in range(batch):
        i, r0, r1 = regions[rng.choice(len(regions), p=weights)]
        region = r1 - r0
        lo = min(20, region)
        length = int(rng.integers(lo, min(max_len, region) + 1))
        start = r0 + int(rng.integers(0, region - length + 1))
        w = (seqs[i][start:start + length] - data["mean"]) / data["std"]
        x[b, :length] = w + noise * rng.standard_normal(w.shape).astype(np.float32)
        mask[b, :length] = 1.0
        cls[b] = data["class_ids"][i]
    return torch.from_numpy(x), torch.from_numpy(mask), torch.from_numpy(cls)


def evaluate(model, data, windows):
    model.eval()
    correct = 0
    with torch.no_grad():
        for i, start, n in windows:
            w = (data["sequences"][i][start:start + n] - data["mean"]) / data["std"]
            logits, _ = model(torch.from_numpy(w[None].astype(np.float32)), torch.ones(1, n))
            correct += int(int(logits.argmax(-1)) == int(data["class_ids"][i]))
    model.train()
    return correct / max(1, len(windows))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--checkpoints", default="training/checkpoints")
    ap.add_argument("--minutes", type=float, default=15.0)
    ap.add_argument("--max-steps", type=int, default=100000)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--max-len", type=int, default=120)
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--noise", type=float, default=0.05)
    ap.add_argument("--test-fraction", type=float, default=0.3)
    ap.add_argument("--min-test-frames", type=int, default=24)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    data = load(args.data)
    feats = data["sequences"][0].shape[1]
    classes = len(data["classes"])
    cfg = dict(d_model=128, layers=3, heads=4, ff=256, embed_dim=32, dropout=0.1)
    model = Evaluator(feats, classes, **cfg)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=0.01)
    ckdir = pathlib.Path(args.checkpoints)
    ckdir.mkdir(parents=True, exist_ok=True)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log = open(out / "evaluator-train.log", "a")
    held = heldout_windows(data, args.test_fraction, args.min_test_frames)
    step, losses = 0, []
    ck = ckdir / "evaluator.pt"
    if ck.exists():
        state = torch.load(ck, weights_only=False)
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["opt"])
        step, losses = state["step"], state["losses"]
        rng = np.random.default_rng(args.seed + step)
        print(f"resumed at step {step}", file=log, flush=True)
    params = sum(p.numel() for p in model.parameters())
    print(f"evaluator: {params} parameters, {feats} features, {classes} classes, {len(held)} held-out windows; "
          f"config {cfg}; args {vars(args)}", file=log, flush=True)
    start, last_ck = time.time(), time.time()
    loss_fn = torch.nn.CrossEntropyLoss()
    model.train()
    acc = float("nan")
    while step < args.max_steps and time.time() - start < args.minutes * 60:
        x, mask, cls = train_batch(data, rng, args.batch, args.max_len, args.test_fraction, args.min_test_frames,
                                   args.noise)
        logits, _ = model(x, mask)
        loss = loss_fn(logits, cls)
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        step += 1
        losses.append(float(loss.detach()))
        if step % 200 == 0:
            acc = evaluate(model, data, held)
            print(f"step {step} loss {np.mean(losses[-200:]):.4f} held-out accuracy {acc:.3f} "
                  f"elapsed {time.time() - start:.0f}s", file=log, flush=True)
        if time.time() - last_ck > 180:
            torch.save({"model": model.state_dict(), "opt": opt.state_dict(), "step": step, "losses": losses}, ck)
            last_ck = time.time()
    torch.save({"model": model.state_dict(), "opt": opt.state_dict(), "step": step, "losses": losses}, ck)
    model.eval()
    acc = evaluate(model, data, held)
    model.eval()
    export(model, feats, out / "evaluator.onnx")
    meta = {
        "format": "physdiff-evaluator",
        "codec_version": data["meta"]["codec_version"],
        "dataset_hash": data["meta"]["hash"],
        "fps": data["fps"],
        "feature_dim": feats,
        "feature_mean": data["mean"].tolist(),
        "feature_std": data["std"].tolist(),
        "classes": data["classes"],
        "embed_dim": cfg["embed_dim"],
        "inputs": {"x": "float32 (B, L, F) normalised features", "mask": "float32 (B, L), 1 = frame"},
        "outputs": {"logits": "float32 (B, classes)", "embed": "float32 (B, embed_dim)"},
        "split": {"test_fraction": args.test_fraction, "min_test_frames": args.min_test_frames,
                  "window": 60, "stride": 10, "short": 120},
        "heldout_accuracy": acc,
        "heldout_windows": len(held),
        "model": cfg,
        "parameters": params,
        "training": {**vars(args), "steps": step, "final_loss": float(np.mean(losses[-200:]))},
    }
    (out / "evaluator.json").write_text(json.dumps(meta, indent=1))
    print(f"done: {step} steps, loss {meta['training']['final_loss']:.4f}, held-out accuracy {acc:.4f}",
          file=log, flush=True)


def export(model, feats, path):
    b, length = torch.export.Dim("batch", min=1, max=1024), torch.export.Dim("length", min=2, max=600)
    x = torch.zeros(2, 60, feats)
    mask = torch.ones(2, 60)
    tmp = path.with_suffix(".onnx.tmp")
    torch.onnx.export(model, (x, mask), str(tmp), dynamo=True, external_data=False,
                      input_names=["x", "mask"], output_names=["logits", "embed"],
                      dynamic_shapes={"x": {0: b, 1: length}, "mask": {0: b, 1: length}})
    tmp.replace(path)


if __name__ == "__main__":
    main()

"""Trains the evaluator (content and style classifier; its penultimate layer gives FID and diversity
features) on `physdiff dataset --out DIR` and exports it to ONNX.

    training/.venv/bin/python training/train_evaluator.py --data /tmp/physdiff-data --out assets/models

Held-out split (`physdiff_data.regions`): a content with held-out takes (the data set's split by
take) is split by take: held-out takes are never trained on. A content without (DeepMimic's
single takes, the Bandai-Namco contents recorded once per style) is split in time: `--test-fraction`
of every sequence (at least `--min-test-frames` frames, at most half), its end for sequences of
120 frames or more, its middle for shorter ones (`heldout_range`). The held-out windows are crops
of min(60, region) frames every 10 frames of a time split, every 30 of a held-out take
(`heldout_windows`, the same recipe as the Rust side's `physdiff eval`). Content and style are
drawn balanced: every content the same share of the batches, normalised as the denoiser is
(`physdiff_data.model_stats`). Loss: cross-entropy of the content
plus cross-entropy of the style (on sequences that have one). Writes DIR/evaluator.onnx (inputs x
(B, L, F) normalised features, mask (B, L); outputs logits (B, C), embed (B, E), style_logits (B,
S)), DIR/evaluator.json and DIR/evaluator-train.log; checkpoints to --checkpoints and resumes from
there.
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
from physdiff_data import (balanced_weights, heldout_windows, load, model_stats, regions,  # noqa: E402
                          take_split_contents)


def train_batch(data, regs, weights, rng, batch, max_len, noise, min_len=20):
    """A batch of noisy crops of the training regions: one length in [min_len, max_len] per batch
    (a shorter region gives all its frames, padded and masked), so no step pays for padding to
    max_len."""
    seqs = data["sequences"]
    feats = seqs[0].shape[1]
    want = int(rng.integers(min_len, max_len + 1))
    x = np.zeros((batch, want, feats), dtype=np.float32)
    mask = np.zeros((batch, want), dtype=np.float32)
    cls = np.zeros(batch, dtype=np.int64)
    sty = np.zeros(batch, dtype=np.int64)
    for b, k in enumerate(rng.choice(len(regs), size=batch, p=weights)):
        i, r0, r1 = regs[k]
        length = min(r1 - r0, want)
        start = r0 + int(rng.integers(0, r1 - r0 - length + 1))
        w = (seqs[i][start:start + length] - data["mean"]) / data["std"]
        x[b, :length] = w + noise * rng.standard_normal(w.shape).astype(np.float32)
        mask[b, :length] = 1.0
        cls[b] = data["class_ids"][i]
        s = int(data["style_ids"][i])
        sty[b] = s if s != data["null_style_id"] else -100
    return torch.from_numpy(x), torch.from_numpy(mask), torch.from_numpy(cls), torch.from_numpy(sty)


def evaluate(model, data, windows, batch=64):
    """(content accuracy over the windows, content accuracy averaged over contents, style accuracy
    over the windows that have a style, per-content accuracy)."""
    model.eval()
    hits, style_hits, style_n = [], 0, 0
    with torch.no_grad():
        by_len = {}
        for w in windows:
            by_len.setdefault(w[2], []).append(w)
        for n, ws in sorted(by_len.items()):
            for k in range(0, len(ws), batch):
                chunk = ws[k:k + batch]
                x = np.stack([(data["sequences"][i][a:a + n] - data["mean"]) / data["std"] for i, a, _ in chunk])
                logits, _, style_logits = model(torch.from_numpy(x.astype(np.float32)), torch.ones(len(chunk), n))
                pc, ps = logits.argmax(-1).numpy(), style_logits.argmax(-1).numpy()
                for j, (i, _, _) in enumerate(chunk):
                    hits.append((int(data["class_ids"][i]), bool(pc[j] == data["class_ids"][i])))
                    s = int(data["style_ids"][i])
                    if s != data["null_style_id"]:
                        style_n += 1
                        style_hits += int(ps[j] == s)
    model.train()
    per = {}
    for c, h in hits:
        per.setdefault(data["classes"][c], []).append(h)
    per = {c: float(np.mean(v)) for c, v in per.items()}
    acc = float(np.mean([h for _, h in hits])) if hits else float("nan")
    return acc, float(np.mean(list(per.values()))), style_hits / max(1, style_n), per


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--checkpoints", default="training/checkpoints")
    ap.add_argument("--minutes", type=float, default=15.0)
    ap.add_argument("--max-steps", type=int, default=100000)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--max-len", type=int, default=180)
    ap.add_argument("--lr", type=float, default=3e-4)
    ap.add_argument("--noise", type=float, default=0.05)
    ap.add_argument("--test-fraction", type=float, default=0.3)
    ap.add_argument("--min-test-frames", type=int, default=24)
    ap.add_argument("--eval-every", type=int, default=500)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    data = load(args.data)
    data["mean"], data["std"] = model_stats(data)  # the denoiser's normalisation
    feats = data["sequences"][0].shape[1]
    classes, styles = len(data["classes"]), len(data["styles"])
    cfg = dict(d_model=128, layers=3, heads=4, ff=256, embed_dim=32, dropout=0.1, patch=4)
    model = Evaluator(feats, classes, styles, **cfg)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=0.01)
    ckdir = pathlib.Path(args.checkpoints)
    ckdir.mkdir(parents=True, exist_ok=True)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log = open(out / "evaluator-train.log", "a")
    split = dict(test_fraction=args.test_fraction, min_test=args.min_test_frames)
    held = heldout_windows(data, **split)
    regs = regions(data, False, **split)
    weights = balanced_weights(data, regs)
    step, losses, elapsed = 0, [], 0.0
    ck = ckdir / "evaluator.pt"
    if ck.exists():
        state = torch.load(ck, weights_only=False)
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["opt"])
        step, losses, elapsed = state["step"], state["losses"], state.get("elapsed", 0.0)
        rng = np.random.default_rng(args.seed + step)
        print(f"resumed at step {step}", file=log, flush=True)
    params = sum(p.numel() for p in model.parameters())
    print(f"evaluator: {params} parameters, {feats} features, {classes} contents, {styles} styles, "
          f"{len(held)} held-out windows; config {cfg}; args {vars(args)}", file=log, flush=True)
    start, last_ck = time.time() - elapsed, time.time()
    loss_fn = torch.nn.CrossEntropyLoss(ignore_index=-100)

    def save():
        torch.save({"model": model.state_dict(), "opt": opt.state_dict(), "step": step, "losses": losses,
                    "elapsed": time.time() - start}, ck.with_suffix(".tmp"))
        ck.with_suffix(".tmp").replace(ck)

    model.train()
    while step < args.max_steps and time.time() - start < args.minutes * 60:
        x, mask, cls, sty = train_batch(data, regs, weights, rng, args.batch, args.max_len, args.noise)
        logits, _, style_logits = model(x, mask)
        loss = loss_fn(logits, cls) + loss_fn(style_logits, sty)
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        step += 1
        losses.append(float(loss.detach()))
        if step % args.eval_every == 0:
            acc, bal, sacc, _ = evaluate(model, data, held)
            print(f"step {step} loss {np.mean(losses[-200:]):.4f} held-out content accuracy {acc:.3f} "
                  f"(per content {bal:.3f}) style {sacc:.3f} elapsed {time.time() - start:.0f}s", file=log, flush=True)
        if time.time() - last_ck > 180:
            save()
            last_ck = time.time()
    save()
    model.eval()
    acc, bal, sacc, per = evaluate(model, data, held)
    # The windows of DeepMimic's clips alone (no style): what the Rust tests can check without
    # the Bandai-Namco data.
    dm = [w for w in held if int(data["style_ids"][w[0]]) == data["null_style_id"]]
    dm_acc = evaluate(model, data, dm)[0]
    model.eval()  # evaluate() leaves the model in training mode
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
        "styles": data["styles"],
        "embed_dim": cfg["embed_dim"],
        "inputs": {"x": "float32 (B, L, F) normalised features", "mask": "float32 (B, L), 1 = frame"},
        "outputs": {"logits": "float32 (B, classes)", "embed": "float32 (B, embed_dim)",
                    "style_logits": "float32 (B, styles)"},
        "split": {"test_fraction": args.test_fraction, "min_test_frames": args.min_test_frames,
                  "window": 60, "stride": 10, "take_stride": 30, "short": 120,
                  "rule": "contents with held-out takes: by take; the others: in time",
                  "by_take": sorted(data["classes"][c] for c in take_split_contents(data))},
        "heldout_accuracy": acc,
        "heldout_accuracy_per_content": per,
        "heldout_accuracy_content_mean": bal,
        "heldout_style_accuracy": sacc,
        "heldout_windows": len(held),
        "heldout_accuracy_deepmimic": dm_acc,
        "heldout_windows_deepmimic": len(dm),
        "model": cfg,
        "parameters": params,
        "training": {**vars(args), "steps": step, "final_loss": float(np.mean(losses[-200:]))},
    }
    (out / "evaluator.json").write_text(json.dumps(meta, indent=1))
    print(f"done: {step} steps, loss {meta['training']['final_loss']:.4f}, held-out content accuracy {acc:.4f} "
          f"(per content {bal:.4f}), style {sacc:.4f}", file=log, flush=True)


def export(model, feats, path):
    b, length = torch.export.Dim("batch", min=1, max=1024), torch.export.Dim("length", min=2, max=600)
    x = torch.zeros(2, 60, feats)
    mask = torch.ones(2, 60)
    tmp = path.with_suffix(".onnx.tmp")
    torch.onnx.export(model, (x, mask), str(tmp), dynamo=True, external_data=False,
                      input_names=["x", "mask"], output_names=["logits", "embed", "style_logits"],
                      dynamic_shapes={"x": {0: b, 1: length}, "mask": {0: b, 1: length}})
    tmp.replace(path)


if __name__ == "__main__":
    main()

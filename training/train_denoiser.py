"""Trains the denoiser on `physdiff dataset --out DIR` and exports it to ONNX.

    cargo run --release -- dataset --out /tmp/physdiff-data --bandai-namco DATA
    training/.venv/bin/python training/train_denoiser.py --data /tmp/physdiff-data --out assets/models
    torchrun --nproc_per_node 2 training/train_denoiser.py ...   # DistributedDataParallel

Conditioned on the content (class) and the style, each with its own null token: in `--drop-both`
of the batch items both are dropped (the unconditional pass of classifier-free guidance), in
`--drop-style` only the style, in `--drop-content` only the content, so guidance works on either
or both. Windows of `--min-len`-`--max-len` frames are drawn from the training takes (held-out takes
never), every content the same share of the batches (`physdiff_data.balanced_weights`), and
normalised by the feature statistics under that same weighting (`balanced_stats`).

Runs on a GPU when one is present (`--device auto`), and under `torchrun` on several processes
(DistributedDataParallel; NCCL on GPUs, gloo on CPUs; each rank draws its own batches, gradients
are averaged, so every rank holds the same weights). Training stops after `--minutes` of training
time in all (resumes count the time before them) or `--max-steps`. It checkpoints every
`--checkpoint-minutes` (atomically) to --checkpoints and resumes from there; every
`--snapshot-minutes` it also keeps a copy of the weights (the quality-per-time curve of
`measure_denoiser.py`). Writes DIR/denoiser.onnx (one self-contained file, dynamic batch and
length), DIR/denoiser.json (metadata: codec version, feature mean/std, contents, styles, fps,
length range, configuration, data-set hash, losses) and DIR/denoiser-train.log.
"""

import argparse
import json
import os
import pathlib
import sys
import time

import numpy as np
import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from kinematics import Skeleton  # noqa: E402
from losses import geometric_losses  # noqa: E402
from model import Denoiser, cosine_alpha_bar  # noqa: E402
from physdiff_data import balanced_weights, load, model_stats, regions  # noqa: E402

# Model sizes: measured against each other by measure_denoiser.py (training/README.md).
SIZES = {
    "small": dict(d_model=128, layers=4, heads=4, ff=512, dropout=0.1),
    "medium": dict(d_model=192, layers=4, heads=4, ff=768, dropout=0.1),
    "large": dict(d_model=256, layers=6, heads=4, ff=1024, dropout=0.1),
    # medium's width over tokens of 4 frames: a third of small's time per step on 2 CPU cores.
    "patch4": dict(d_model=192, layers=4, heads=4, ff=768, dropout=0.1, patch=4),
    # the same, each token's frames cross-faded with the next token's (no jump at a boundary).
    "patch4-fade": dict(d_model=192, layers=4, heads=4, ff=768, dropout=0.1, patch=4, overlap=True),
}


def windows(data, regs, weights, rng, batch, min_len, max_len):
    """A batch of random crops of the training regions: (x0 normalised (B, L, F), mask (B, L),
    content (B,), style (B,)). One length L in [min_len, max_len] per batch (a region shorter
    than L gives all its frames, padded and masked): no step pays for padding to max_len."""
    seqs = data["sequences"]
    feats = seqs[0].shape[1]
    want = int(rng.integers(min_len, max_len + 1))
    x = np.zeros((batch, want, feats), dtype=np.float32)
    mask = np.zeros((batch, want), dtype=np.float32)
    cls = np.zeros(batch, dtype=np.int64)
    sty = np.zeros(batch, dtype=np.int64)
    picks = rng.choice(len(regs), size=batch, p=weights)
    for b, k in enumerate(picks):
        i, r0, r1 = regs[k]
        length = min(r1 - r0, want)
        start = r0 + int(rng.integers(0, r1 - r0 - length + 1))
        x[b, :length] = (seqs[i][start:start + length] - data["mean"]) / data["std"]
        mask[b, :length] = 1.0
        cls[b] = data["class_ids"][i]
        sty[b] = data["style_ids"][i]
    return torch.from_numpy(x), torch.from_numpy(mask), torch.from_numpy(cls), torch.from_numpy(sty)


def drop_conditions(rng, cls, sty, n_classes, n_styles, args):
    """Replaces content and/or style by their null tokens: both in `drop_both` of the items, the
    style alone in `drop_style`, the content alone in `drop_content`."""
    u = rng.random(len(cls))
    both = u < args.drop_both
    style_only = (u >= args.drop_both) & (u < args.drop_both + args.drop_style)
    content_only = (u >= args.drop_both + args.drop_style) & (u < args.drop_both + args.drop_style + args.drop_content)
    cls = torch.where(torch.from_numpy(both | content_only), torch.full_like(cls, n_classes), cls)
    sty = torch.where(torch.from_numpy(both | style_only), torch.full_like(sty, n_styles), sty)
    return cls, sty


def geometric_weight(abar, t, below):
    """w_b = abar_{t_b} [t_b < below]: the geometric terms' weight of each batch item (losses.py)."""
    return abar[t] * (t < below).to(abar.dtype)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--checkpoints", default="training/checkpoints")
    ap.add_argument("--size", choices=sorted(SIZES), default="medium")
    ap.add_argument("--minutes", type=float, default=40.0)
    ap.add_argument("--max-steps", type=int, default=1000000)
    ap.add_argument("--batch", type=int, default=32, help="per process")
    ap.add_argument("--min-len", type=int, default=30)
    ap.add_argument("--max-len", type=int, default=180)
    ap.add_argument("--lr", type=float, default=2e-4)
    ap.add_argument("--lr-final", type=float, default=None,
                    help="cosine-decay the learning rate to this over this run's --minutes (default: constant)")
    ap.add_argument("--ema", type=float, default=0.0,
                    help="keep an exponential moving average of the weights with this decay (e.g. 0.999); "
                         "the export, the snapshots and the test vector use it")
    ap.add_argument("--lambda-pos", type=float, default=1.0,
                    help="weight of the joint-position loss (m^2; losses.py), 0: off")
    ap.add_argument("--lambda-vel", type=float, default=0.1,
                    help="weight of the joint-velocity loss ((m/s)^2), 0: off")
    ap.add_argument("--lambda-fc", type=float, default=1.0,
                    help="weight of the foot-contact loss ((m/s)^2 of the target's standing sole points), 0: off")
    ap.add_argument("--geometric-below", type=int, default=1000,
                    help="the geometric losses only on batch items whose noise level t (of 1000) is below this "
                         "(1000: every item); each item's terms are weighted by abar_t either way")
    ap.add_argument("--init-from",
                    help="a checkpoint to start from when --checkpoints has none (a model of fewer features, "
                         "such as codec 1's, is widened: the new input columns and output rows start at 0)")
    ap.add_argument("--drop-both", type=float, default=0.1)
    ap.add_argument("--drop-style", type=float, default=0.1)
    ap.add_argument("--drop-content", type=float, default=0.05)
    ap.add_argument("--checkpoint-minutes", type=float, default=3.0)
    ap.add_argument("--snapshot-minutes", type=float, default=0.0, help="0: no snapshots")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--device", default="auto", help="auto (a GPU if there is one), cpu, cuda")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-export", action="store_true", help="skip the ONNX export (tests)")
    ap.add_argument("--dump-weights", help="every rank writes its final weights to DIR/rank<R>.pt (tests)")
    args = ap.parse_args()
    if not 0.0 <= args.ema < 1.0:
        ap.error(f"--ema must be 0 (off) or a decay in (0, 1), got {args.ema}")
    if args.lr_final is not None and not 0.0 < args.lr_final <= args.lr:
        ap.error(f"--lr-final must be positive and at most --lr ({args.lr}), got {args.lr_final}")

    distributed = int(os.environ.get("WORLD_SIZE", "1")) > 1
    rank = int(os.environ.get("RANK", "0"))
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    use_cuda = args.device == "cuda" or (args.device == "auto" and torch.cuda.is_available())
    device = torch.device(f"cuda:{local_rank}" if use_cuda else "cpu")
    if use_cuda:
        torch.cuda.set_device(device)
    if distributed:
        torch.distributed.init_process_group(backend="nccl" if use_cuda else "gloo")
    world = torch.distributed.get_world_size() if distributed else 1
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)  # the same initial weights on every rank
    data = load(args.data)
    feats = data["sequences"][0].shape[1]
    classes, styles = len(data["classes"]), len(data["styles"])
    regs = regions(data, False, split_singles=False)
    weights = balanced_weights(data, regs)
    # The model's own normalisation (written to its metadata, which the Rust side reads).
    data["mean"], data["std"] = model_stats(data)
    cfg = SIZES[args.size]
    model = Denoiser(feats, classes, styles, **cfg).to(device)
    opt = torch.optim.AdamW(model.parameters(), lr=args.lr, weight_decay=0.01)
    abar = cosine_alpha_bar(1000).float().to(device)
    ckdir = pathlib.Path(args.checkpoints)
    out = pathlib.Path(args.out)
    lead = rank == 0
    if lead:
        ckdir.mkdir(parents=True, exist_ok=True)
        out.mkdir(parents=True, exist_ok=True)
    log = open(out / "denoiser-train.log", "a") if lead else open(os.devnull, "w")
    step, losses, elapsed, snapshots = 0, [], 0.0, 0
    components = []
    ema_state = None
    ck = ckdir / f"denoiser-{args.size}.pt"
    has_skeleton = (pathlib.Path(args.data) / "skeleton.json").exists()
    skeleton = Skeleton.load(args.data) if has_skeleton else None
    mean_t = torch.from_numpy(data["mean"]).float().to(device)
    std_t = torch.from_numpy(data["std"]).float().to(device)
    geometric = args.lambda_pos > 0 or args.lambda_vel > 0 or args.lambda_fc > 0
    if geometric and skeleton is None:
        sys.exit(f"{args.data} has no skeleton.json (written by `physdiff dataset` since codec 2): "
                 "the geometric losses need it (or set --lambda-pos/--lambda-vel/--lambda-fc to 0)")
    if not ck.exists() and args.init_from:
        init = torch.load(args.init_from, weights_only=False, map_location=device)
        model.load_state_dict(widened(init.get("ema") or init["model"], model.state_dict()))
        print(f"started from {args.init_from} (step {init.get('step')}, widened to {feats} features)",
              file=log, flush=True)
    if ck.exists():
        state = torch.load(ck, weights_only=False, map_location=device)
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["opt"])
        step, losses = state["step"], state["losses"]
        elapsed, snapshots = state.get("elapsed", 0.0), state.get("snapshots", 0)
        ema_state = state.get("ema")
        print(f"resumed at step {step} ({elapsed / 60:.1f} min of training)", file=log, flush=True)
    rng = np.random.default_rng([args.seed, rank, step])
    net = torch.nn.parallel.DistributedDataParallel(model) if distributed else model
    params = sum(p.numel() for p in model.parameters())
    print(f"denoiser {args.size}: {params} parameters, {feats} features, {classes} contents + null, "
          f"{styles} styles + null, {len(regs)} training regions; {world} process(es) on {device}; "
          f"config {cfg}; args {vars(args)}", file=log, flush=True)
    start = time.time() - elapsed
    run_start = time.time()
    last_ck = time.time()
    # EMA of the weights: ema <- d ema + (1 - d) w after every step; it starts from the
    # checkpoint's EMA if there is one, else from the current weights.
    ema = None
    if args.ema > 0:
        ema = {k: v.detach().clone() for k, v in model.state_dict().items()}
        if ema_state is not None:
            ema = {k: v.to(device) for k, v in ema_state.items()}

    def sampling_state():
        return ema if ema is not None else model.state_dict()

    def save():
        state = {"model": model.state_dict(), "opt": opt.state_dict(), "step": step, "losses": losses,
                 "elapsed": time.time() - start, "snapshots": snapshots, "size": args.size, "config": cfg}
        if ema is not None:
            state["ema"] = ema
        tmp = ck.with_suffix(".tmp")
        torch.save(state, tmp)
        tmp.replace(ck)

    net.train()
    while True:
        stop = step >= args.max_steps or time.time() - start >= args.minutes * 60
        if distributed:  # every rank stops at the same step (rank 0's clock decides)
            flag = torch.tensor([1.0 if stop else 0.0], device=device)
            torch.distributed.broadcast(flag, 0)
            stop = bool(flag.item())
        if stop:
            break
        x0, mask, cls, sty = windows(data, regs, weights, rng, args.batch, args.min_len, args.max_len)
        cls, sty = drop_conditions(rng, cls, sty, classes, styles, args)
        t = torch.from_numpy(rng.integers(0, 1000, args.batch))
        x0, mask, cls, sty, t = (v.to(device) for v in (x0, mask, cls, sty, t))
        a = abar[t][:, None, None]
        eps = torch.randn_like(x0)
        xt = a.sqrt() * x0 + (1 - a).sqrt() * eps
        pred = net(xt, t, cls, sty, mask)
        err = ((pred - x0) ** 2).mean(-1)
        loss = (err * mask).sum() / mask.sum()
        parts = [float(loss.detach())]
        if geometric:
            l_pos, l_vel, l_fc = geometric_losses(skeleton, pred, x0, mask, mean_t, std_t, float(data["fps"]),
                                                  weight=geometric_weight(abar, t, args.geometric_below))
            loss = loss + args.lambda_pos * l_pos + args.lambda_vel * l_vel + args.lambda_fc * l_fc
            parts += [float(l_pos.detach()), float(l_vel.detach()), float(l_fc.detach())]
        components.append(parts)
        if args.lr_final is not None:
            # lr(f) = lr_final + (lr - lr_final) (1 + cos(pi f)) / 2, f the fraction of this run's time
            f = min(1.0, (time.time() - run_start) / max(1.0, args.minutes * 60 - (run_start - start)))
            for g in opt.param_groups:
                g["lr"] = args.lr_final + (args.lr - args.lr_final) * 0.5 * (1 + np.cos(np.pi * f))
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        if ema is not None:
            with torch.no_grad():
                for k, v in model.state_dict().items():
                    if v.dtype.is_floating_point:
                        ema[k].mul_(args.ema).add_(v.detach(), alpha=1 - args.ema)
                    else:
                        ema[k].copy_(v)
        step += 1
        losses.append(float(loss.detach()))
        if step % 50 == 0:
            c = np.mean(components[-50:], axis=0)
            named = " ".join(f"{k} {v:.4f}" for k, v in zip(["mse", "pos", "vel", "fc"], c))
            print(f"step {step} loss {np.mean(losses[-50:]):.4f} ({named}) elapsed {time.time() - start:.0f}s",
                  file=log, flush=True)
        if lead and time.time() - last_ck > args.checkpoint_minutes * 60:
            save()
            last_ck = time.time()
        if lead and args.snapshot_minutes > 0 and time.time() - start >= (snapshots + 1) * args.snapshot_minutes * 60:
            snapshots += 1
            minutes = round(snapshots * args.snapshot_minutes)
            torch.save({"model": sampling_state(), "ema": ema is not None, "step": step, "minutes": minutes, "size": args.size,
                        "config": cfg}, ckdir / f"denoiser-{args.size}-{minutes:03d}min.pt")
            print(f"snapshot at {minutes} min, step {step}", file=log, flush=True)
    if lead:
        save()
    if args.dump_weights:
        d = pathlib.Path(args.dump_weights)
        d.mkdir(parents=True, exist_ok=True)
        torch.save({k: v.cpu() for k, v in model.state_dict().items()}, d / f"rank{rank}.pt")
    if distributed:
        torch.distributed.barrier()
        torch.distributed.destroy_process_group()
    if not lead or args.no_export:
        return
    if ema is not None:
        model.load_state_dict(ema)
    model.eval().cpu()
    export(model, feats, classes, styles, out / "denoiser.onnx")
    meta = {
        "format": "physdiff-denoiser",
        "codec_version": data["meta"]["codec_version"],
        "dataset_hash": data["meta"].get("source_hash", data["meta"]["hash"]),
        "fps": data["fps"],
        "feature_dim": feats,
        "feature_mean": data["mean"].tolist(),
        "feature_std": data["std"].tolist(),
        "classes": data["classes"],
        "null_class_id": data["null_class_id"],
        "styles": data["styles"],
        "null_style_id": data["null_style_id"],
        "length_range": [args.min_len, args.max_len],
        "prediction": "x0",
        "noise": {"schedule": "cosine", "training_steps": 1000, "form": "variance-preserving"},
        "inputs": {"x": "float32 (B, L, F) noised normalised features", "t": "int64 (B,)",
                   "c": "int64 (B,) content", "s": "int64 (B,) style", "mask": "float32 (B, L), 1 = frame"},
        "size": args.size,
        "model": cfg,
        "contacts": None if skeleton is None else {
            "first": skeleton.first_contact, "count": skeleton.contacts,
            "names": [f"{skeleton.joints[p['joint']]['name']}.{p['part']}" for p in skeleton.soles]},
        "parameters": params,
        "training": {**vars(args), "steps": step, "processes": world, "device": str(device),
                     "minutes_trained": round((time.time() - start) / 60, 1),
                     "final_loss": float(np.mean(losses[-200:]))},
    }
    (out / "denoiser.json").write_text(json.dumps(meta, indent=1))
    print(f"done: {step} steps, loss {meta['training']['final_loss']:.4f}", file=log, flush=True)


def widened(source, target):
    """`source`'s weights in `target`'s shapes: where the feature count grew (the input layer's
    columns, the output layer's rows and bias), the old numbers first and zeros after, so that the
    widened model gives the old model's output on the old features."""
    out = {}
    for k, want in target.items():
        have = source[k]
        if have.shape == want.shape:
            out[k] = have.clone()
            continue
        if have.dim() != want.dim() or any(h > w for h, w in zip(have.shape, want.shape)):
            raise SystemExit(f"--init-from: {k} has shape {tuple(have.shape)}, the model {tuple(want.shape)}")
        grown = torch.zeros_like(want)
        grown[tuple(slice(0, n) for n in have.shape)] = have
        out[k] = grown
    return out


def export(model, feats, classes, styles, path):
    b, length = torch.export.Dim("batch", min=1, max=1024), torch.export.Dim("length", min=2, max=600)
    x = torch.zeros(2, 60, feats)
    t = torch.tensor([10, 500])
    c = torch.tensor([0, classes])
    s = torch.tensor([0, styles])
    mask = torch.ones(2, 60)
    tmp = path.with_suffix(".onnx.tmp")
    torch.onnx.export(model, (x, t, c, s, mask), str(tmp), dynamo=True, external_data=False,
                      input_names=["x", "t", "c", "s", "mask"], output_names=["x0"],
                      dynamic_shapes={"x": {0: b, 1: length}, "t": {0: b}, "c": {0: b}, "s": {0: b},
                                      "mask": {0: b, 1: length}})
    tmp.replace(path)


if __name__ == "__main__":
    main()

"""Quality per training time: samples every content from denoiser snapshots (the `--snapshot-minutes`
copies of train_denoiser.py) and judges them with the trained evaluator, as `physdiff eval`'s
`none` row does, in PyTorch so that a snapshot needs no ONNX export.

    training/.venv/bin/python training/measure_denoiser.py --data DIR --evaluator EV.pt \\
        --evaluator-meta assets/models/evaluator.json SNAPSHOT.pt [SNAPSHOT.pt ...]

Per snapshot: `--per-content` samples of every content (seed i asks for the content's i-th
training style in turn, none for the DeepMimic contents), `--frames` frames, `--steps` sampling
steps of the cosine schedule respaced (DDPM posterior), classifier-free guidance `--guidance`
against the unconditional pass (null content, null style). Prints one line per snapshot: size,
minutes, steps trained, content accuracy (mean over contents), style accuracy, FID and diversity
against windows of the training takes, the glide of its walks (the walk family's samples; as
`sim::physics::glide`: over the frame pairs whose root moves faster than 0.3 m/s, the slower
ankle's horizontal displacement, mm per frame) and the same for the held-out takes (the real
floor).

The evaluator is its checkpoint (.pt) or its ONNX file (.onnx, run by ONNX Runtime); it reads the
first `feature_dim` numbers of a frame (its metadata's), so a codec-1 evaluator judges codec-2
samples, and a codec-1 snapshot (62 features) is measured beside codec-2 ones (66) on a codec-2
data set: its samples are judged and their glide computed on the features both codecs share.
This is a yardstick for choosing a size, not the report: `physdiff eval` is that.
"""

import argparse
import json
import pathlib
import sys

import numpy as np
import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from kinematics import Skeleton  # noqa: E402
from model import Denoiser, Evaluator, cosine_alpha_bar  # noqa: E402
from physdiff_data import load, model_stats, regions  # noqa: E402


def fid(a, b):
    """Frechet distance of two sets of embeddings: |mu_a - mu_b|^2 + tr(S_a + S_b - 2 (S_a S_b)^1/2)."""
    ma, mb = a.mean(0), b.mean(0)
    sa, sb = np.cov(a, rowvar=False), np.cov(b, rowvar=False)
    w, v = np.linalg.eigh(sa)
    root = (v * np.sqrt(np.clip(w, 0, None))) @ v.T
    m = root @ sb @ root
    tr = np.sqrt(np.clip(np.linalg.eigvalsh((m + m.T) / 2), 0, None)).sum()
    return float(((ma - mb) ** 2).sum() + np.trace(sa) + np.trace(sb) - 2 * tr)


def diversity(e, pairs=300, seed=7):
    rng = np.random.default_rng(seed)
    i, j = rng.integers(0, len(e), pairs), rng.integers(0, len(e), pairs)
    return float(np.linalg.norm(e[i] - e[j], axis=1).mean())


def real_windows(data, regs, frames, per_content):
    """`per_content` windows of min(frames, region) frames per content, evenly over its regions."""
    out = []
    for c in range(len(data["classes"])):
        mine = [r for r in regs if data["class_ids"][r[0]] == c and r[2] - r[1] >= frames]
        if not mine:
            continue
        starts = [(r, s) for r in mine for s in range(r[1], r[2] - frames + 1, 15)]
        for k in np.linspace(0, len(starts) - 1, per_content).astype(int):
            (i, _, _), s = starts[k]
            out.append((c, int(data["style_ids"][i]), data["sequences"][i][s:s + frames]))
    return out


WALKS = ["walk", "walk-back", "walk-left", "walk-right", "walk-turn-left", "walk-turn-right"]


def glide_mm(skeleton, x, fps):
    """Mean glide (mm per frame) over the frame pairs of features x (B, L, F, not normalised)
    whose root moves faster than 0.3 m/s: the slower ankle's horizontal displacement."""
    with torch.no_grad():
        p = skeleton.positions(torch.from_numpy(x.astype(np.float32)), fps).numpy()
    ankles = sorted(set(skeleton.sole_joints))
    d = np.linalg.norm(np.diff(p[..., [0, 2]], axis=1), axis=-1)  # (B, L-1, points)
    moving = d[..., 0] * fps > 0.3
    slower = d[..., ankles].min(-1)
    return float(slower[moving].mean() * 1000) if moving.any() else float("nan")


def seam_ratio(skeleton, x, fps, period=4):
    """Mean joint and sole-point acceleration (mm per frame^2) of features x (B, L, F, not
    normalised) and how much larger it is at the frames where a `period`-frame token ends or
    starts than inside one: max over t mod period of the mean acceleration at t over its min (1
    for a smooth motion; a patched denoiser whose tokens do not join shows its seams here)."""
    with torch.no_grad():
        p = skeleton.positions(torch.from_numpy(x.astype(np.float32)), fps).numpy()
    acc = np.linalg.norm(p[:, 2:] - 2 * p[:, 1:-1] + p[:, :-2], axis=-1).mean(axis=(0, 2)) * 1000.0
    phase = (np.arange(len(acc)) + 1) % period
    per = np.array([acc[phase == k].mean() for k in range(period)])
    return float(acc.mean()), float(per.max() / per.min())


class OnnxJudge:
    """The evaluator's ONNX file through ONNX Runtime, with the PyTorch module's outputs."""

    def __init__(self, path):
        import onnxruntime
        self.session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])

    def __call__(self, x, mask):
        out = self.session.run(["logits", "embed", "style_logits"], {"x": x.numpy(), "mask": mask.numpy()})
        return tuple(torch.from_numpy(o) for o in out)


def judge(ev, x, dim):
    x = x[..., :dim]
    with torch.no_grad():
        logits, embed, style = ev(torch.from_numpy(x.astype(np.float32)), torch.ones(x.shape[0], x.shape[1]))
    return logits.argmax(-1).numpy(), embed.numpy(), style.argmax(-1).numpy()


def sample(model, content, style, null_c, null_s, frames, feats, steps, guidance, seed, device="cpu"):
    """DDPM-posterior sampling of the batch (content, style) over `steps` respaced steps; the
    noise is drawn on the CPU, so a GPU samples the same motions up to rounding."""
    abar = cosine_alpha_bar(1000)
    ts = np.linspace(999, 0, steps).round().astype(int)
    g = torch.Generator().manual_seed(seed)
    b = len(content)
    x = torch.randn(b, frames, feats, generator=g)
    c = torch.tensor(list(content) + [null_c] * b)
    s = torch.tensor(list(style) + [null_s] * b)
    mask = torch.ones(2 * b, frames)
    with torch.no_grad():
        for k, t in enumerate(ts):
            a_t = float(abar[t])
            a_s = float(abar[ts[k + 1]]) if k + 1 < len(ts) else 1.0
            inputs = (torch.cat([x, x]), torch.full((2 * b,), int(t)), c, s, mask)
            out = model(*(v.to(device) for v in inputs)).cpu()
            x0 = out[b:] + guidance * (out[:b] - out[b:])
            if k + 1 == len(ts):
                x = x0
                break
            eps = (x - a_t ** 0.5 * x0) / (1 - a_t) ** 0.5
            var = (1 - a_s) / (1 - a_t) * (1 - a_t / a_s)
            x = a_s ** 0.5 * x0 + max(1 - a_s - var, 0.0) ** 0.5 * eps + var ** 0.5 * torch.randn(x.shape, generator=g)
    return x.numpy()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", required=True)
    ap.add_argument("--evaluator", required=True, help="the evaluator's checkpoint (.pt)")
    ap.add_argument("--evaluator-meta", required=True)
    ap.add_argument("--per-content", type=int, default=4)
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--guidance", type=float, default=2.5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--device", default="auto", help="auto (a GPU if there is one), cpu, cuda")
    ap.add_argument("--json", help="also append the results to this JSON-lines file")
    ap.add_argument("snapshots", nargs="+")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    device = ("cuda" if torch.cuda.is_available() else "cpu") if args.device == "auto" else args.device
    data = load(args.data)
    data["mean"], data["std"] = model_stats(data)
    feats, classes, styles = data["sequences"][0].shape[1], len(data["classes"]), len(data["styles"])
    em = json.loads(pathlib.Path(args.evaluator_meta).read_text())
    ev_dim = em["feature_dim"]
    if args.evaluator.endswith(".onnx"):
        ev = OnnxJudge(args.evaluator)
    else:
        ev = Evaluator(ev_dim, classes, styles, **em["model"])
        ev.load_state_dict(torch.load(args.evaluator, weights_only=False)["model"])
        ev.eval()
    skeleton = Skeleton.load(args.data)
    fps = float(data["fps"])
    norm = lambda w: (w - data["mean"]) / data["std"]  # noqa: E731
    train = real_windows(data, regions(data, False), args.frames, 24)
    held = real_windows(data, regions(data, True), args.frames, 24)
    _, ref, _ = judge(ev, np.stack([norm(w) for _, _, w in train]), ev_dim)
    hp, he, hs = judge(ev, np.stack([norm(w) for _, _, w in held]), ev_dim)
    walk_ids = [data["classes"].index(w) for w in WALKS if w in data["classes"]]
    held_walks = np.stack([w for c, _, w in held if c in walk_ids])
    held_acc, held_seams = seam_ratio(skeleton, np.stack([w for _, _, w in held]), fps)
    print(f"real (held-out takes vs training takes): FID {fid(he, ref):.2f}, diversity {diversity(he):.2f}, "
          f"content accuracy {np.mean([p == c for p, (c, _, _) in zip(hp, held)]):.3f}, "
          f"walk glide {glide_mm(skeleton, held_walks, fps):.1f} mm/frame, acceleration "
          f"{held_acc:.1f} mm/frame^2 (seams x{held_seams:.2f})", flush=True)
    # What every snapshot is asked for: per content, its training styles in turn.
    train_styles = {}
    for i, a, b in regions(data, False, split_singles=False):
        st = int(data["style_ids"][i])
        if st != data["null_style_id"]:
            train_styles.setdefault(int(data["class_ids"][i]), set()).add(st)
    content, style = [], []
    for c in range(classes):
        st = sorted(train_styles.get(c, []))
        for k in range(args.per_content):
            content.append(c)
            style.append(st[k % len(st)] if st else data["null_style_id"])
    for path in args.snapshots:
        snap = torch.load(path, weights_only=False, map_location="cpu")
        weights = snap["ema"] if isinstance(snap.get("ema"), dict) else snap["model"]
        # 62 for a codec-1 snapshot; the input layer maps `patch` frames to a token.
        width = weights["inp.weight"].shape[1] // snap["config"].get("patch", 1)
        model = Denoiser(width, classes, styles, **snap["config"])
        # A training checkpoint with an EMA of its weights is sampled with the EMA (as exported);
        # a snapshot's "model" already is what it samples with.
        model.load_state_dict(weights)
        model.eval().to(device)
        x = sample(model, content, style, data["null_class_id"], data["null_style_id"], args.frames, width,
                   args.steps, args.guidance, 0, device)
        if not np.isfinite(x).all():
            print(f"{path}: not finite", flush=True)
            continue
        p, e, ps = judge(ev, x, ev_dim)
        raw = x * data["std"][:width] + data["mean"][:width]
        walks = [i for i in range(len(content)) if content[i] in walk_ids]
        glide = glide_mm(skeleton, raw[walks], fps)
        per = [np.mean([p[i] == c for i in range(len(content)) if content[i] == c]) for c in range(classes)]
        has = [i for i in range(len(style)) if style[i] != data["null_style_id"]]
        res = {"snapshot": pathlib.Path(path).name, "size": snap.get("size"), "minutes": snap.get("minutes"),
               "step": snap.get("step"), "content_accuracy": float(np.mean(per)),
               "style_accuracy": float(np.mean([ps[i] == style[i] for i in has])),
               "fid": fid(e, ref), "diversity": diversity(e), "walk_glide_mm": glide, "samples": len(content)}
        res["acceleration_mm"], res["seam_ratio"] = seam_ratio(skeleton, raw, fps)
        print(f"{res['snapshot']}: {res['size']} {res['minutes']} min, step {res['step']}: content accuracy "
              f"{res['content_accuracy']:.3f}, style accuracy {res['style_accuracy']:.3f}, FID {res['fid']:.2f}, "
              f"diversity {res['diversity']:.2f}, walk glide {glide:.1f} mm/frame, acceleration "
              f"{res['acceleration_mm']:.1f} mm/frame^2 (seams x{res['seam_ratio']:.2f})", flush=True)
        if args.json:
            with open(args.json, "a") as f:
                f.write(json.dumps(res) + "\n")


if __name__ == "__main__":
    main()

"""The denoiser D(x_t, t, c): an MDM-style transformer encoder that predicts the clean motion x0.

Input x_t is a batch of normalised feature sequences (B, L, F) noised in the variance-preserving
form x_t = sqrt(abar_t) x0 + sqrt(1 - abar_t) eps (the Rust sampler converts from the paper's
variance-exploding form, x_vp = x_ve / sqrt(1 + sigma^2)); t is the training timestep in [0, T);
c the content class, with the null class (index num_classes) for classifier-free guidance; s the
style, with its own null style (index num_styles); mask (B, L) is 1 on real frames and 0 on
padding. The condition token is time(t) + content(c) + style(s): dropping either to its null
token during training lets guidance work on the content, the style or both.
"""

import math

import torch
from torch import nn


def cosine_alpha_bar(steps: int, s: float = 0.008) -> torch.Tensor:
    """abar_t for t = 1..T (Nichol & Dhariwal, Eq. 17), betas clipped to 0.999; index t-1.
    The same schedule as sampler/src/schedule.rs."""
    t = torch.arange(steps + 1, dtype=torch.float64)
    f = torch.cos(((t / steps) + s) / (1 + s) * math.pi / 2) ** 2
    betas = (1 - f[1:] / f[:-1]).clamp(max=0.999)
    return torch.cumprod(1 - betas, dim=0)


def sinusoid(x: torch.Tensor, dim: int) -> torch.Tensor:
    """Sinusoidal embedding of x (any shape) into dim features."""
    half = dim // 2
    freqs = torch.exp(-math.log(10000.0) * torch.arange(half, dtype=torch.float32, device=x.device) / half)
    args = x.float()[..., None] * freqs
    return torch.cat([torch.sin(args), torch.cos(args)], dim=-1)


class Denoiser(nn.Module):
    """The transformer over frames (or, with `patch` > 1, over tokens of `patch` frames each, as the
    evaluator's: a linear map in of their features; padded frames are zeros inside a token and
    dropped from the output), with the condition token first.

    Out of a token come its own `patch` frames, or with `overlap` also the `patch` frames before
    it, cross-faded with the next token's: frame j of block k is `(1 - w_j) own_k + w_j before_{k+1}`
    with `w_j = (j + 1/2) / patch` (the last block its own alone). A token's frames alone jump at
    every token boundary, since nothing joins one token's linear output to the next's; the fade
    leaves no boundary where one prediction ends and the next begins (docs/model/patch4.md)."""

    def __init__(self, features: int, classes: int, styles: int, d_model: int = 192, layers: int = 4,
                 heads: int = 4, ff: int = 768, dropout: float = 0.1, patch: int = 1,
                 overlap: bool = False):
        super().__init__()
        self.d_model = d_model
        self.patch = patch
        self.overlap = overlap and patch > 1
        self.inp = nn.Linear(features * patch, d_model)
        self.time = nn.Sequential(nn.Linear(d_model, d_model), nn.SiLU(), nn.Linear(d_model, d_model))
        self.cls = nn.Embedding(classes + 1, d_model)
        self.style = nn.Embedding(styles + 1, d_model)
        layer = nn.TransformerEncoderLayer(d_model, heads, ff, dropout, batch_first=True, norm_first=True)
        self.encoder = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        outputs = features * patch * (2 if self.overlap else 1)
        self.out = nn.Sequential(nn.LayerNorm(d_model), nn.Linear(d_model, outputs))

    def forward(self, x: torch.Tensor, t: torch.Tensor, c: torch.Tensor, s: torch.Tensor,
                mask: torch.Tensor) -> torch.Tensor:
        frames = x.shape[1]
        if self.patch > 1:
            x, mask = patched(x * mask[..., None], mask, self.patch)
        b, length, _ = x.shape
        pos = sinusoid(torch.arange(length, device=x.device), self.d_model)
        h = self.inp(x) + pos[None]
        cond = self.time(sinusoid(t, self.d_model)) + self.cls(c) + self.style(s)
        h = torch.cat([cond[:, None, :], h], dim=1)
        keep = torch.cat([torch.ones(b, 1, dtype=mask.dtype, device=mask.device), mask], dim=1)
        # Additive attention bias: 0 for real frames, -1e9 for padding (exports cleanly to ONNX).
        bias = (1.0 - keep.float())[:, None, :] * -1e9
        bias = bias.expand(b, length + 1, length + 1)
        bias = bias.repeat_interleave(self.encoder.layers[0].self_attn.num_heads, dim=0)
        h = self.encoder(h, mask=bias)
        out = self.out(h[:, 1:])
        if self.overlap:
            out = cross_faded(out.reshape(b, length, 2, self.patch, -1), mask)
        if self.patch > 1:
            out = out.reshape(b, length * self.patch, -1)[:, :frames]
        return out


def cross_faded(out: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """(B, N, 2, p, F): token n's frames of block n - 1 ([:, n, 0]) and of block n ([:, n, 1]) ->
    (B, N, p, F), block k faded from token k into token k + 1; a block whose next token is padding
    (mask (B, N), 0) or past the end is its own token's alone."""
    before, own = out[:, :, 0], out[:, :, 1]
    p = out.shape[3]
    w = (torch.arange(p, dtype=out.dtype, device=out.device) + 0.5) / p
    w = w[None, None, :, None]
    real_next = torch.cat([mask[:, 1:], torch.zeros_like(mask[:, :1])], dim=1)[..., None, None]
    nxt = torch.cat([before[:, 1:], own[:, -1:]], dim=1)
    nxt = real_next * nxt + (1 - real_next) * own
    return (1 - w) * own + w * nxt


def patched(x: torch.Tensor, mask: torch.Tensor, p: int):
    """Every `p` frames of (B, L, F), zero-padded to a multiple of p, as one token (B, L/p, p F);
    a token is real if any of its frames is."""
    pad = (p - x.shape[1] % p) % p
    x = nn.functional.pad(x, (0, 0, 0, pad))
    mask = nn.functional.pad(mask, (0, pad))
    b, length, f = x.shape
    return x.reshape(b, length // p, p * f), mask.reshape(b, length // p, p).amax(-1)


class Evaluator(nn.Module):
    """The content and style classifier used for accuracy, FID and diversity (as HumanAct12
    evaluations do).

    A small transformer encoder over normalised feature windows (B, L, F) with a padding mask;
    with `patch` > 1 every `patch` frames (zero-padded to a multiple) are one token (a linear map of
    their features; a token is real if any of its frames is), so attention runs over L / patch
    tokens. Mean-pooled over real tokens; `embed` (the penultimate layer, `embed_dim` numbers) is what FID
    and diversity are computed on, `logits` (B, classes) what content accuracy is computed on,
    `style_logits` (B, styles) style accuracy (a second head on the same embedding).
    """

    def __init__(self, features: int, classes: int, styles: int = 0, d_model: int = 128, layers: int = 3,
                 heads: int = 4, ff: int = 256, embed_dim: int = 32, dropout: float = 0.1, patch: int = 1):
        super().__init__()
        self.d_model = d_model
        self.patch = patch
        self.inp = nn.Linear(features * patch, d_model)
        layer = nn.TransformerEncoderLayer(d_model, heads, ff, dropout, batch_first=True, norm_first=True)
        self.encoder = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        self.embed = nn.Sequential(nn.LayerNorm(d_model), nn.Linear(d_model, embed_dim), nn.Tanh())
        self.head = nn.Linear(embed_dim, classes)
        self.style_head = nn.Linear(embed_dim, styles) if styles > 0 else None

    def forward(self, x: torch.Tensor, mask: torch.Tensor):
        if self.patch > 1:
            # Padded frames are zeros inside a token (whatever the caller put there), so a window
            # gives the same output alone or padded in a batch.
            x, mask = patched(x * mask[..., None], mask, self.patch)
        b, length, _ = x.shape
        pos = sinusoid(torch.arange(length, device=x.device), self.d_model)
        h = self.inp(x) + pos[None]
        bias = (1.0 - mask.float())[:, None, :] * -1e9
        bias = bias.expand(b, length, length)
        bias = bias.repeat_interleave(self.encoder.layers[0].self_attn.num_heads, dim=0)
        h = self.encoder(h, mask=bias)
        m = mask.float()[..., None]
        pooled = (h * m).sum(1) / m.sum(1).clamp(min=1.0)
        e = self.embed(pooled)
        if self.style_head is None:
            return self.head(e), e
        return self.head(e), e, self.style_head(e)

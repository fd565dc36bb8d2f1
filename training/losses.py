"""The denoiser's geometric losses (as MDM's `lambda_rcxyz`, `lambda_vel` and `lambda_fc`), on the
joint and sole-point positions that forward kinematics gives of the predicted and the target x0
(`kinematics.Skeleton.positions`, the root trajectory integrated from its velocities):

- positions: `L_pos = mean_{b,t real} mean_k |P^_{btk} - P_{btk}|^2` (m^2);
- velocities: `L_vel = mean_{b,t,t+1 real} mean_k |(P^_{b,t+1,k} - P^_{btk}) - (P_{b,t+1,k} - P_{btk})|^2 fps^2`
  ((m/s)^2);
- foot contact: `L_fc = sum_{b,t,p} c_{btp} |P^_{b,t+1,p} - P^_{btp}|^2 fps^2 / sum c_{btp}` over the
  sole points `p` that the target has in contact (`c`, its contact labels) in frames `t` and `t+1`
  ((m/s)^2): a foot that stands in the data does not slide in the prediction, which ties the root's
  speed to the legs' steps.

The positions integrate the root from the window's first frame, so a root velocity that the legs
do not carry shows up in all three. Each batch item's terms are weighted by `w_b`
(`train_denoiser.py` passes the signal fraction `abar_t` of its noise level): from nearly pure
noise the x0 prediction is a blurred average whose metres of integrated root error would drown
the feature loss and teach nothing.
"""

import torch


def geometric_losses(skeleton, pred, target, mask, mean, std, fps, weight=None):
    """pred, target: normalised features (B, L, F); mask (B, L); mean, std (F,); weight (B,) or
    None (all 1). Returns (L_pos, L_vel, L_fc) as scalars."""
    w = torch.ones_like(mask[:, 0]) if weight is None else weight.to(mask.dtype)
    pp = skeleton.positions(pred * std + mean, fps)
    with torch.no_grad():
        xt = target * std + mean
        pt = skeleton.positions(xt, fps)
    frame = mask[..., None]
    l_pos = weighted_mean(((pp - pt) ** 2).sum(-1).mean(-1, keepdim=True), frame, w)
    pair = (mask[:, 1:] * mask[:, :-1])[..., None]
    vp = (pp[:, 1:] - pp[:, :-1]) * fps
    vt = (pt[:, 1:] - pt[:, :-1]) * fps
    l_vel = weighted_mean(((vp - vt) ** 2).sum(-1).mean(-1, keepdim=True), pair, w)
    joints = pp.shape[2] - skeleton.contacts
    c0 = skeleton.first_contact
    contact = (xt[..., c0:c0 + skeleton.contacts] > 0.5).to(mask.dtype)
    standing = contact[:, 1:] * contact[:, :-1] * pair
    l_fc = weighted_mean((vp[:, :, joints:] ** 2).sum(-1), standing, w)
    return l_pos, l_vel, l_fc


def weighted_mean(values, where, weight):
    """sum_b w_b sum_i where_bi values_bi / sum_bi where_bi: the mean over where's entries, each
    batch item's share scaled by its weight."""
    scale = weight.reshape(-1, *([1] * (values.dim() - 1)))
    return (values * where * scale).sum() / where.sum().clamp(min=1.0)

"""Forward kinematics of feature sequences in PyTorch, from the skeleton tables that the Rust side
exports (`skeleton.json` beside the data set, `sim/src/dataset/skeleton.rs`).

The same formulas as the Rust codec's decoding and FK (`sim/src/codec.rs`, `sim/src/fk.rs`),
differentiable, for the training losses:

- the heading integrates from 0: `h_0 = 0`, `h_{t+1} = h_t + omega_t / fps`;
- the root's ground position from the origin: `p_{t+1} = p_t + R_y(h_t) (v_x, 0, v_z) / fps`,
  its height the feature `y_t`, its rotation `R_y(h_t) tilt_t`;
- a rotation from its 6D form by Gram-Schmidt (Zhou et al. 2019), a hinge by Rodrigues' formula;
- `world_from_body[j] = world_from_body[parent] * T(offset_j) * R_j`.

`test_kinematics.py` holds it to the Rust FK of the data set's frames (`fk_check.npy`) within
0.1 mm.
"""

import json
import pathlib

import torch


def rot_y(h: torch.Tensor) -> torch.Tensor:
    """Rotation matrices about +Y by angles h (any shape) -> (..., 3, 3)."""
    c, s = torch.cos(h), torch.sin(h)
    z, o = torch.zeros_like(h), torch.ones_like(h)
    return torch.stack([c, z, s, z, o, z, -s, z, c], -1).reshape(*h.shape, 3, 3)


def rot_from_6d(v: torch.Tensor, eps: float = 1e-8) -> torch.Tensor:
    """(..., 6) -> (..., 3, 3): the columns b1 = a1/|a1|, b2 = normalise(a2 - (b1.a2) b1),
    b3 = b1 x b2, with a1 = v[0:3], a2 = v[3:6] (the first two columns of the matrix)."""
    a1, a2 = v[..., 0:3], v[..., 3:6]
    b1 = a1 / a1.norm(dim=-1, keepdim=True).clamp(min=eps)
    b2 = a2 - (b1 * a2).sum(-1, keepdim=True) * b1
    b2 = b2 / b2.norm(dim=-1, keepdim=True).clamp(min=eps)
    b3 = torch.cross(b1, b2, dim=-1)
    return torch.stack([b1, b2, b3], dim=-1)


def rot_from_axis_angle(axis: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Rodrigues: R = I + sin(a) K + (1 - cos(a)) K^2 for a unit axis (3,), angles (...)."""
    x, y, z = axis.tolist()
    k = torch.tensor([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]], dtype=angle.dtype, device=angle.device)
    eye = torch.eye(3, dtype=angle.dtype, device=angle.device)
    a = angle[..., None, None]
    return eye + torch.sin(a) * k + (1 - torch.cos(a)) * (k @ k)


class Skeleton:
    """The humanoid's tables: joints (parent, offset, kind, axis, feature slot), sole points."""

    def __init__(self, tables: dict):
        if tables.get("format") != "physdiff-skeleton":
            raise ValueError("not a physdiff skeleton table")
        self.joints = tables["joints"]
        self.soles = tables["sole_points"]
        self.layout = tables["features"]
        self.offsets = torch.tensor([j["offset"] for j in self.joints], dtype=torch.float32)
        self.sole_points = torch.tensor([p["body_point"] for p in self.soles], dtype=torch.float32)
        self.sole_joints = [p["joint"] for p in self.soles]
        self.first_contact = self.layout["first_contact"]
        self.contacts = len(self.soles)

    @staticmethod
    def load(directory) -> "Skeleton":
        return Skeleton(json.loads((pathlib.Path(directory) / "skeleton.json").read_text()))

    def root_trajectory(self, x: torch.Tensor, fps: float):
        """Features (B, L, F), not normalised -> root position (B, L, 3) and rotation (B, L, 3, 3),
        integrated from the origin with heading 0."""
        omega = x[..., self.layout["heading_rate"]]
        heading = torch.cumsum(omega / fps, dim=-1) - omega / fps  # h_t = sum_{k<t} omega_k / fps
        turn = rot_y(heading)
        vx, vz = self.layout["root_velocity_xz"]
        v = torch.stack([x[..., vx], torch.zeros_like(x[..., vx]), x[..., vz]], -1)
        step = (turn @ v[..., None])[..., 0] / fps
        xz = torch.cumsum(step, dim=1) - step  # p_t = sum_{k<t} R_y(h_k) v_k / fps
        pos = torch.stack([xz[..., 0], x[..., self.layout["root_height"]], xz[..., 2]], -1)
        t0 = self.layout["root_tilt_6d"]
        rot = turn @ rot_from_6d(x[..., t0:t0 + 6])
        return pos, rot

    def world_from_body(self, x: torch.Tensor, fps: float):
        """Every joint's world rotation (B, L, J, 3, 3) and position (B, L, J, 3)."""
        pos0, rot0 = self.root_trajectory(x, fps)
        offsets = self.offsets.to(x.device, x.dtype)
        rots, poss = [rot0], [pos0]
        for j, joint in enumerate(self.joints[1:], start=1):
            p = joint["parent"]
            slot = joint["feature"]
            if joint["kind"] == "spherical" and slot is not None:
                local = rot_from_6d(x[..., slot:slot + 6])
            elif joint["kind"] == "revolute" and slot is not None:
                axis = torch.tensor(joint["axis"], dtype=x.dtype)
                local = rot_from_axis_angle(axis, x[..., slot])
            else:
                local = None
            parent_rot = rots[p]
            poss.append(poss[p] + (parent_rot @ offsets[j])[..., :])
            rots.append(parent_rot if local is None else parent_rot @ local)
        return torch.stack(rots, dim=2), torch.stack(poss, dim=2)

    def positions(self, x: torch.Tensor, fps: float) -> torch.Tensor:
        """World positions of every joint, then every sole point: (B, L, J + P, 3)."""
        rots, poss = self.world_from_body(x, fps)
        j = self.sole_joints
        pts = self.sole_points.to(x.device, x.dtype)
        soles = poss[:, :, j] + (rots[:, :, j] @ pts[..., None])[..., 0]
        return torch.cat([poss, soles], dim=2)

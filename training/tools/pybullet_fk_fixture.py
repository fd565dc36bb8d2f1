"""Reference forward kinematics from pybullet, for the Rust FK test.

Loads DeepMimic's humanoid (humanoid.urdf, global scaling 0.25, as pybullet's DeepMimic code does),
poses it at every third frame of each bundled DeepMimic clip (quaternions normalised, exactly as the
Rust importer does) and records, for every link, the world position of the link frame (the joint) and
of its centre of mass. Writes sim/tests/fixtures/pybullet_fk.json (millimetres, 0.001 mm resolution).

Run once (needs the `pybullet` wheel, 3.2.7):
    pip install pybullet==3.2.7
    python3 training/tools/pybullet_fk_fixture.py
"""

import json
import math
import pathlib

import pybullet as p
import pybullet_data

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLIPS = ROOT / "assets" / "clips" / "deepmimic"
OUT = ROOT / "sim" / "tests" / "fixtures" / "pybullet_fk.json"
STRIDE = 3

# DeepMimic frame layout: dt, root pos (3), root quat wxyz (4), then per joint (pybullet link index).
LAYOUT = [  # (link index, dof count)
    (1, 4), (2, 4), (3, 4), (4, 1), (5, 4), (6, 4), (7, 1), (9, 4), (10, 1), (11, 4), (12, 4), (13, 1)
]


def normalised_xyzw(wxyz):
    w, x, y, z = wxyz
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return [x / n, y / n, z / n, w / n]


def main():
    p.connect(p.DIRECT)
    urdf = pathlib.Path(pybullet_data.getDataPath()) / "humanoid" / "humanoid.urdf"
    robot = p.loadURDF(str(urdf), [0, 0, 0], globalScaling=0.25, useFixedBase=False,
                       flags=p.URDF_MAINTAIN_LINK_ORDER)
    n_links = p.getNumJoints(robot)
    link_names = [p.getJointInfo(robot, j)[12].decode() for j in range(n_links)]
    out = {"units": "mm", "stride": STRIDE, "links": link_names, "clips": {}}
    for path in sorted(CLIPS.glob("*.txt")):
        frames = json.loads(path.read_text())["Frames"]
        rows = []
        for i in list(range(0, len(frames), STRIDE)):
            f = frames[i]
            p.resetBasePositionAndOrientation(robot, f[1:4], normalised_xyzw(f[4:8]))
            k = 8
            for link, dof in LAYOUT:
                if dof == 4:
                    p.resetJointStateMultiDof(robot, link, normalised_xyzw(f[k:k + 4]), [0, 0, 0])
                else:
                    p.resetJointState(robot, link, f[k])
                k += dof
            frame_pos, com_pos = [], []
            for j in range(n_links):
                s = p.getLinkState(robot, j, computeForwardKinematics=1)
                com_pos += [round(v * 1000.0, 3) for v in s[0]]
                frame_pos += [round(v * 1000.0, 3) for v in s[4]]
            rows.append({"frame": i, "link_frame": frame_pos, "com": com_pos})
        out["clips"][path.stem] = rows
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, separators=(",", ":")))
    print(f"wrote {OUT} ({sum(len(r) for r in out['clips'].values())} frames)")


if __name__ == "__main__":
    main()

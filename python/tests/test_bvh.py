"""``motion.bvh`` read back with an independent BVH parser (``bvh`` from PyPI): the skeleton is
the figure's tree, the channels give the played-back joint angles within the printed precision,
and forward kinematics of the file alone (offsets and channels, Y up) puts every link where
``motion.glb`` does."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from bvh import Bvh
from scipy.spatial.transform import Rotation

import manikin

from .glb import Glb

# The file prints angles with 4 decimals: a value read back is within half a unit of the last
# place of the interpolated angle (plus float noise).
ANGLE_TOLERANCE_DEG = 6e-5
# Offsets are printed to 0.1 mm and angles to 1e-4 deg; along the longest chain (pelvis to a
# hand, 7 joints) the printed values put a link within a few 0.1 mm of its exact place (3e-5 m
# measured on the lift), and the glTF animation interpolates link poses between frames about a
# degree apart. A wrong axis or sign moves links by centimetres.
POSITION_TOLERANCE_M = 5e-4


@pytest.fixture(scope="module")
def result(planned: Callable[[str], Path]) -> Path:
    return planned("shelf-lift")


def _interp(times: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.stack([np.interp(t, times, values[:, j]) for j in range(values.shape[1])], axis=1)


def test_bvh_round_trip_gives_the_joint_angles(result: Path) -> None:
    mocap = Bvh((result / "motion.bvh").read_text())
    motion = json.loads((result / "motion.json").read_text())
    fig = manikin.Figure.human()
    names = list(fig.link_names)
    parents = list(fig.parents)

    joints = mocap.get_joints_names()
    assert sorted(joints) == sorted(names)
    for i, name in enumerate(names):
        if parents[i] >= 0:
            assert mocap.joint_parent(name).name == names[parents[i]]
    assert mocap.joint_channels(names[0]) == [
        "Xposition",
        "Yposition",
        "Zposition",
        "Zrotation",
        "Xrotation",
        "Yrotation",
    ]

    frames = motion["frames"]
    times = np.array([f["time_s"] for f in frames])
    q = np.array([f["q_deg"] for f in frames])
    assert mocap.nframes == len(frames)
    # Frames are evenly spaced over the motion's duration.
    assert mocap.frame_time == pytest.approx(times[-1] / (len(frames) - 1), abs=1e-9)
    t = times[-1] * np.arange(mocap.nframes) / (mocap.nframes - 1)
    expected = _interp(times, q, t)

    dof_index = {d["name"]: i for i, d in enumerate(motion["dofs"])}
    checked = 0
    for link in names[1:]:
        dofs = [d["name"] for d in motion["dofs"] if d["link"] == link]
        channels = mocap.joint_channels(link)
        assert len(channels) == len(dofs), (link, channels, dofs)
        values = np.array(mocap.frames_joint_channels(link, channels), dtype=float).reshape(len(t), len(dofs))
        for c, dof in enumerate(dofs):
            want = expected[:, dof_index[dof]]
            got = values[:, c]
            # One channel per DOF, the DOF's angle or its negative (a DOF about a negative axis).
            err = min(np.abs(got - want).max(), np.abs(got + want).max())
            assert err <= ANGLE_TOLERANCE_DEG, (dof, err)
            checked += 1
    assert checked == len(motion["dofs"])
    moved = np.ptp(q, axis=0) > 1.0
    assert moved.sum() >= 10  # the lift moves both arms and the trunk: the check is not of zeros


def _bvh_link_positions(mocap: Bvh, names: list[str], frame: int) -> dict[str, np.ndarray]:
    """World (file frame) position of every joint, by forward kinematics of the file."""
    out: dict[str, np.ndarray] = {}
    rot: dict[str, Rotation] = {}
    for name in mocap.get_joints_names():
        channels = mocap.joint_channels(name)
        values = [float(v) for v in mocap.frame_joint_channels(frame, name, channels)]
        rot_ch = [(c[0], v) for c, v in zip(channels, values, strict=True) if c.endswith("rotation")]
        local = Rotation.identity()
        if rot_ch:
            local = Rotation.from_euler("".join(a for a, _ in rot_ch), [v for _, v in rot_ch], degrees=True)
        offset = np.array(mocap.joint_offset(name), dtype=float)
        parent = mocap.joint_parent(name)
        if parent is None:
            pos = np.array([values[channels.index(c)] for c in ("Xposition", "Yposition", "Zposition")])
            out[name] = offset + pos
            rot[name] = local
        else:
            p = parent.name
            out[name] = out[p] + rot[p].apply(offset)
            rot[name] = rot[p] * local
    return out


def test_bvh_forward_kinematics_matches_the_glb(result: Path) -> None:
    mocap = Bvh((result / "motion.bvh").read_text())
    glb = Glb.read(result / "motion.glb")
    names = list(manikin.Figure.human().link_names)
    times = glb.times()
    tracks = glb.tracks()
    worst = 0.0
    for frame in np.linspace(0, mocap.nframes - 1, 12).astype(int):
        t = times[-1] * frame / (mocap.nframes - 1)
        pos = _bvh_link_positions(mocap, names, int(frame))
        for name in names:
            tr, _ = tracks[glb.node_index(name)]
            want = np.array([np.interp(t, times, tr[:, j]) for j in range(3)])
            worst = max(worst, float(np.linalg.norm(pos[name] - want)))
    assert worst <= POSITION_TOLERANCE_M, worst

"""Holds (report section 12): standing is both feet held where they start, the pelvis lowering
and tilting over them while hips, knees and ankles follow; a hand or foot can be held at a place;
a hold that cannot be kept is its own status and exit code. Feet are measured from ``motion.glb``
alone (the foot nodes' animation and their collision shapes), not from what ``motion.json`` says."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from manikin import exitcodes
from manikin.glb import Glb, sample_poses

from .conftest import EXAMPLES, run_cli

STILL_M = 0.005
"""A held foot moves less than this over the whole motion (the issue's 5 mm)."""


def foot_travel(glb: Path, foot: str) -> float:
    """The farthest any point of `foot`'s collision capsule (its two end points and the node's
    origin, the ankle) gets from where it is in the first sample of the animation (m)."""
    g = Glb.read(glb)
    i = g.node_index(foot)
    tracks = g.tracks()
    assert i in tracks, f"{foot} is not animated"
    poses = sample_poses(*tracks[i])
    shape = g.gltf["nodes"][i]["extras"]["collision"][0]
    pts = np.array([shape["a"], shape["b"], [0.0, 0.0, 0.0]], float)
    world = np.einsum("nij,pj->npi", poses[:, :3, :3], pts) + poses[:, None, :3, 3]
    return float(np.linalg.norm(world - world[0], axis=2).max())


def angles(result: Path, dof: str) -> np.ndarray:
    m = json.loads((result / "motion.json").read_text())
    k = [d["name"] for d in m["dofs"]].index(dof)
    return np.array([f["q_deg"][k] for f in m["frames"]])


@pytest.mark.parametrize("name", ["low-reach", "shelf-lift", "shelf-lift-other", "two-apertures"])
def test_a_standing_figure_keeps_its_feet_still(name: str, planned: Callable[[str], Path]) -> None:
    result = planned(name)
    for foot in ("foot_l", "foot_r"):
        travel = foot_travel(result / "motion.glb", foot)
        assert travel < STILL_M, f"{name}: {foot} moved {travel * 1000:.2f} mm"
    m = json.loads((result / "motion.json").read_text())
    held = {h["link"]: h for h in m["holds"]}
    assert sorted(held) == ["foot_l", "foot_r"] and all(h["orientation"] for h in held.values())
    assert all(h["max_drift_m"] < 1e-3 for h in held.values())


def test_the_low_reach_bends_the_knees_over_still_feet(planned: Callable[[str], Path]) -> None:
    """Under the worktop a straight-legged stoop has no room: the pelvis lowers and tilts, the
    hips and knees bend (the issue's knees over 30 degrees), the feet still (the test above)."""
    result = planned("low-reach")
    m = json.loads((result / "motion.json").read_text())
    root = np.array([f["root"] for f in m["frames"]])
    assert abs(root[0, 4]) < 1e-6 and root[-1, 4] > 15.0, f"the pelvis tilts {root[-1, 4]:.1f} deg"
    drop = root[0, 2] - root[-1, 2]
    assert drop > 0.05, f"the pelvis lowers {drop * 100:.1f} cm"
    for side in ("l", "r"):
        hip = angles(result, f"hip_{side}_flexion")
        assert hip[0] < 1.0 and hip[-1] > 30.0, f"hip_{side}: {hip[0]:.1f} .. {hip[-1]:.1f} deg"
        knee = angles(result, f"knee_{side}_flexion")
        assert knee[0] < 1.0 and knee[-1] > 30.0, f"knee_{side}: {knee[0]:.1f} .. {knee[-1]:.1f} deg"
    assert m["status"] == "solved" and m["verification"]["verified"]


def test_not_standing_the_low_reach_is_out_of_the_spines_reach(tmp_path: Path) -> None:
    r = run_cli("check", str(EXAMPLES / "low-reach.toml"), "--set", "figure.standing=false")
    assert r.code == exitcodes.GOAL_INVALID, r.out + r.err
    assert "no posture found" in r.out


def test_the_outputs_carry_the_pelvis_full_pose(planned: Callable[[str], Path]) -> None:
    result = planned("low-reach")
    bvh = (result / "motion.bvh").read_text()
    assert "CHANNELS 6 Xposition Yposition Zposition Yrotation Zrotation Xrotation" in bvh
    last = bvh.strip().splitlines()[-1].split()
    # the pelvis tilts forward: about the file's -Z, so its Zrotation is negative
    assert float(last[4]) < -15.0, last[:6]
    csv = (result / "motion.csv").read_text().splitlines()
    head = csv[0].split(",")
    assert head[:7] == [
        "time_s",
        "root_x_m",
        "root_y_m",
        "root_z_m",
        "root_heading_deg",
        "root_pitch_deg",
        "root_roll_deg",
    ]
    assert not any(h.startswith("pelvis_") for h in head)
    assert float(csv[-1].split(",")[5]) > 15.0
    g = Glb.read(result / "motion.glb")
    holds = [n for n in g.gltf["nodes"] if n.get("name", "").startswith("hold:")]
    assert sorted(n["name"] for n in holds) == ["hold:foot_l", "hold:foot_r"]
    assert all(n["extras"]["hold"]["orientation"] for n in holds)


HANGING = """
[task]
name = "hold-too-far"

[scene.floor]
height_m = 0.0

[[holds]]
link = "hand_r"
place_m = [{x}, -0.3, 1.0]

[goal]
angles_deg = {{ shoulder_l_flexion = 30.0 }}

[planner]
resolution_deg = 8.0
t_steps = 8
"""


def test_a_hand_held_at_a_place_plans_with_the_hand_on_it(tmp_path: Path) -> None:
    task = tmp_path / "near.toml"
    task.write_text(HANGING.format(x=0.45))
    r = run_cli("plan", str(task), "-o", str(tmp_path / "near"), "--quiet")
    assert r.code == exitcodes.OK, r.out + r.err
    m = json.loads((tmp_path / "near" / "motion.json").read_text())
    held = {h["link"]: h for h in m["holds"]}
    assert sorted(held) == ["foot_l", "foot_r", "hand_r"]
    assert held["hand_r"]["at_m"] == [0.45, -0.3, 1.0] and not held["hand_r"]["orientation"]
    assert max(h["max_drift_m"] for h in held.values()) < 1e-3


def test_a_hold_out_of_reach_is_its_own_status_and_exit_code(tmp_path: Path) -> None:
    task = tmp_path / "far.toml"
    task.write_text(HANGING.format(x=1.6))
    for verb in ("check", "plan"):
        args = ["-o", str(tmp_path / "far"), "--quiet"] if verb == "plan" else []
        r = run_cli(verb, str(task), *args)
        assert r.code == exitcodes.HOLD_NOT_KEPT, (verb, r.out + r.err)
        said = r.out + r.err
        assert "hand_r" in said and "cannot be kept" in said and "start" in said, said
    assert not (tmp_path / "far").exists()


@pytest.mark.parametrize(
    ("body", "says"),
    [
        ('link = "hand_r"', "needs an `object` to carry, or a `place"),
        ('link = "hand_r"\nplace = "there"', "is not a place"),
        ('link = "thorax"\nplace = "start"', "not at the end of a limb"),
        ('link = "hand_r"\nobject = "x"\nplace = "start"', "not both"),
    ],
)
def test_bad_holds_are_refused_with_what_would_do(tmp_path: Path, body: str, says: str) -> None:
    task = tmp_path / "bad.toml"
    task.write_text(f"[[holds]]\n{body}\n")
    r = run_cli("check", str(task))
    assert r.code == exitcodes.INVALID, r.out + r.err
    assert says in r.out + r.err, r.out + r.err


def test_check_gives_the_pelvis_limits_in_metres() -> None:
    """The free root's shift and height are prismatic: `check --json` gives their limits in
    metres (`lower_m`, `upper_m`), not as degrees; a joint's stay in degrees."""
    r = run_cli("check", str(EXAMPLES / "low-reach.toml"), "--json")
    assert r.code == 0, r.err
    table = {d["name"]: d for d in json.loads(r.out)["report"]["figure"]["dof_table"]}
    height = table["pelvis_height"]
    assert height["lower_deg"] is None and height["upper_m"] == 0.0
    assert -0.7 < height["lower_m"] < -0.4  # 0.6 of the standing hip height (0.92 m)
    elbow = table["elbow_r_flexion"]
    assert elbow["lower_deg"] is not None and "lower_m" not in elbow

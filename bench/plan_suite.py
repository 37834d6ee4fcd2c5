"""Whole-plan benchmarks (the planner issue): run with ``.venv/bin/python bench/plan_suite.py``.

1. Every shipped example, planned on one thread: CPU and wall time (the whole plan: search,
   playback, refinement, timing, verification), cells evaluated, collision checks and the time
   of each group.
2. Growth with the number of Cspace groups (report section 13 claims the planner's cost is
   linear in it): the default human in an open room with one obstacle, its DOFs split into
   one-DOF groups, the first N of them (branch by branch) turned by 20 degrees, N = 2 .. 32.
   The time per group should stay flat.

Figures are printed as tables and written to ``bench/out/plan_suite.json``, with the growth
exponents (the slope of log time and log cells against log groups; 1 is linear). Nothing here
is asserted: benchmarks report, tests check.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import manikin

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ["two-apertures", "shelf-lift", "shelf-lift-other", "low-reach", "walk-around", "climb"]

BRANCHES = {
    "torso": [
        "lumbar_flexion",
        "lumbar_lateral",
        "lumbar_rotation",
        "thoracic_flexion",
        "thoracic_lateral",
        "thoracic_rotation",
    ],
    "arm_r": [
        "clavicle_r_elevation",
        "clavicle_r_protraction",
        "shoulder_r_flexion",
        "shoulder_r_abduction",
        "shoulder_r_rotation",
        "elbow_r_flexion",
        "forearm_r_pronation",
        "wrist_r_flexion",
        "wrist_r_deviation",
    ],
    "arm_l": [
        "clavicle_l_elevation",
        "clavicle_l_protraction",
        "shoulder_l_flexion",
        "shoulder_l_abduction",
        "shoulder_l_rotation",
        "elbow_l_flexion",
        "forearm_l_pronation",
        "wrist_l_flexion",
        "wrist_l_deviation",
    ],
    "head": ["neck_flexion", "neck_lateral", "neck_rotation"],
    "leg_r": [
        "hip_r_flexion",
        "hip_r_abduction",
        "hip_r_rotation",
        "knee_r_flexion",
        "ankle_r_dorsiflexion",
        "ankle_r_inversion",
    ],
}


def synthetic_task(n_groups: int) -> str:
    """A task whose plan has ``n_groups`` one-DOF groups (see the module docstring)."""
    moved: list[str] = []
    branches: list[tuple[str, list[str]]] = []
    for name, dofs in BRANCHES.items():
        take = dofs[: max(0, n_groups - len(moved))]
        if not take:
            break
        moved += take
        branches.append((name, take))
    fig = manikin.Figure.human()
    lim = dict(zip(fig.dof_names, fig.limits.tolist(), strict=True))
    rest = dict(zip(fig.dof_names, fig.posture("rest").tolist(), strict=True))
    lines = [
        "[task]",
        f'name = "synthetic-{n_groups}"',
        # Not standing: a leg's groups turn the leg, not the pelvis over a held foot.
        "[figure]",
        "standing = false",
        "[scene.floor]",
        "height_m = 0.0",
        "[[scene.obstacles]]",
        'name = "post"',
        'shape = { type = "box", size_m = [0.2, 0.2, 2.0] }',
        "position_m = [1.5, 1.5, 1.0]",
        "[start]",
        'posture = "rest"',
        "[goal]",
        'posture = "rest"',
        "[goal.angles_deg]",
    ]
    for d in moved:
        lo, hi = lim[d]
        r = rest[d]
        # 20 degrees towards the farther limit, so every moved DOF stays inside its range
        step = math.radians(20.0) if hi - r >= r - lo else -math.radians(20.0)
        lines.append(f"{d} = {math.degrees(r + step):.6f}")
    lines += ["[grouping]", "order = [" + ", ".join(f'"{b}"' for b, _ in branches) + "]"]
    for b, dofs in branches:
        # each moved DOF its own group; the branch's unmoved DOFs stay out of the plan
        lines += ["[[grouping.branch]]", f'name = "{b}"', "groups = " + json.dumps([[d] for d in dofs])]
    lines += ["[planner]", "seed = 1"]
    return "\n".join(lines) + "\n"


def run(task: manikin.Task) -> dict[str, Any]:
    t0, c0 = time.perf_counter(), time.process_time()
    r = manikin.plan(task, threads=1)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    st, tm = r.stats, r.timing
    planned = [
        g
        for g in st["groups"]
        if not g["failed"]
        and g["attempt"] == max(x["attempt"] for x in st["groups"] if x["name"] == g["name"])
    ]
    return {
        "task": task.name,
        "status": r.status,
        "verified": r.verified,
        "wall_s": wall,
        "cpu_s": cpu,
        "compute_s": tm["compute_s"],
        "playback_s": tm["playback_s"],
        "groups": len(planned),
        "tries": len(st["groups"]),
        "cells_evaluated": st["cells_evaluated"],
        "collision_checks": st["collision_checks"],
        "per_stage_s": [(n, a, round(t, 4)) for n, a, t in tm["stages"]],
        "message": r.message,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--groups", default="2,4,8,16,24,32", help="group counts of the growth run")
    ap.add_argument("--skip-examples", action="store_true")
    args = ap.parse_args()
    out: dict[str, Any] = {"examples": [], "growth": []}
    if not args.skip_examples:
        print(
            f"{'example':18} {'status':8} {'CPU s':>7} {'wall s':>7} {'cells':>11} {'checks':>12}  groups (s)"
        )
        for name in EXAMPLES:
            task = manikin.Task.load(ROOT / "examples" / f"{name}.toml")
            r = run(task)
            out["examples"].append(r)
            per = ", ".join(f"{n}{'#' + str(a + 1) if a else ''} {t:.2f}" for n, a, t in r["per_stage_s"])
            print(
                f"{name:18} {r['status']:8} {r['cpu_s']:7.2f} {r['wall_s']:7.2f} {r['cells_evaluated']:11,} "
                f"{r['collision_checks']:12,}  {per}"
            )
            sys.stdout.flush()
    print(
        f"\n{'groups':>6} {'status':8} {'compute s':>9} {'s / group':>9} {'cells':>10} {'cells / group':>13}"
        f" {'us / cell':>9}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for n in [int(x) for x in args.groups.split(",")]:
            p = Path(tmp) / f"synthetic-{n}.toml"
            p.write_text(synthetic_task(n))
            r = run(manikin.Task.load(p))
            out["growth"].append(r)
            g = max(r["groups"], 1)
            if r["message"]:
                print("   ", r["message"])
            print(
                f"{r['groups']:6} {r['status']:8} {r['compute_s']:9.3f} {r['compute_s'] / g:9.4f} "
                f"{r['cells_evaluated']:10,} {r['cells_evaluated'] / g:13,.0f}"
                f" {1e6 * r['compute_s'] / max(r['cells_evaluated'], 1):9.2f}"
            )
            sys.stdout.flush()
    solved = [r for r in out["growth"] if r["status"] == "solved" and r["groups"] > 0]
    if len(solved) >= 2:
        # Least-squares slope of log(y) against log(groups): 1 is linear growth (the report's
        # claim), 2 quadratic.
        xs = [math.log(r["groups"]) for r in solved]

        def slope(ys: list[float]) -> float:
            mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
            sxx = sum((x - mx) ** 2 for x in xs)
            return sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / sxx

        out["growth_exponent"] = {
            "compute_s": slope([math.log(max(r["compute_s"], 1e-9)) for r in solved]),
            "cells_evaluated": slope([math.log(max(r["cells_evaluated"], 1)) for r in solved]),
        }
        e = out["growth_exponent"]
        print(
            f"growth exponent (time ~ groups^k): compute k = {e['compute_s']:.2f}, "
            f"cells k = {e['cells_evaluated']:.2f}"
        )
    dest = ROOT / "bench" / "out"
    dest.mkdir(exist_ok=True)
    (dest / "plan_suite.json").write_text(json.dumps(out, indent=2) + "\n")
    print(f"\nwrote {dest / 'plan_suite.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

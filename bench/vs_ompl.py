"""manikin against OMPL's RRT-Connect with path simplification, with manikin's own collision check
(the planner issue): run with ``.venv/bin/python bench/vs_ompl.py`` (installs nothing: it needs
the ``ompl`` wheel, ``pip install ompl``).

For every shipped example with one goal (the climb, a sequence of moves, is left out), on one
thread:

* manikin plans the task (``manikin.plan``, playback, refinement, timing and verification
  included) ``--manikin-runs`` times: it is deterministic, so the runs differ in time only;
* OMPL plans ``--runs`` times (seeds in sequence from ``--seed``) in the space of the DOFs that
  differ between start and goal (the root's x, y and heading too where the root moves), the
  others held at their start values, bounded by the joint limits; a state is valid where
  ``Task.collides`` finds no contact closer than the task's clearance; motions are checked at
  OMPL's default resolution (1 % of the space's extent) unless ``--resolution`` says otherwise;
  then ``simplifySolution``. The margin is manikin's: the task's clearance, halved until start
  and goal keep it.

Printed per example and planner: runs solved, median CPU seconds (``time.process_time``: the
planner and, for OMPL, its Python validity callbacks), median joint-space path length (rad,
the sum of the L2 steps over the compared DOFs), and for OMPL how many of its paths pass
manikin's own verification (every 0.25 degrees of summed joint change, half the clearance: the
rule manikin's motions are held to). Held limbs are not closed for OMPL's states (a standing
figure's legs keep their start angles while the pelvis moves). Figures go to
``bench/out/vs_ompl.json``. Nothing is asserted: benchmarks report, tests check.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import manikin

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ["two-apertures", "shelf-lift", "shelf-lift-other", "low-reach", "walk-around"]
VALIDATION_STEP_RAD = math.radians(0.25)


def path_length(q: np.ndarray, dofs: np.ndarray) -> float:
    """Joint-space length (rad) of a path of postures ``q`` (rows) over ``dofs``."""
    d = np.diff(q[:, dofs], axis=0)
    return float(np.linalg.norm(d, axis=1).sum())


def plan_manikin(task: manikin.Task, runs: int, dofs: np.ndarray) -> dict[str, Any]:
    times, lengths, solved = [], [], 0
    for _ in range(runs):
        t0 = time.process_time()
        r = manikin.plan(task, threads=1)
        times.append(time.process_time() - t0)
        if r.solved:
            solved += 1
            lengths.append(path_length(r.q, dofs))
    return {
        "runs": runs,
        "solved": solved,
        "cpu_s": statistics.median(times),
        "path_rad": statistics.median(lengths) if lengths else None,
    }


class Space:
    """The compared DOFs of a task as OMPL's real vector space, with manikin's check."""

    def __init__(self, task: manikin.Task) -> None:
        self.task = task
        self.start, self.goal = task.start_q, task.goal_q
        self.dofs = np.nonzero(np.abs(self.goal - self.start) > 1e-9)[0]
        r0, r1 = np.asarray(task.start_root), np.asarray(task.goal_root)
        self.moves_root = bool(np.abs(r1 - r0).max() > 1e-9)
        self.root0, self.root1 = r0, r1
        self.margin = task.clearance_m
        self.checks = 0
        self.margin = self.usable_margin(task.clearance_m)

    def usable_margin(self, requested: float) -> float:
        """manikin's rule for the margin a stage plans with: halved until start and goal keep
        it, 0 below 0.1 mm."""
        ends = [self.point(self.start, self.root0), self.point(self.goal, self.root1)]
        m = requested
        while m > 1e-4 and not all(self.valid(x, margin=m) for x in ends):
            m *= 0.5
        return m if m > 1e-4 else 0.0

    def point(self, q: np.ndarray, root: np.ndarray) -> np.ndarray:
        """The point of the space of a posture and root."""
        return np.concatenate([q[self.dofs], root if self.moves_root else []])

    @property
    def dim(self) -> int:
        return len(self.dofs) + (3 if self.moves_root else 0)

    def full(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The whole posture and root of a point of the space."""
        q = self.start.copy()
        q[self.dofs] = x[: len(self.dofs)]
        root = x[len(self.dofs) :] if self.moves_root else self.root0
        return q, root

    def valid(self, x: np.ndarray, margin: float | None = None) -> bool:
        self.checks += 1
        q, root = self.full(x)
        hit = self.task._inner.collides(
            q[np.newaxis, :], root[np.newaxis, :], self.margin if margin is None else margin, 1
        )
        return not bool(hit[0])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lim = self.task.figure.limits[self.dofs]
        lo, hi = list(lim[:, 0]), list(lim[:, 1])
        if self.moves_root:
            for k in range(2):
                a, b = sorted((self.root0[k], self.root1[k]))
                lo.append(a - 2.0)
                hi.append(b + 2.0)
            lo.append(-math.pi)
            hi.append(math.pi)
        return np.array(lo), np.array(hi)

    def verified(self, path: np.ndarray) -> bool:
        """Whether a path passes manikin's verification rule (see the module docstring)."""
        nj = len(self.dofs)
        for a, b in itertools.pairwise(path):
            n = max(1, math.ceil(np.abs(b[:nj] - a[:nj]).sum() / VALIDATION_STEP_RAD))
            for s in np.linspace(0.0, 1.0, n + 1)[1:]:
                if not self.valid(a + s * (b - a), margin=0.5 * self.margin):
                    return False
        return True


def plan_ompl(task: manikin.Task, runs: int, resolution: float | None, budget_s: float) -> dict[str, Any]:
    from ompl import base as ob
    from ompl import geometric as og

    space = Space(task)
    sp = ob.RealVectorStateSpace(space.dim)
    lo, hi = space.bounds()
    bounds = ob.RealVectorBounds(space.dim)
    for k in range(space.dim):
        bounds.setLow(k, float(lo[k]))
        bounds.setHigh(k, float(hi[k]))
    sp.setBounds(bounds)
    dim = space.dim

    def state_valid(s: Any) -> bool:
        return space.valid(np.fromiter((s[k] for k in range(dim)), float, dim))

    def ends() -> tuple[Any, Any]:
        a, b = sp.allocState(), sp.allocState()
        x0 = space.point(space.start, space.root0)
        x1 = space.point(space.goal, space.root1)
        for k in range(dim):
            a[k], b[k] = float(x0[k]), float(x1[k])
        return a, b

    times, lengths, solved, verified, checks = [], [], 0, 0, []
    for _ in range(runs):
        ss = og.SimpleSetup(sp)
        ss.setStateValidityChecker(state_valid)
        if resolution is not None:
            ss.getSpaceInformation().setStateValidityCheckingResolution(resolution)
        a, b = ends()
        ss.setStartAndGoalStates(a, b)
        ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
        space.checks = 0
        t0 = time.process_time()
        status = ss.solve(budget_s)
        ok = bool(status) and ss.haveExactSolutionPath()
        if ok:
            ss.simplifySolution()
        times.append(time.process_time() - t0)
        checks.append(space.checks)
        if not ok:
            continue
        solved += 1
        p = ss.getSolutionPath()
        pts = np.array([[p.getState(i)[k] for k in range(dim)] for i in range(p.getStateCount())])
        lengths.append(float(np.linalg.norm(np.diff(pts[:, : len(space.dofs)], axis=0), axis=1).sum()))
        verified += space.verified(pts)
    return {
        "runs": runs,
        "solved": solved,
        "cpu_s": statistics.median(times),
        "path_rad": statistics.median(lengths) if lengths else None,
        "verified_by_manikin_rule": verified,
        "median_checks": statistics.median(checks),
        "dim": dim,
        "margin_m": space.margin,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=10, help="OMPL runs per example")
    ap.add_argument("--manikin-runs", type=int, default=3, help="manikin runs per example")
    ap.add_argument("--seed", type=int, default=1, help="OMPL's first seed")
    ap.add_argument("--resolution", type=float, default=None, help="OMPL's motion resolution")
    ap.add_argument("--budget-s", type=float, default=60.0, help="OMPL's time limit per run")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a task override for manikin's runs (as `manikin plan --set`), e.g. planner.heuristic_weight=2",
    )
    ap.add_argument("examples", nargs="*", default=EXAMPLES)
    args = ap.parse_args()
    try:
        from ompl import util as ou
    except ImportError:
        print("vs_ompl: needs OMPL's Python wheel: .venv/bin/pip install ompl", file=sys.stderr)
        return 2
    ou.setLogLevel(ou.LOG_WARN)
    ou.RNG.setSeed(args.seed)
    rows = []
    head = f"{'example':18} {'planner':9} {'solved':>7} {'CPU s':>8} {'path rad':>9} {'verified':>9}"
    print(head)
    overrides = dict(kv.split("=", 1) for kv in args.set)
    for name in args.examples:
        task = manikin.Task.load(ROOT / "examples" / f"{name}.toml")
        dofs = Space(task).dofs
        m = plan_manikin(
            manikin.Task.load(ROOT / "examples" / f"{name}.toml", overrides),
            args.manikin_runs,
            dofs,
        )
        o = plan_ompl(task, args.runs, args.resolution, args.budget_s)
        ratio = o["cpu_s"] / m["cpu_s"]
        for who, r in (("manikin", m), ("ompl", o)):
            length = "-" if r["path_rad"] is None else f"{r['path_rad']:.2f}"
            ver = str(r.get("verified_by_manikin_rule", r["solved"]))
            print(
                f"{name:18} {who:9} {r['solved']:>3}/{r['runs']:<3} {r['cpu_s']:>8.3f} {length:>9} {ver:>9}"
            )
        print(
            f"{'':18} OMPL CPU / manikin CPU = {ratio:.2f} "
            f"({o['dim']} dimensions, margin {o['margin_m'] * 100:.2f} cm)"
        )
        sys.stdout.flush()
        rows.append(
            {
                "example": name,
                "manikin_overrides": overrides,
                "manikin": m,
                "ompl": o,
                "ompl_over_manikin_cpu": ratio,
            }
        )
    out = ROOT / "bench" / "out"
    out.mkdir(parents=True, exist_ok=True)
    (out / "vs_ompl.json").write_text(json.dumps(rows, indent=2) + "\n")
    sys.stdout.flush()
    # OMPL's bindings report leaked references at interpreter exit: leave without that noise.
    os._exit(0)


if __name__ == "__main__":
    raise SystemExit(main())

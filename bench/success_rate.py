"""How often the planner finds a path when there is one (issue 12): run with
``.venv/bin/python bench/success_rate.py`` (``--seeds N``, default 52; ``--kinds`` to pick).

Scenes are generated from a seed, none of them a shipped example, in four kinds a user meets:

- ``clutter``: a right-hand reach to a point in front of the body, between the shoulder's and
  the hip's height, with 3 to 6 boxes around it (none within 12 cm of the target, none in the
  figure's start posture);
- ``slot``: a reach through a horizontal slot in a wall, 4 to 7 cm taller than the forearm is
  thick, to a point 8 to 14 cm behind the wall;
- ``rail``: a reach over a bench and under a rail at head height (a person ducks);
- ``bar``: a reach into an open bin on a table, under a crossbar across the bin's top.

Each scene is planned on one thread with its seed; every success is checked independently with
coal from ``motion.glb`` at every frame and 3 points between (the tests' oracle), every failure
is listed with the planner's reason. Printed: the success rate per kind and in all, the failure
reasons, the median and largest plan time; the figures are also written to
``bench/out/success_rate.json``. The targets are reachable by construction (within arm's reach
of the shoulder, in front of the body) but not proven collision-free: a failure whose reason is
the goal is a case the goal search did not solve. Nothing is asserted here: benchmarks report,
tests check.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import manikin

ROOT = Path(__file__).resolve().parents[1]
KINDS = ["clutter", "slot", "rail", "bar"]


def _box(name: str, size: tuple[float, float, float], at: tuple[float, float, float]) -> str:
    s = ", ".join(f"{v:.3f}" for v in size)
    p = ", ".join(f"{v:.3f}" for v in at)
    shape = f'{{ type = "box", size_m = [{s}] }}'
    return f'[[scene.obstacles]]\nname = "{name}"\nshape = {shape}\nposition_m = [{p}]\n'


def _task(name: str, obstacles: list[str], target: tuple[float, float, float], seed: int) -> str:
    t = ", ".join(f"{v:.3f}" for v in target)
    return (
        f'[task]\nname = "{name}"\n\n[scene.floor]\nheight_m = 0.0\n\n'
        + "\n".join(obstacles)
        + f'\n[start]\nposture = "rest"\n\n[goal]\nposture = "rest"\n[[goal.targets]]\nlink = "hand_r"\n'
        f"position_m = [{t}]\n\n[planner]\nresolution_deg = 6.0\nseed = {seed}\n"
    )


def clutter(rng: random.Random, seed: int) -> str:
    target = (rng.uniform(0.35, 0.55), rng.uniform(-0.40, 0.05), rng.uniform(0.85, 1.35))
    boxes: list[str] = []
    tries = 0
    while len(boxes) < rng.randint(3, 6) and tries < 200:
        tries += 1
        size = (rng.uniform(0.06, 0.2), rng.uniform(0.06, 0.2), rng.uniform(0.06, 0.2))
        at = (rng.uniform(0.3, 0.75), rng.uniform(-0.6, 0.3), rng.uniform(0.6, 1.6))
        # Clear of the target by 12 cm (box surface to point) and of the standing body (x > 0.25).
        gap = max(abs(a - b) - s / 2 for a, b, s in zip(at, target, size, strict=True))
        if gap < 0.12 or at[0] - size[0] / 2 < 0.25:
            continue
        boxes.append(_box(f"box{len(boxes)}", size, at))
    return _task(f"clutter-{seed}", boxes, target, seed)


def slot(rng: random.Random, seed: int) -> str:
    x = rng.uniform(0.38, 0.48)  # the wall's near face
    z = rng.uniform(1.0, 1.25)  # the slot's middle
    h = 0.085 + rng.uniform(0.04, 0.07)  # forearm about 8.5 cm thick at the elbow
    width, depth, y = 1.2, 0.04, rng.uniform(-0.25, -0.1)
    below = _box("wall_below", (depth, width, z - h / 2), (x + depth / 2, 0.0, (z - h / 2) / 2))
    top = 2.0
    above = _box("wall_above", (depth, width, top - z - h / 2), (x + depth / 2, 0.0, (top + z + h / 2) / 2))
    target = (x + depth + rng.uniform(0.08, 0.14), y, z)
    return _task(f"slot-{seed}", [below, above], target, seed)


def rail(rng: random.Random, seed: int) -> str:
    rz = rng.uniform(1.40, 1.50)  # the rail's middle: about head height of a 1.74 m figure
    rx = rng.uniform(0.28, 0.36)
    bench_x = rng.uniform(0.55, 0.65)
    bench_h = rng.uniform(0.7, 0.85)
    rail_box = _box("rail", (0.05, 1.4, 0.05), (rx, 0.0, rz))
    bench = _box("bench", (0.5, 1.4, bench_h), (bench_x + 0.25, 0.0, bench_h / 2))
    target = (bench_x + rng.uniform(0.1, 0.2), rng.uniform(-0.25, -0.05), bench_h + rng.uniform(0.1, 0.2))
    return _task(f"rail-{seed}", [rail_box, bench], target, seed)


def bar(rng: random.Random, seed: int) -> str:
    table_h = rng.uniform(0.7, 0.85)
    bx, by = rng.uniform(0.5, 0.6), rng.uniform(-0.3, -0.15)
    w, d, wall_h, t = rng.uniform(0.3, 0.4), rng.uniform(0.3, 0.4), rng.uniform(0.15, 0.25), 0.02
    table = _box("table", (0.6, 1.2, table_h), (bx + 0.1, 0.0, table_h / 2))
    z0 = table_h + t / 2
    walls = [
        _box("bin_front", (t, w, wall_h), (bx - d / 2, by, z0 + wall_h / 2)),
        _box("bin_back", (t, w, wall_h), (bx + d / 2, by, z0 + wall_h / 2)),
        _box("bin_left", (d, t, wall_h), (bx, by + w / 2, z0 + wall_h / 2)),
        _box("bin_right", (d, t, wall_h), (bx, by - w / 2, z0 + wall_h / 2)),
    ]
    over = (bx + rng.uniform(-0.05, 0.05), by, z0 + wall_h + rng.uniform(0.1, 0.15))
    cross = _box("crossbar", (0.04, w + 0.1, 0.04), over)
    target = (bx + rng.uniform(-0.06, 0.06), by + rng.uniform(-0.05, 0.05), z0 + rng.uniform(0.06, 0.1))
    return _task(f"bar-{seed}", [table, *walls, cross], target, seed)


MAKERS = {"clutter": clutter, "slot": slot, "rail": rail, "bar": bar}


def scene(kind: str, seed: int) -> str:
    """The task text of the scene of `kind` for `seed`."""
    return MAKERS[kind](random.Random(f"{kind}-{seed}"), seed)


def _verify(directory: Path) -> list[Any]:
    sys.path.insert(0, str(ROOT / "python"))
    from tests.test_plan_e2e import verify_glb  # the tests' coal oracle

    return list(verify_glb(directory / "motion.glb")["contacts"])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=52, help="scenes in all, the kinds in turn")
    ap.add_argument("--kinds", default=",".join(KINDS), help="comma-separated kinds")
    ap.add_argument("--keep", type=Path, help="write each scene's task file into this folder")
    args = ap.parse_args()
    kinds = [k for k in args.kinds.split(",") if k]
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.seeds):
            kind = kinds[i % len(kinds)]
            seed = i // len(kinds)
            text = scene(kind, seed)
            path = Path(tmp) / f"{kind}-{seed}.toml"
            path.write_text(text)
            if args.keep:
                args.keep.mkdir(parents=True, exist_ok=True)
                (args.keep / path.name).write_text(text)
            row: dict[str, Any] = {"kind": kind, "seed": seed}
            t0 = time.perf_counter()
            try:
                task = manikin.Task.load(path)
                r = manikin.plan(task, threads=1)
                row["status"], row["reason"] = r.status, r.message
            except manikin.ManikinError as e:
                row["status"], row["reason"] = "task_error", str(e)
                r = None
            row["wall_s"] = round(time.perf_counter() - t0, 2)
            if r is not None and r.status == "solved":
                motion = json.loads(r.motion_json())
                ver = motion["verification"]
                row["verified"] = ver["verified"]
                if not ver["verified"]:
                    row["reason"] = f"the motion failed the final exact check: {ver['first_contact']}"
                row["schemes"] = [s["order"] for s in motion["statistics"]["schemes"]]
                out = Path(tmp) / f"out-{i}"
                r.save(out)
                contacts = _verify(out)
                row["coal_contacts"] = len(contacts)
            rows.append(row)
            verdict = row["status"]
            if row["status"] == "solved":
                verdict = f"solved, verified {row['verified']}, coal contacts {row['coal_contacts']}"
                if len(row["schemes"]) > 1:
                    verdict += f", branch order {row['schemes'][-1]} (scheme {len(row['schemes'])})"
            line = f"{kind:8} seed {seed:3}  {row['wall_s']:6.2f} s  {verdict}  {row.get('reason') or ''}"
            print(line[:200])
    ok = [r for r in rows if r["status"] == "solved" and r.get("verified") and r.get("coal_contacts") == 0]
    print(f"\nsuccess: {len(ok)} of {len(rows)} ({100 * len(ok) / max(1, len(rows)):.0f} %)")
    for k in kinds:
        of = [r for r in rows if r["kind"] == k]
        print(f"  {k:8} {sum(r in ok for r in of)} of {len(of)}")
    fails = [r for r in rows if r not in ok]
    for r in fails:
        print(f"  failed: {r['kind']}-{r['seed']}: {r['status']}: {r.get('reason')}")
    times = [r["wall_s"] for r in rows]
    print(f"plan time: median {statistics.median(times):.2f} s, largest {max(times):.2f} s (one thread)")
    out = ROOT / "bench" / "out"
    out.mkdir(parents=True, exist_ok=True)
    summary = {"scenes": len(rows), "solved_and_verified": len(ok), "rows": rows}
    (out / "success_rate.json").write_text(json.dumps(summary, indent=1))
    print(f"wrote {out / 'success_rate.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Motion quality of every shipped example, before and after the whole-body refinement (report
section 11.4): run with ``.venv/bin/python bench/motion_quality.py``.

For each example the planner runs twice on one thread, with ``[motion] refine`` off (the motion
as the Playback algorithm plays it, at an even pace) and on, and the figures of ``motion.json``'s
``quality`` are printed side by side: duration, each hand's path over its straight line and peak
speed, peak joint speed, speed at the first and last frame (share of the peak), the share of the
moving time with two or more limbs moving, the share of the time with a moving joint within
5 degrees of a limit (and without the DOFs that are near a limit at the start or the goal: the
time the path itself spends there), spectral arc length (SPARC) of the whole-body joint speed, each held
object's largest tilt, the refinement's pull-back draw-back and the peak strength utilization.
The figures are also written to ``bench/out/motion_quality.json``.
Nothing is asserted here: benchmarks report, tests check.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import manikin

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ["two-apertures", "shelf-lift", "shelf-lift-other", "walk-around"]


def figures(q: dict[str, Any]) -> dict[str, Any]:
    hands = q["hands"]
    return {
        "duration_s": round(q["duration_s"], 2),
        "hand_path_ratio": [None if h["path_ratio"] is None else round(h["path_ratio"], 2) for h in hands],
        "hand_peak_m_s": [round(h["peak_speed_m_s"], 2) for h in hands],
        "joint_peak_deg_s": round(q["peak_joint_speed_deg_s"]),
        "start_end_speed_pct": [
            round(100 * q["start_speed_fraction"], 1),
            round(100 * q["end_speed_fraction"], 1),
        ],
        "limbs_together_pct": None if q["simultaneity"] is None else round(100 * q["simultaneity"]),
        "near_limit_pct": round(100 * q["near_limit_fraction"]),
        "near_limit_dofs": [n for n, f in q["near_limit_dofs"] if f >= 0.05],
        "near_limit_en_route_pct": round(100 * q["near_limit_fraction_en_route"]),
        "at_limit_at_ends": q["limit_at_ends_dofs"],
        "sparc": round(q["sparc"], 2),
        "held_tilt_deg": {h["object"]: round(h["max_tilt_deg"]) for h in q["held"]},
    }


def main() -> int:
    out: dict[str, Any] = {}
    for name in EXAMPLES:
        row: dict[str, Any] = {}
        for refine in (False, True):
            task = manikin.Task.load(
                ROOT / "examples" / f"{name}.toml", {"motion.refine": str(refine).lower()}
            )
            t0 = time.perf_counter()
            r = manikin.plan(task, threads=1)
            wall = time.perf_counter() - t0
            motion = json.loads(r.motion_json())
            if not motion.get("quality"):
                print(f"{name}: {r.status}: {r.message}")
                continue
            f = figures(motion["quality"])
            f["wall_s"] = round(wall, 2)
            f["verified"] = motion["verification"]["verified"]
            ref = motion.get("refinement") or {}
            f["refined"] = bool(ref.get("applied"))
            f["draw_back_m"] = ref.get("draw_back_m")
            peak = (motion.get("strength") or {}).get("peak") or {}
            f["peak_utilization"] = None if peak.get("utilization") is None else round(peak["utilization"], 3)
            row["refined" if refine else "played"] = f
        out[name] = row
        print(f"\n{name}")
        keys = list(next(iter(row.values())).keys()) if row else []
        print(f"  {'':22} {'played':>28} {'refined':>28}")
        for k in keys:
            a, b = (str(row.get(x, {}).get(k, "")) for x in ("played", "refined"))
            print(f"  {k:22} {a:>28} {b:>28}")
        sys.stdout.flush()
    dest = ROOT / "bench" / "out"
    dest.mkdir(exist_ok=True)
    (dest / "motion_quality.json").write_text(json.dumps(out, indent=2) + "\n")
    print(f"\nwrote {dest / 'motion_quality.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

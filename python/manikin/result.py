"""Reading a result directory written by ``manikin plan`` (DESIGN 10): ``motion.json`` and
``motion.glb``, checked enough that ``view`` and ``report`` can say plainly what is wrong."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

MOTION_VERSION = 2
"""The ``motion.json`` version this manikin reads and writes (2: the root is the pelvis's full
pose, ``[x_m, y_m, z_m, heading_deg, pitch_deg, roll_deg]``, and the file lists the holds)."""
RENDER_PERCENTS = (0, 25, 50, 75, 100)
"""Where in the motion the report's renders are drawn (per cent of its duration)."""
REPORT_FILES = (
    "joint_angles.png",
    "utilization.png",
    "clearance.png",
    "summary.png",
    "summary.md",
    "ergonomics.png",
    "ergonomics.md",
    *(f"render_{p:03d}.png" for p in RENDER_PERCENTS),
)
"""What ``manikin report`` writes into a report folder (``DIR/report`` by default)."""


class NotAResultError(Exception):
    """The directory is not a readable manikin result; the message names the file and why."""


@dataclass(frozen=True)
class ResultDir:
    """A result directory and its parsed ``motion.json``."""

    path: Path
    motion: dict[str, Any]

    @property
    def glb_path(self) -> Path:
        """``motion.glb``."""
        return self.path / "motion.glb"

    @property
    def json_path(self) -> Path:
        """``motion.json``."""
        return self.path / "motion.json"


def open_result(directory: str | Path, require_glb: bool = True) -> ResultDir:
    """Opens ``directory``; raises :class:`NotAResultError` when it is missing, or its
    ``motion.json`` (or, with ``require_glb``, its ``motion.glb``) is missing or not what
    ``manikin plan`` writes."""
    d = Path(directory)
    if not d.exists():
        raise NotAResultError(f"`{d}` does not exist; give a directory written by `manikin plan -o DIR`")
    if not d.is_dir():
        raise NotAResultError(f"`{d}` is not a directory; give a directory written by `manikin plan -o DIR`")
    js = d / "motion.json"
    if not js.is_file():
        raise NotAResultError(
            f"`{d}` has no motion.json; is it a directory written by `manikin plan -o DIR`?"
        )
    try:
        motion = json.loads(js.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise NotAResultError(f"`{js}` cannot be read as JSON: {e}") from None
    except RecursionError:
        raise NotAResultError(f"`{js}` is nested too deeply to be a manikin motion file") from None
    if not isinstance(motion, dict) or motion.get("format") != "manikin.motion":
        raise NotAResultError(f"`{js}` is not a manikin motion file (its `format` is not manikin.motion)")
    if motion.get("version") != MOTION_VERSION:
        raise NotAResultError(
            f"`{js}` has version {motion.get('version')!r}; this manikin reads version {MOTION_VERSION}"
            " (plan the task again to rewrite it)"
        )
    problem = _shape_problem(motion)
    if problem:
        raise NotAResultError(f"`{js}` is not what `manikin plan` writes: {problem}")
    if not require_glb:
        return ResultDir(d, motion)
    glb = d / "motion.glb"
    if not glb.is_file():
        raise NotAResultError(f"`{d}` has no motion.glb; plan again with `manikin plan TASK -o {d}`")
    try:
        with glb.open("rb") as f:
            head = f.read(12)
    except OSError as e:
        raise NotAResultError(f"`{glb}` cannot be read: {e.strerror}") from None
    if head[:4] != b"glTF":
        raise NotAResultError(f"`{glb}` is not a binary glTF file (it does not start with `glTF`)")
    declared = int.from_bytes(head[8:12], "little") if len(head) >= 12 else -1
    size = glb.stat().st_size
    if declared != size:
        raise NotAResultError(
            f"`{glb}` is {size} bytes but its header says {declared}: it was cut short or added to; "
            f"plan again with `manikin plan TASK -o {d}`"
        )
    return ResultDir(d, motion)


def _number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _numbers(x: Any, n: int, none_ok: bool = False) -> str | None:
    """Why ``x`` is not a list of ``n`` finite numbers (``None`` entries allowed with
    ``none_ok``), or ``None`` when it is."""
    if not isinstance(x, list):
        return f"is {type(x).__name__}, not a list"
    if len(x) != n:
        return f"has {len(x)} values, not {n}"
    for i, v in enumerate(x):
        if not (_number(v) or (none_ok and v is None)):
            return f"[{i}] is {v!r}, not a finite number"
    return None


def _is_int(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


# What the report and the player read of each section, when the section is there: key, test,
# and what was expected (for the error).
_FIELDS: dict[str, list[tuple[str, Callable[[Any], bool], str]]] = {
    "figure.body": [
        ("sex", lambda x: isinstance(x, str), "a string"),
        ("stature_m", _number, "a finite number"),
        ("mass_kg", _number, "a finite number"),
    ],
    "verification": [
        ("verified", lambda x: isinstance(x, bool), "true or false"),
        ("method", lambda x: isinstance(x, str), "a string"),
        (
            "first_contact",
            lambda x: (
                x is None or (isinstance(x, list) and len(x) == 2 and _number(x[0]) and isinstance(x[1], str))
            ),
            "null or [frame, text]",
        ),
    ],
    "strength": [
        # null for a figure from a file: its torque limits are the file's, not a population's
        ("percentile", lambda x: x is None or _number(x), "null or a finite number"),
        ("enforced", lambda x: isinstance(x, bool), "true or false"),
        ("frames_over_capacity", _is_int, "an integer"),
        (
            "peak",
            lambda x: (
                x is None
                or (
                    isinstance(x, dict)
                    and _number(x.get("utilization"))
                    and isinstance(x.get("dof"), str)
                    and _is_int(x.get("frame"))
                )
            ),
            "null or {utilization, dof, frame}",
        ),
    ],
    "statistics.groups[]": [
        ("name", lambda x: isinstance(x, str), "a string"),
        *(
            (k, _is_int, "an integer")
            for k in ("dofs", "cells_evaluated", "cells_free", "collision_checks", "attempt")
        ),
    ],
}


def _fields_problem(motion: dict[str, Any]) -> str | None:
    """The first field of a section the report reads that is missing or of the wrong kind."""
    fig = motion.get("figure") or {}
    stats = motion.get("statistics") or {}
    groups = stats.get("groups", [])
    if not isinstance(groups, list):
        return "`statistics.groups` is not a list"
    sections: list[tuple[str, Any, str]] = [
        ("figure.body", fig.get("body"), "figure.body"),
        ("verification", motion.get("verification"), "verification"),
        ("strength", motion.get("strength"), "strength"),
    ] + [("statistics.groups[]", g, f"statistics.groups[{i}]") for i, g in enumerate(groups)]
    for spec, section, where in sections:
        if not section:
            continue
        if not isinstance(section, dict):
            return f"`{where}` is {type(section).__name__}, not an object"
        for key, test, expected in _FIELDS[spec]:
            if key not in section and key in ("first_contact", "peak"):
                continue
            if key not in section:
                return f"`{where}.{key}` is missing (expected {expected})"
            if not test(section[key]):
                return f"`{where}.{key}` is {section[key]!r}, expected {expected}"
    return None


def _shape_problem(motion: dict[str, Any]) -> str | None:
    """What in ``motion`` is not as ``manikin plan`` writes it (the keys ``view`` and ``report``
    read), naming the key; ``None`` when all is well."""
    if not isinstance(motion.get("task"), str):
        return "`task` is missing or not a string"
    dofs = motion.get("dofs")
    if not isinstance(dofs, list):
        return "`dofs` is missing or not a list"
    for i, d in enumerate(dofs):
        if not isinstance(d, dict) or not isinstance(d.get("name"), str):
            return f"`dofs[{i}]` has no `name`"
        for k in ("lower_deg", "upper_deg"):
            if k in d and not _number(d[k]):
                return f"`dofs[{i}].{k}` is {d[k]!r}, not a finite number"
    frames = motion.get("frames")
    if not isinstance(frames, list):
        return "`frames` is missing or not a list"
    for key in ("figure", "strength", "quality", "refinement", "verification", "statistics", "units"):
        if key in motion and motion[key] is not None and not isinstance(motion[key], dict):
            return f"`{key}` is {type(motion[key]).__name__}, not an object"
    n = len(dofs)
    last = -math.inf
    for i, f in enumerate(frames):
        if not isinstance(f, dict):
            return f"`frames[{i}]` is {type(f).__name__}, not an object"
        t = f.get("time_s")
        if not isinstance(t, (int, float)) or not _number(t):
            return f"`frames[{i}].time_s` is {t!r}, not a finite number"
        if t < last:
            return f"`frames[{i}].time_s` ({t}) is before the frame before it"
        last = t
        why = _numbers(f.get("q_deg"), n)
        if why:
            return f"`frames[{i}].q_deg` {why} (the file lists {n} DOFs)"
        if "root" in f and (why := _numbers(f["root"], 6)):
            return f"`frames[{i}].root` {why}"
        for k in ("clearance_m", "obstacle_clearance_m", "floor_clearance_m"):
            if k in f and f[k] is not None and not _number(f[k]):
                return f"`frames[{i}].{k}` is {f[k]!r}, not a finite number"
        for k in ("torque_nm", "utilization"):
            if k in f and f[k] is not None and (why := _numbers(f[k], n, none_ok=True)):
                return f"`frames[{i}].{k}` {why}"
    return _fields_problem(motion)

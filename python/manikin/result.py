"""Reading a result directory written by ``manikin plan`` (DESIGN 10): ``motion.json`` and
``motion.glb``, checked enough that ``view`` and ``report`` can say plainly what is wrong."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

RENDER_PERCENTS = (0, 25, 50, 75, 100)
"""Where in the motion the report's renders are drawn (per cent of its duration)."""
REPORT_FILES = (
    "joint_angles.png",
    "utilization.png",
    "clearance.png",
    "summary.png",
    "summary.md",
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
    if not isinstance(motion, dict) or motion.get("format") != "manikin.motion":
        raise NotAResultError(f"`{js}` is not a manikin motion file (its `format` is not manikin.motion)")
    if motion.get("version") != 1:
        raise NotAResultError(f"`{js}` has version {motion.get('version')!r}; this manikin reads version 1")
    for key in ("dofs", "frames"):
        if not isinstance(motion.get(key), list):
            raise NotAResultError(f"`{js}` has no `{key}` list")
    if not require_glb:
        return ResultDir(d, motion)
    glb = d / "motion.glb"
    if not glb.is_file():
        raise NotAResultError(f"`{d}` has no motion.glb; plan again with `manikin plan TASK -o {d}`")
    try:
        with glb.open("rb") as f:
            head = f.read(4)
    except OSError as e:
        raise NotAResultError(f"`{glb}` cannot be read: {e.strerror}") from None
    if head != b"glTF":
        raise NotAResultError(f"`{glb}` is not a binary glTF file (it does not start with `glTF`)")
    return ResultDir(d, motion)

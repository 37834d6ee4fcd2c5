"""Files written whole or not at all: the Python side's one way of writing a file the user
keeps (job records, batch tables, the exported player, URDF and its meshes)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def write_atomic(path: Path, data: bytes | str) -> None:
    """Writes ``data`` to ``path`` through a temporary file in the same folder, flushed to disk
    and renamed over ``path``: a reader (or a process killed meanwhile) sees the old file or the
    new one, never part of one. Creates the folder."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(raw)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise

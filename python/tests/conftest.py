"""Shared fixtures: the examples folder and a runner for the ``manikin`` command."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
EXAMPLE_NAMES = ["two-apertures", "shelf-lift", "shelf-lift-other", "walk-around", "low-reach"]


@dataclass
class Run:
    code: int
    out: str
    err: str


def run_cli(*args: str, cwd: Path | None = None) -> Run:
    """Runs ``manikin`` as the user does: the installed command, in a fresh process."""
    exe = Path(sys.executable).parent / "manikin"
    env = {**os.environ, "COLUMNS": "250"}  # no line wrapping, so tests can match messages
    p = subprocess.run([str(exe), *args], capture_output=True, text=True, cwd=cwd, env=env, timeout=300)
    return Run(p.returncode, p.stdout, p.stderr)


@pytest.fixture(scope="session")
def planned(tmp_path_factory: pytest.TempPathFactory) -> Callable[[str], Path]:
    """``planned(name)``: the result directory of ``manikin plan`` on an example, planned once
    per test session."""
    cache: dict[str, Path] = {}

    def get(name: str) -> Path:
        if name not in cache:
            out = tmp_path_factory.mktemp(name)
            r = run_cli("plan", str(EXAMPLES / f"{name}.toml"), "-o", str(out / "result"), "--quiet")
            assert r.code == 0, (r.code, r.out, r.err)
            cache[name] = out / "result"
        return cache[name]

    return get

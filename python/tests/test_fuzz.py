"""Fuzzing (hypothesis): the task parser and its checks, ``--set`` overrides, OBJ and STL loading
and the reading of ``motion.json`` take mutated and random input and either accept it or raise
manikin's own typed errors; nothing else escapes (no panic, no TypeError, no hang).

A short run is part of the tests; a longer one is ``MANIKIN_FUZZ_EXAMPLES=5000 .venv/bin/pytest
-q python/tests/test_fuzz.py`` (the examples per fuzzer). Inputs that once broke something are
kept in ``CORPUS`` and always tried."""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import manikin
from manikin import report
from manikin.result import NotAResultError, open_result

from .conftest import EXAMPLES, run_cli

EXAMPLES_N = int(os.environ.get("MANIKIN_FUZZ_EXAMPLES", "40"))
FUZZ = settings(
    max_examples=EXAMPLES_N,
    deadline=None,
    derandomize=EXAMPLES_N <= 40,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
BASE = (EXAMPLES / "two-apertures.toml").read_text()
ERRORS = (manikin.ManikinError,)

# Values that broke something once, with the key they went to (issue 16's cases).
CORPUS = [
    ("planner.playback_frames", "100000000"),
    ("planner.playback_frames", "9223372036854775807"),
    ("planner.time_budget_s", "1e20"),
    ("goal.targets[0].position_m", "[1e308, 0.0, 1.0]"),
    ("goal.targets[0].position_m", "[1e200, 0.0, 1.0]"),
    ("task.name", '"a$^$b"'),
    ("task.name", '"[/bold]"'),
    ("task.description", '"\\u001b[31mred"'),
]

KEYS = [
    "figure.stature_m",
    "figure.mass_kg",
    "figure.sex",
    "planner.resolution_deg",
    "planner.t_steps",
    "planner.clearance_m",
    "planner.seed",
    "planner.playback_frames",
    "planner.time_budget_s",
    "planner.max_cells_evaluated",
    "planner.max_grid_cells",
    "motion.refine",
    "strength.percentile",
    "strength.comfort_weight",
    "start.root.position_m",
    "goal.targets[0].position_m",
    "goal.targets[0].orientation_deg",
    "scene.obstacles[0].position_m",
    "scene.obstacles[0].shape.size_m",
    "task.name",
]
NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.sampled_from([0, -1, 1e-300, 1e300, 2**63 - 1, 2**64]),
)


def _toml_value(x: Any) -> str:
    if isinstance(x, float):
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return repr(x)
    return str(x)


VALUES = st.one_of(
    NUMBERS.map(_toml_value),
    st.lists(NUMBERS, min_size=0, max_size=5).map(lambda v: "[" + ", ".join(_toml_value(x) for x in v) + "]"),
    st.text(max_size=20).map(json.dumps),
    st.sampled_from(["true", "false", '"female"', '"grid"', "{}", "[[1]]", '""']),
)


def _edit(data: bytes, edits: list[tuple[int, bytes]]) -> bytes:
    """`data` with each `(at, piece)` written over it at `at`."""
    out = bytearray(data)
    for at, piece in edits:
        out[at : at + len(piece)] = piece
    return bytes(out)


def _load(path: Path, overrides: dict[str, str] | None = None) -> None:
    """Loads and checks a task: accepted, or a manikin error."""
    try:
        task = manikin.Task.load(path, overrides)
    except ERRORS:
        return
    task.check()


@pytest.mark.parametrize("key,value", CORPUS)
def test_the_corpus_gets_clear_errors_or_works(key: str, value: str) -> None:
    _load(EXAMPLES / "two-apertures.toml", {key: value})


@FUZZ
@given(st.dictionaries(st.sampled_from(KEYS), VALUES, max_size=3))
def test_overrides_never_escape_as_anything_but_a_manikin_error(overrides: dict[str, str]) -> None:
    _load(EXAMPLES / "two-apertures.toml", overrides)


@FUZZ
@given(
    st.lists(
        st.tuples(st.integers(min_value=0, max_value=len(BASE) - 1), st.binary(min_size=0, max_size=4)),
        min_size=1,
        max_size=6,
    )
)
def test_mutated_task_files_never_escape(tmp_path: Path, edits: list[tuple[int, bytes]]) -> None:
    path = tmp_path / "t.toml"
    path.write_bytes(_edit(BASE.encode(), edits))
    _load(path)


MESH_TASK = """
[task]
name = "mesh"
[[scene.obstacles]]
name = "thing"
shape = {{ type = "mesh", file = "{file}" }}
position_m = [1.0, 0.0, 0.0]
[start]
posture = "rest"
[goal]
posture = "rest"
angles_deg = {{ elbow_r_flexion = 30.0 }}
"""
OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"


@FUZZ
@given(
    st.sampled_from(["obj", "stl"]),
    st.one_of(
        st.binary(max_size=300),
        st.lists(
            st.tuples(st.integers(min_value=0, max_value=len(OBJ) - 1), st.binary(max_size=3)), max_size=5
        ).map(lambda edits: _edit(OBJ.encode(), edits)),
    ),
)
def test_random_and_mutated_meshes_never_escape(tmp_path: Path, ext: str, data: bytes) -> None:
    (tmp_path / f"m.{ext}").write_bytes(data)
    task = tmp_path / "t.toml"
    task.write_text(MESH_TASK.format(file=f"m.{ext}"))
    _load(task)


@pytest.fixture(scope="module")
def a_result(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("fuzz") / "r"
    r = run_cli("plan", str(EXAMPLES / "walk-around.toml"), "-o", str(out), "--quiet")
    assert r.code == 0, r.err
    return out


def _mutations() -> st.SearchStrategy[list[tuple[list[str | int], Any]]]:
    paths = st.lists(
        st.one_of(
            st.sampled_from(
                [
                    "frames",
                    "q_deg",
                    "time_s",
                    "root",
                    "dofs",
                    "quality",
                    "strength",
                    "task",
                    "figure",
                    "utilization",
                    "version",
                    "frame_time_s",
                    "verification",
                ]
            ),
            st.integers(0, 3),
        ),
        min_size=1,
        max_size=4,
    )
    values = st.one_of(
        st.none(),
        st.text(max_size=5),
        NUMBERS,
        st.lists(st.integers(), max_size=3),
        st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
        st.just("__delete__"),
    )
    return st.lists(st.tuples(paths, values), min_size=1, max_size=4)


def _apply(doc: Any, path: list[str | int], value: Any) -> None:
    node = doc
    for k in path[:-1]:
        if isinstance(node, dict) and isinstance(k, str) and k in node:
            node = node[k]
        elif isinstance(node, list) and isinstance(k, int) and k < len(node):
            node = node[k]
        else:
            return
    last = path[-1]
    if isinstance(node, dict) and isinstance(last, str):
        if value == "__delete__":
            node.pop(last, None)
        else:
            node[last] = value
    elif isinstance(node, list) and isinstance(last, int) and last < len(node):
        if value == "__delete__":
            node.pop(last)
        else:
            node[last] = value


@FUZZ
@given(_mutations())
def test_tampered_motion_json_is_refused_or_read(
    tmp_path: Path, a_result: Path, edits: list[tuple[list[str | int], Any]]
) -> None:
    d = tmp_path / "r"
    if d.exists():
        shutil.rmtree(d)
    shutil.copytree(a_result, d)
    doc = json.loads((d / "motion.json").read_text())
    for path, value in edits:
        _apply(doc, path, value)
    (d / "motion.json").write_text(json.dumps(doc))
    try:
        result = open_result(d)
    except NotAResultError:
        return
    # Accepted: what the report reads from it is read without error.
    motion = result.motion
    report.summary_lines(motion)
    if motion.get("quality"):
        report.quality_lines(motion)


# Tampered sections the fuzzer found the report reading without a check.
TAMPERED = [
    ({"verification": {"": 0}}, "verification.verified"),
    ({"strength": {"": 0}}, "strength.percentile"),
    (
        {"strength": {"percentile": 50, "enforced": True, "frames_over_capacity": 0, "peak": 3}},
        "strength.peak",
    ),
    ({"statistics": {"groups": [{"name": "a"}]}}, "statistics.groups[0].dofs"),
    ({"figure": {"body": {"sex": "male"}}}, "figure.body.stature_m"),
]


@pytest.mark.parametrize("change,key", TAMPERED)
def test_tampered_sections_are_refused_naming_the_key(
    tmp_path: Path, a_result: Path, change: dict[str, Any], key: str
) -> None:
    d = tmp_path / "r"
    shutil.copytree(a_result, d)
    doc = json.loads((d / "motion.json").read_text())
    doc.update(change)
    (d / "motion.json").write_text(json.dumps(doc))
    with pytest.raises(NotAResultError, match=key.replace("[", r"\[").replace("]", r"\]")):
        open_result(d)
    r = run_cli("report", str(d))
    assert r.code == 12 and key in r.err, (r.code, r.err)

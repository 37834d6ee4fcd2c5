"""``manikin report``: the PNG plots and the one-page summary of a planned example."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from manikin import exitcodes, report

from .conftest import run_cli


def test_report_writes_images_of_the_expected_size(planned: Callable[[str], Path], tmp_path: Path) -> None:
    out = tmp_path / "report"
    r = run_cli("report", str(planned("shelf-lift")), "-o", str(out))
    assert r.code == 0, r.err
    sizes = {
        "joint_angles.png": report.PLOT_PX,
        "utilization.png": report.PLOT_PX,
        "clearance.png": report.PLOT_PX,
        "summary.png": report.PAGE_PX,
    }
    for name, size in sizes.items():
        with Image.open(out / name) as im:
            assert im.format == "PNG" and im.size == size, (name, im.size)
            px = np.asarray(im.convert("L"), dtype=float)
        # Not empty: a good share of the page is ink (lines, text), and it is not all one colour.
        ink = float((px < 200).mean())
        assert 0.005 < ink < 0.6, (name, ink)
    md = (out / "summary.md").read_text()
    for word in ("shelf-lift", "verification", "collision-free", "cells evaluated", "strength"):
        assert word in md, word
    for word in ("quality", "SPARC", "limbs together", "refinement", "before"):
        assert word in md, word
    # Renders of the figure in its scene: the size of a plot, drawn, and the figure moves.
    renders = []
    for pct in (0, 25, 50, 75, 100):
        with Image.open(out / f"render_{pct:03d}.png") as im:
            assert im.size == report.PLOT_PX
            px = np.asarray(im.convert("RGB"), dtype=float)
        skin = (np.abs(px - np.array([0xD9, 0xA2, 0x7A])) < 25).all(axis=2)
        assert skin.mean() > 0.003, (pct, skin.mean())
        renders.append(skin)
    assert (renders[0] != renders[-1]).mean() > 0.001


def test_report_defaults_to_the_result_folder_and_runs_again(planned: Callable[[str], Path]) -> None:
    d = planned("two-apertures")
    for _ in range(2):
        r = run_cli("report", str(d))
        assert r.code == 0, r.err
    assert sorted(p.name for p in (d / "report").iterdir()) == sorted(report.FILES)


def test_report_refuses_a_folder_of_other_files(planned: Callable[[str], Path], tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    r = run_cli("report", str(planned("two-apertures")), "-o", str(tmp_path))
    assert r.code == exitcodes.OUTPUT_EXISTS
    assert (tmp_path / "notes.txt").read_text() == "mine"
    assert not (tmp_path / "summary.png").exists()


def test_planning_again_removes_the_earlier_bvh_and_report(tmp_path: Path) -> None:
    """A re-plan that finds no path must not leave the earlier plan's BVH and report behind,
    as if they described it; it says what it removed."""
    from .conftest import EXAMPLES

    d = tmp_path / "r"
    task = str(EXAMPLES / "walk-around.toml")
    assert run_cli("plan", task, "-o", str(d), "--quiet").code == 0
    assert run_cli("report", str(d)).code == 0
    assert (d / "motion.bvh").is_file() and (d / "report" / "summary.png").is_file()
    (d / "report" / "my-notes.txt").write_text("mine")
    r = run_cli("plan", task, "-o", str(d), "--quiet", "--set", "planner.max_cells_evaluated=50")
    assert r.code == exitcodes.BUDGET
    assert not (d / "motion.bvh").exists()
    assert "removed the earlier plan's motion.bvh" in r.out
    assert "removed the earlier plan's report/" in r.out
    assert sorted(p.name for p in (d / "report").iterdir()) == ["my-notes.txt"]  # theirs stays


def test_report_where_report_is_a_file(planned: Callable[[str], Path], tmp_path: Path) -> None:
    import shutil

    d = tmp_path / "r"
    shutil.copytree(planned("two-apertures"), d, ignore=shutil.ignore_patterns("report"))
    (d / "report").write_text("not a folder")
    r = run_cli("report", str(d))
    assert r.code == exitcodes.OUTPUT_EXISTS and "not a directory" in r.err
    assert (d / "report").read_text() == "not a folder"


def test_a_cut_glb_leaves_the_plots_and_says_why_there_is_no_render(
    planned: Callable[[str], Path], tmp_path: Path
) -> None:
    src = planned("two-apertures")
    d = tmp_path / "cut"
    shutil.copytree(src, d)
    glb = (d / "motion.glb").read_bytes()
    (d / "motion.glb").write_bytes(glb[: len(glb) // 2])
    r = run_cli("report", str(d), "-o", str(tmp_path / "rep"))
    assert r.code == 0, r.err
    with Image.open(tmp_path / "rep" / "render_050.png") as im:
        px = np.asarray(im.convert("RGB"), dtype=float)
    skin = (np.abs(px - np.array([0xD9, 0xA2, 0x7A])) < 25).all(axis=2)
    assert skin.mean() == 0.0
    assert (tmp_path / "rep" / "joint_angles.png").stat().st_size > 1000


TAMPERED = {
    "frames a string": (lambda m: m.update(frames="x"), "`frames`"),
    "a frame without q_deg": (lambda m: m["frames"][0].pop("q_deg"), "frames[0].q_deg"),
    "q_deg too short": (lambda m: m["frames"][1].update(q_deg=[0.0, 1.0]), "frames[1].q_deg"),
    "a string for a number": (lambda m: m["frames"][2]["q_deg"].__setitem__(3, "1"), "frames[2].q_deg"),
    "time null": (lambda m: m["frames"][0].update(time_s=None), "frames[0].time_s"),
    "time going back": (lambda m: m["frames"][5].update(time_s=-1.0), "frames[5].time_s"),
    "no task": (lambda m: m.pop("task"), "`task`"),
    "a DOF without a name": (lambda m: m["dofs"].__setitem__(0, 5), "dofs[0]"),
    "utilization too short": (lambda m: m["frames"][2].update(utilization=[0.1]), "frames[2].utilization"),
    "strength a list": (lambda m: m.update(strength=[1]), "`strength`"),
    "root too short": (lambda m: m["frames"][0].update(root=[0.0, 0.0]), "frames[0].root"),
    "a NaN clearance": (lambda m: m["frames"][0].update(clearance_m="nan"), "frames[0].clearance_m"),
}


@pytest.mark.parametrize("case", list(TAMPERED))
def test_a_tampered_motion_json_is_refused_naming_the_key(
    planned: Callable[[str], Path], tmp_path: Path, case: str
) -> None:
    """report and view --export-html read motion.json by its shape: a tampered file is refused
    (exit 12) with the key that is wrong, never an internal error."""
    d = tmp_path / "r"
    shutil.copytree(planned("two-apertures"), d, ignore=shutil.ignore_patterns("report"))
    motion = json.loads((d / "motion.json").read_text())
    change, key = TAMPERED[case]
    change(motion)
    (d / "motion.json").write_text(json.dumps(motion))
    for args in (("report", str(d)), ("view", str(d), "--export-html", str(tmp_path / "p.html"))):
        r = run_cli(*args)
        assert r.code == exitcodes.NOT_A_RESULT, (case, args[0], r.code, r.err)
        assert key in r.err, (case, r.err)
    assert not (d / "report").exists() and not (tmp_path / "p.html").exists()


def test_deeply_nested_json_and_a_cut_glb_are_refused(planned: Callable[[str], Path], tmp_path: Path) -> None:
    d = tmp_path / "r"
    shutil.copytree(planned("two-apertures"), d, ignore=shutil.ignore_patterns("report"))
    glb = (d / "motion.glb").read_bytes()
    (d / "motion.glb").write_bytes(glb[: len(glb) // 2])
    r = run_cli("view", str(d), "--export-html", str(tmp_path / "p.html"))
    assert r.code == exitcodes.NOT_A_RESULT and "cut short" in r.err, (r.code, r.err)
    (d / "motion.json").write_text("[" * 100_000 + "]" * 100_000)
    r = run_cli("report", str(d))
    assert r.code == exitcodes.NOT_A_RESULT and "nested too deeply" in r.err, (r.code, r.err)

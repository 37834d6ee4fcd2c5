"""``manikin report``: the PNG plots and the one-page summary of a planned example."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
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

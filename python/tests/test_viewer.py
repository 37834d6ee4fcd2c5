"""The browser player and ``manikin view``: a Playwright test (playwright-core driving Debian's
chromium, ``viewer/tests/player.mjs``) on a planned example, served by ``manikin view`` and as
an exported single HTML file opened from disk; ``motion.glb`` of every example against the
Khronos glTF validator; and ``view``'s errors and exit codes."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from manikin import exitcodes

from .conftest import EXAMPLE_NAMES, ROOT, run_cli

VIEWER = ROOT / "viewer"
NODE = shutil.which("node") or "node"


def _node(script: str, *args: str, timeout: float = 180) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [NODE, str(VIEWER / "tests" / script), *args],
        capture_output=True,
        text=True,
        cwd=VIEWER,
        timeout=timeout,
    )


@pytest.fixture(scope="module")
def served(planned: Callable[[str], Path]) -> Iterator[str]:
    """``manikin view`` on the lift (it has strength data to colour by), its address."""
    exe = Path(sys.executable).parent / "manikin"
    p = subprocess.Popen(
        [str(exe), "view", str(planned("shelf-lift")), "--no-browser"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "COLUMNS": "250"},
    )
    try:
        assert p.stdout is not None
        line = p.stdout.readline()
        err = p.stderr.read() if p.poll() is not None and p.stderr else ""
        assert "http://127.0.0.1:" in line, (line, err)
        yield line[line.index("http://") :].split()[0]
    finally:
        p.terminate()
        p.wait(timeout=10)


def _check_player(url: str, shots: Path) -> dict[str, object]:
    r = _node("player.mjs", url, str(shots))
    assert r.returncode == 0, r.stderr + r.stdout
    out: dict[str, object] = json.loads(r.stdout.strip().splitlines()[-1])
    assert (shots / "player.png").stat().st_size > 10_000
    return out


def test_player_served_by_manikin_view(served: str, tmp_path: Path) -> None:
    out = _check_player(served, tmp_path)
    assert out["plots"] == 3  # angles, utilization (the lift has strength data), clearance
    assert isinstance(out["scrub_changed_pixels"], int) and out["scrub_changed_pixels"] >= 200


def test_view_serves_only_the_player_and_the_result(served: str) -> None:
    import urllib.error
    import urllib.request

    with urllib.request.urlopen(served + "result/motion.json") as r:
        assert json.loads(r.read())["format"] == "manikin.motion"
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(served + "result/motion.csv")
    assert e.value.code == 404


def test_exported_html_plays_from_disk(planned: Callable[[str], Path], tmp_path: Path) -> None:
    page = tmp_path / "lift.html"
    r = run_cli("view", str(planned("shelf-lift")), "--export-html", str(page))
    assert r.code == 0, r.err
    html = page.read_text()
    assert 'id="manikin-data"' in html and "<script" in html
    out = _check_player(page.as_uri(), tmp_path / "shots")
    assert out["plots"] == 3


def test_export_html_refuses_an_existing_file(planned: Callable[[str], Path], tmp_path: Path) -> None:
    page = tmp_path / "mine.html"
    page.write_text("my notes")
    r = run_cli("view", str(planned("two-apertures")), "--export-html", str(page))
    assert r.code == exitcodes.OUTPUT_EXISTS
    assert "--force" in r.err
    assert page.read_text() == "my notes"


def test_view_of_a_directory_that_is_not_a_result(tmp_path: Path) -> None:
    r = run_cli("view", str(tmp_path / "nope"))
    assert r.code == exitcodes.NOT_A_RESULT and "does not exist" in r.err
    (tmp_path / "motion.json").write_text("{not json")
    r = run_cli("view", str(tmp_path), "--no-browser")
    assert r.code == exitcodes.NOT_A_RESULT and "cannot be read as JSON" in r.err
    empty = {"format": "manikin.motion", "version": 2, "task": "t", "dofs": [], "frames": []}
    (tmp_path / "motion.json").write_text(json.dumps(empty))
    r = run_cli("view", str(tmp_path), "--no-browser")
    assert r.code == exitcodes.NOT_A_RESULT and "no motion.glb" in r.err


def test_view_without_a_built_player(planned: Callable[[str], Path], tmp_path: Path) -> None:
    exe = Path(sys.executable).parent / "manikin"
    env = {**os.environ, "MANIKIN_VIEWER_DIST": str(tmp_path / "empty"), "COLUMNS": "250"}
    p = subprocess.run(
        [str(exe), "view", str(planned("two-apertures")), "--export-html", str(tmp_path / "x.html")],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert p.returncode == exitcodes.NO_PLAYER, p.stderr
    assert "not built" in p.stderr
    assert not (tmp_path / "x.html").exists()


@pytest.mark.parametrize("name", EXAMPLE_NAMES)
def test_glb_passes_the_khronos_validator(name: str, planned: Callable[[str], Path]) -> None:
    r = _node("validate-glb.mjs", str(planned(name) / "motion.glb"))
    report = json.loads(r.stdout)
    errors = [m for m in report["issues"]["messages"] if m["severity"] == 0]
    assert report["issues"]["numErrors"] == 0, errors
    assert r.returncode == 0
    assert report["info"]["animationCount"] == 1
    assert report["info"]["totalVertexCount"] > 1000


def test_exported_html_survives_markup_in_the_result(planned: Callable[[str], Path], tmp_path: Path) -> None:
    """User strings (the task name, what touched what) go into the page's JSON: markup in them
    must neither end the data element nor change how it is read."""
    src = planned("two-apertures")
    d = tmp_path / "result"
    d.mkdir()
    shutil.copy(src / "motion.glb", d / "motion.glb")
    motion = json.loads((src / "motion.json").read_text())
    nasty = 'x <!--<script> </script> & "quoted" \u2028'
    motion["task"] = nasty
    (d / "motion.json").write_text(json.dumps(motion))
    page = tmp_path / "nasty.html"
    r = run_cli("view", str(d), "--export-html", str(page))
    assert r.code == 0, r.err
    html = page.read_text()
    start = html.index('<script id="manikin-data" type="application/json">')
    body = html[start:].split(">", 1)[1]
    data, _ = body.split("</script>", 1)
    assert "<" not in data and ">" not in data and "&" not in data
    assert json.loads(data)["motion"]["task"] == nasty
    out = _check_player(page.as_uri(), tmp_path / "shots")
    assert out["plots"] == 3


def test_view_refuses_requests_for_another_host(served: str) -> None:
    import urllib.error
    import urllib.request

    req = urllib.request.Request(served + "result/motion.json", headers={"Host": "attacker.example:80"})
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(req)
    assert e.value.code == 403


def test_the_server_drops_idle_clients_and_keeps_serving(
    planned: Callable[[str], Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Idle connections are dropped after the socket timeout and clients that vanish mid-answer
    print nothing; meanwhile a request is answered from the bytes read at start, even when the
    file on disk is swapped for a link."""
    import socket
    import threading
    import urllib.request

    from manikin import view
    from manikin.result import open_result

    d = tmp_path / "r"
    shutil.copytree(planned("two-apertures"), d, ignore=shutil.ignore_patterns("report"))
    monkeypatch.setattr(view, "SOCKET_TIMEOUT_S", 0.5)
    monkeypatch.setattr(view, "player_html", lambda: d / "timing.json")
    result = open_result(d)
    want = result.json_path.read_bytes()
    stop = threading.Event()
    urls: list[str] = []
    server = threading.Thread(
        target=view.serve,
        args=(result,),
        kwargs={"open_browser": False, "on_ready": urls.append, "stop": stop},
        daemon=True,
    )
    server.start()
    while not urls:
        stop.wait(0.05)
    host, port = urls[0].split("//")[1].rstrip("/").split(":")
    secret = tmp_path / "secret.txt"
    secret.write_text("not for the browser")
    result.json_path.unlink()
    result.json_path.symlink_to(secret)
    idle = [socket.create_connection((host, int(port))) for _ in range(40)]
    try:
        got = urllib.request.urlopen(urls[0] + "result/motion.json", timeout=10).read()
        assert got == want
        # An idle client is dropped: its socket reads end (b"") once the server closes it.
        idle[0].settimeout(10)
        assert idle[0].recv(1) == b""
        # A client that asks and vanishes.
        s = socket.create_connection((host, int(port)))
        s.sendall(f"GET /result/motion.glb HTTP/1.1\r\nHost: {host}:{port}\r\n\r\n".encode())
        s.close()
        assert urllib.request.urlopen(urls[0] + "result/motion.json", timeout=10).read() == want
    finally:
        for c in idle:
            c.close()
        stop.set()
        server.join(timeout=10)
    assert not server.is_alive()


def _tamper_page(page: Path, change: Callable[[dict[str, Any]], None]) -> None:
    """Edits the result embedded in an exported page (as a file that reached the player
    without ``manikin view`` would be), keeping the page's escaping of markup characters."""
    html = page.read_text()
    marker = '<script id="manikin-data" type="application/json">'
    head, rest = html.split(marker, 1)
    data, tail = rest.split("</script>", 1)
    embedded = json.loads(data)
    change(embedded)
    text = json.dumps(embedded).replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    page.write_text(head + marker + text + "</script>" + tail)


def _cut_glb(e: dict[str, Any]) -> None:
    import base64

    glb = base64.b64decode(e["glb_base64"])
    e["glb_base64"] = base64.b64encode(glb[: len(glb) // 2]).decode()


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        (lambda e: e["motion"]["frames"][3].__setitem__("q_deg", "x"), "`frames[3].q_deg` is string"),
        (lambda e: e["motion"]["frames"][2]["q_deg"].pop(), "`frames[2].q_deg` has 38 values, not 39"),
        (lambda e: e["motion"]["frames"][5].__setitem__("time_s", None), "`frames[5].time_s` is null"),
        (lambda e: e["motion"]["frames"][1]["root"].__setitem__(2, "1.0"), '`frames[1].root` [2] is "1.0"'),
        (lambda e: e["motion"].__setitem__("task", 7), "`task` is missing or not a string"),
        (lambda e: e["motion"].__setitem__("version", 3), "version 3"),
        (_cut_glb, "motion.glb is"),
        (lambda e: e.__setitem__("glb_base64", "AAAA"), "not a binary glTF file"),
    ],
)
def test_the_player_refuses_what_it_cannot_read_naming_the_key(
    planned: Callable[[str], Path], tmp_path: Path, change: Callable[[dict[str, Any]], None], needle: str
) -> None:
    """The player checks what it is given itself (a page or files that did not come through
    ``manikin view``): a tampered ``motion.json`` or a cut ``motion.glb`` is refused with a
    message naming the key and what was expected, not a blank page or a script error."""
    page = tmp_path / "page.html"
    r = run_cli("view", str(planned("two-apertures")), "--export-html", str(page))
    assert r.code == 0, r.err
    _tamper_page(page, change)
    p = _node("load-state.mjs", page.as_uri())
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["state"] == "error", out
    assert needle in out["message"], out
    assert out["page_errors"] == [], out


def test_the_player_still_loads_an_untouched_page(planned: Callable[[str], Path], tmp_path: Path) -> None:
    page = tmp_path / "page.html"
    assert run_cli("view", str(planned("two-apertures")), "--export-html", str(page)).code == 0
    _tamper_page(page, lambda e: None)
    p = _node("load-state.mjs", page.as_uri())
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["state"] == "ready", out

"""``manikin view``: the browser player (``viewer/``) on a result directory.

:func:`serve` serves the built player and the result's ``motion.json`` and ``motion.glb`` on
127.0.0.1 (nothing else of the directory, and nothing to other machines); :func:`export_html`
writes one self-contained HTML file, the player with the result embedded, that works offline
from disk. The player only plays the files; it plans nothing.
"""

from __future__ import annotations

import base64
import http.server
import json
import os
import sys
import threading
import webbrowser
from collections.abc import Callable
from pathlib import Path

from manikin.files import write_atomic
from manikin.result import NotAResultError, ResultDir

SOCKET_TIMEOUT_S = 10.0
"""A client that sends nothing for this long is dropped (s)."""
MAX_CLIENTS = 32
"""Requests served at once; more wait their turn."""
BACKLOG = 128
"""Connections the system queues before the server accepts them."""

PLAYER_ENV = "MANIKIN_VIEWER_DIST"
"""Environment variable naming the built player's folder (default: ``viewer/dist`` of the
source tree this package is installed from)."""


class PlayerMissingError(Exception):
    """The built player (``index.html``) is not where it should be."""


PACKAGED_PLAYER = Path(__file__).resolve().parent / "player" / "index.html"
"""Where a wheel carries the built player (``scripts/wheel`` puts it there)."""


def player_html() -> Path:
    """The built player's ``index.html`` (the folder :data:`PLAYER_ENV` names, else the one the
    wheel carries, else ``viewer/dist`` of the source tree); raises :class:`PlayerMissingError`
    when it is absent."""
    env = os.environ.get(PLAYER_ENV)
    if not env and PACKAGED_PLAYER.is_file():
        return PACKAGED_PLAYER
    folder = Path(env) if env else Path(__file__).resolve().parents[2] / "viewer" / "dist"
    page = folder / "index.html"
    if not page.is_file():
        raise PlayerMissingError(
            f"the browser player is not built (no {page}); run `scripts/setup`, which builds it with npm"
            + (f", or point {PLAYER_ENV} at a built player" if not env else "")
        )
    return page


def export_html(result: ResultDir, out: Path) -> int:
    """Writes the player with ``result`` embedded to ``out``; returns the bytes written.

    The caller refuses an existing ``out`` (nothing is overwritten silently)."""
    page = player_html().read_text(encoding="utf-8")
    glb = base64.b64encode(result.glb_path.read_bytes()).decode("ascii")
    data = json.dumps({"motion": result.motion, "glb_base64": glb}, separators=(",", ":"))
    # Inside <script>, "</script" ends the element and "<!--" changes how it is read: no "<",
    # ">" or "&" may appear. They can only be inside JSON strings, where \u escapes mean the same.
    data = data.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    tag = f'<script id="manikin-data" type="application/json">{data}</script>\n'
    marker = "</body>"
    if marker not in page:
        raise PlayerMissingError(f"{player_html()} has no </body>: rebuild the player with `scripts/setup`")
    html = page.replace(marker, tag + marker, 1).encode("utf-8")
    write_atomic(out, html)
    return len(html)


def _has_display() -> bool:
    """Whether a graphical browser can open: on Linux and the BSDs only with a display (a
    terminal browser would take over the terminal the server prints to)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _read_once(path: Path) -> bytes:
    """The file's bytes, read when the server starts; a link is not followed (a file swapped for
    a link while serving changes nothing: the bytes are already read)."""
    if path.is_symlink():
        raise NotAResultError(f"`{path}` is a symbolic link; manikin view does not follow links")
    try:
        return path.read_bytes()
    except OSError as e:
        raise NotAResultError(f"`{path}` cannot be read: {e.strerror or e}") from None


def _handler(page: Path, result: ResultDir, port: list[int]) -> type[http.server.BaseHTTPRequestHandler]:
    files: dict[str, tuple[bytes, str]] = {}
    for route, path, kind in (
        ("/", page, "text/html; charset=utf-8"),
        ("/result/motion.json", result.json_path, "application/json"),
        ("/result/motion.glb", result.glb_path, "model/gltf-binary"),
    ):
        files[route] = (_read_once(path), kind)
    files["/index.html"] = files["/"]

    class Handler(http.server.BaseHTTPRequestHandler):
        timeout = SOCKET_TIMEOUT_S

        def do_GET(self) -> None:
            # Only pages of this server may read it: a foreign site reaching 127.0.0.1 through a
            # rebound host name sends its own name in Host.
            if self.headers.get("Host") not in (f"127.0.0.1:{port[0]}", f"localhost:{port[0]}"):
                self.send_error(403, "this server answers only http://127.0.0.1 and http://localhost")
                return
            path = self.path.split("?", 1)[0]
            entry = files.get(path)
            if entry is None:
                self.send_error(404, "the player serves only itself and the result's motion files")
                return
            body = entry[0]
            self.send_response(200)
            self.send_header("Content-Type", entry[1])
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            try:
                self.wfile.write(body)
            except (BrokenPipeError, ConnectionResetError):
                pass  # the client went away: nothing to tell anyone

        def log_message(self, format: str, *args: object) -> None:
            pass

    return Handler


class _Server(http.server.ThreadingHTTPServer):
    """A threading server with a normal backlog, at most :data:`MAX_CLIENTS` requests served at
    once, and quiet about clients that disconnect or time out."""

    request_queue_size = BACKLOG
    daemon_threads = True

    def __init__(self, address: tuple[str, int], handler: type[http.server.BaseHTTPRequestHandler]) -> None:
        super().__init__(address, handler)
        self._slots = threading.BoundedSemaphore(MAX_CLIENTS)

    def process_request(self, request: object, client_address: object) -> None:
        self._slots.acquire()
        try:
            super().process_request(request, client_address)  # type: ignore[arg-type]
        except BaseException:
            self._slots.release()
            raise

    def process_request_thread(self, request: object, client_address: object) -> None:
        try:
            super().process_request_thread(request, client_address)  # type: ignore[arg-type]
        finally:
            self._slots.release()

    def handle_error(self, request: object, client_address: object) -> None:
        kind = sys.exc_info()[0]
        if kind is not None and issubclass(kind, (ConnectionError, TimeoutError)):
            return
        super().handle_error(request, client_address)  # type: ignore[arg-type]


def serve(
    result: ResultDir,
    port: int = 0,
    open_browser: bool = True,
    on_ready: Callable[[str], None] | None = None,
    stop: threading.Event | None = None,
) -> None:
    """Serves the player and ``result`` on 127.0.0.1:``port`` (0: a free port) until ``stop`` is
    set or the process is interrupted. ``on_ready`` receives the address once it listens."""
    page = player_html()
    bound = [port]
    server = _Server(("127.0.0.1", port), _handler(page, result, bound))
    bound[0] = int(server.server_address[1])
    url = f"http://127.0.0.1:{bound[0]}/"
    if on_ready is not None:
        on_ready(url)
    if open_browser and _has_display():
        try:
            webbrowser.get().open(url)
        except webbrowser.Error:
            pass
    if stop is not None:
        stop_event = stop

        def watch() -> None:
            stop_event.wait()
            server.shutdown()

        threading.Thread(target=watch, daemon=True).start()
    try:
        server.serve_forever(poll_interval=0.2)
    finally:
        server.server_close()

"""The viewer's small local HTTP server (``shelfrelay view``).

Endpoints:

- ``GET /``: the page; ``GET /static/NAME``: its assets (``static/``).
- ``GET /api/layouts``: the shipped layouts, the strategies, the limits, and whether a trace was
  given on the command line.
- ``GET /api/trace``: that trace (404 if none).
- ``POST /api/simulate`` (JSON body ``{"layout": NAME}`` or ``{"map": TEXT, "fmt": "map"|"toml",
  "name": NAME}``, plus ``strategy``, ``robots``, ``seed``): runs :func:`shelfrelay.simulate` with
  ``trace=True`` and answers the trace.

A bad request gets a 4xx answer ``{"error": message}``; any other failure a 500 with the same
shape. Every request is handled in its own thread (``ThreadingHTTPServer``) and no exception ends
the server.
"""

from __future__ import annotations

import json
import mimetypes
import sys
import threading
import traceback
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any
from urllib.parse import urlsplit

import shelfrelay
from shelfrelay import _core
from shelfrelay.exceptions import InternalError, ShelfrelayError
from shelfrelay.viewer import STATIC_DIR

__all__ = [
    "MAX_BODY",
    "MAX_CELLS",
    "MAX_CONCURRENT",
    "MAX_ROBOTS",
    "MAX_ROBOT_STEPS",
    "MAX_STEPS",
    "RequestError",
    "ViewerServer",
    "make_server",
    "simulate_request",
]

#: Largest request body accepted (bytes).
MAX_BODY = 1_000_000
#: Most robots a simulation request may ask for.
MAX_ROBOTS = 200
#: Largest layout (width x height cells) a simulation request may use.
MAX_CELLS = 250_000
#: Step budget (`max_steps`) of every simulation the server runs.
MAX_STEPS = 200_000
#: Robot-steps budget of one simulation (robots x steps): bounds the size of a trace, so the
#: step budget of a request is ``min(MAX_STEPS, MAX_ROBOT_STEPS // robots)``.
MAX_ROBOT_STEPS = 2_000_000
#: Simulations running at once; further requests wait for a slot.
MAX_CONCURRENT = 2
#: Requests that may wait for a slot; beyond that the server answers 503 at once.
MAX_WAITING = 32
#: Seconds a request waits for a slot before a 503.
SLOT_WAIT = 60.0
# A too-large body is read and dropped up to this size (so the client gets the 413), then the
# connection is closed.
_DRAIN_LIMIT = 16_000_000
_SEED_MAX = 2**64 - 1


class RequestError(Exception):
    """A request the server refuses: its HTTP status and the message for ``{"error": ...}``."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


def _int_field(body: dict[str, Any], key: str, default: int | None, lo: int, hi: int) -> int:
    """A whole-number field of a request body, checked against ``lo..hi``."""
    v = body.get(key, default)
    if v is None:
        raise RequestError(400, f"missing {key!r}")
    if isinstance(v, bool) or not isinstance(v, int):
        raise RequestError(400, f"{key} must be a whole number, got {json.dumps(v)}")
    if not lo <= v <= hi:
        raise RequestError(400, f"{key} must be from {lo} to {hi}, got {v}")
    return v


_slots = threading.BoundedSemaphore(MAX_CONCURRENT)
_waiting_lock = threading.Lock()
_waiting = 0


def _run_in_slot(fn: Any) -> Any:
    """Runs ``fn`` when one of the :data:`MAX_CONCURRENT` simulation slots is free: memory stays
    bounded however many requests arrive; a request that cannot get a slot gets a 503."""
    global _waiting
    with _waiting_lock:
        if _waiting >= MAX_WAITING:
            raise RequestError(503, f"the server is busy ({MAX_WAITING} simulations waiting); try again")
        _waiting += 1
    try:
        got = _slots.acquire(timeout=SLOT_WAIT)
    finally:
        with _waiting_lock:
            _waiting -= 1
    if not got:
        raise RequestError(503, f"the server is busy: no simulation slot in {SLOT_WAIT:.0f} s; try again")
    try:
        return fn()
    finally:
        _slots.release()


def simulate_request(body: Any) -> str:
    """Runs the simulation a ``POST /api/simulate`` body asks for and returns its trace JSON.

    Raises:
        RequestError: the body is not a valid request (400) or the simulation would be too big.
        ShelfrelayError: the core refused the input (unknown layout or strategy, bad map, ...).
    """
    if not isinstance(body, dict):
        raise RequestError(400, "the request body must be a JSON object")
    known = {"layout", "map", "fmt", "name", "strategy", "robots", "seed"}
    unknown = sorted(set(body) - known)
    if unknown:
        raise RequestError(
            400, f"unknown field(s) {', '.join(unknown)}; allowed: {', '.join(sorted(known))}"
        )
    strategy = body.get("strategy", "cooperative")
    if not isinstance(strategy, str):
        raise RequestError(400, f"strategy must be a string, got {json.dumps(strategy)}")
    robots = _int_field(body, "robots", None, 1, MAX_ROBOTS)
    seed = _int_field(body, "seed", 1, 0, _SEED_MAX)
    if "map" in body:
        text = body["map"]
        fmt = body.get("fmt", "map")
        name = body.get("name", "uploaded")
        if not isinstance(text, str) or not text.strip():
            raise RequestError(400, "map must be the non-empty text of a map or TOML layout")
        if fmt not in ("map", "toml"):
            raise RequestError(400, f"fmt must be \"map\" or \"toml\", got {json.dumps(fmt)}")
        if not isinstance(name, str) or not name:
            name = "uploaded"
        layout = shelfrelay.Layout.from_text(text, fmt=fmt, name=name[:100])
    else:
        name = body.get("layout")
        if not isinstance(name, str):
            raise RequestError(
                400,
                "give 'layout' (one of " + ", ".join(_core.layout_names()) + ") or 'map' "
                "(the text of a map or TOML file)",
            )
        # Only shipped names here: a path would read files of the server's machine.
        layout = shelfrelay.Layout.named(name)
    cells = layout.width * layout.height
    if cells > MAX_CELLS:
        raise RequestError(
            400,
            f"layout {layout.name!r} is too big for the viewer: {layout.width} x {layout.height} "
            f"= {cells} cells, the limit is {MAX_CELLS}",
        )
    max_steps = min(MAX_STEPS, MAX_ROBOT_STEPS // robots)
    result = _run_in_slot(
        lambda: shelfrelay.simulate(
            layout=layout, strategy=strategy, robots=robots, seed=seed, trace=True,
            max_steps=max_steps,
        )
    )
    if result.trace_json is None:
        raise InternalError("the simulation returned no trace although one was asked for")
    return result.trace_json


def layouts_info() -> list[dict[str, Any]]:
    """The shipped layouts for the page's form: name, size, cargo, destinations, parking."""
    out = []
    for name in _core.layout_names():
        lay = _core.Layout.named(name)
        out.append(
            {
                "name": name,
                "width": lay.width,
                "height": lay.height,
                "cargo": lay.cargo,
                "destinations": len(lay.destinations),
                "parking": len(lay.parking),
                "description": lay.description,
            }
        )
    return out


class ViewerServer(ThreadingHTTPServer):
    """The HTTP server, holding the trace given on the command line (if any)."""

    daemon_threads = True
    # The listen backlog: socketserver's default of 5 resets connections under a burst of clients.
    request_queue_size = 128

    def __init__(
        self,
        address: tuple[str, int],
        trace_text: str | None = None,
        trace_name: str | None = None,
        verbose: bool = False,
    ) -> None:
        self.trace_text = trace_text
        self.trace_name = trace_name
        self.verbose = verbose
        super().__init__(address, Handler)

    @property
    def url(self) -> str:
        """The page's address, ``http://127.0.0.1:PORT/``."""
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/"


class Handler(BaseHTTPRequestHandler):
    """Answers one request; see the module doc for the endpoints."""

    server: ViewerServer
    server_version = "shelfrelay-viewer"
    protocol_version = "HTTP/1.1"

    # -- plumbing

    def log_message(self, format: str, *args: Any) -> None:
        """Logs requests only with ``--verbose`` (the default keeps the terminal quiet)."""
        if self.server.verbose:
            super().log_message(format, *args)

    def send_bytes(self, status: int, data: bytes, content_type: str, extra: dict[str, str] | None = None) -> None:
        """Sends one complete answer."""
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(data)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        for k, v in (extra or {}).items():
            self.send_header(k, v)
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(data)

    def send_json(self, status: int, obj: Any) -> None:
        """Sends ``obj`` as JSON."""
        self.send_bytes(status, json.dumps(obj).encode("utf-8"), "application/json; charset=utf-8")

    def send_error_json(self, status: int, message: str) -> None:
        """Sends ``{"error": message}`` with a 4xx/5xx status."""
        self.send_json(status, {"error": message})

    def guarded(self, fn: Any) -> None:
        """Runs one endpoint; turns every exception into a JSON error answer."""
        try:
            self.check_host()
            fn()
        except RequestError as e:
            self.reply_error(e.status, e.message)
        except InternalError as e:
            self.reply_error(500, f"internal error: {e}")
        except ShelfrelayError as e:
            self.reply_error(400, str(e))
        except (BrokenPipeError, ConnectionResetError):
            self.close_connection = True
        except Exception as e:  # noqa: BLE001 (the server must survive any failure)
            traceback.print_exc(file=sys.stderr)
            self.reply_error(500, f"internal error: {type(e).__name__}: {e}")

    def reply_error(self, status: int, message: str) -> None:
        """Sends an error answer (then closes the connection: an unread body may follow) unless
        the connection is already gone."""
        self.close_connection = True
        try:
            self.send_error_json(status, message)
        except OSError:
            self.close_connection = True

    def check_host(self) -> None:
        """Refuses requests for another host name (a DNS-rebinding page cannot reach us)."""
        host = (self.headers.get("Host") or "").strip().lower()
        name = host.rsplit(":", 1)[0] if not host.startswith("[") else host.split("]")[0] + "]"
        if name not in ("127.0.0.1", "localhost", "[::1]", ""):
            raise RequestError(403, f"this server answers requests for 127.0.0.1 only, not {host!r}")

    def read_body(self) -> bytes:
        """The request body, at most :data:`MAX_BODY` bytes (413 beyond, 411 without a length)."""
        length_text = self.headers.get("Content-Length")
        if self.headers.get("Transfer-Encoding", "").lower() == "chunked" or length_text is None:
            self.close_connection = True
            raise RequestError(411, "the request needs a Content-Length header")
        try:
            length = int(length_text)
        except ValueError:
            self.close_connection = True
            raise RequestError(400, f"bad Content-Length {length_text!r}") from None
        if length < 0:
            self.close_connection = True
            raise RequestError(400, f"bad Content-Length {length_text!r}")
        if length > MAX_BODY:
            self.close_connection = True
            left = min(length, _DRAIN_LIMIT)
            while left > 0:
                chunk = self.rfile.read(min(65536, left))
                if not chunk:
                    break
                left -= len(chunk)
            raise RequestError(
                413, f"the request body is too large: {length} bytes, the limit is {MAX_BODY}"
            )
        return self.rfile.read(length)

    # -- endpoints

    def do_GET(self) -> None:
        """``GET`` endpoints."""
        self.guarded(self.get)

    def do_HEAD(self) -> None:
        """``HEAD``: as ``GET`` without the body."""
        self.guarded(self.get)

    def do_POST(self) -> None:
        """``POST`` endpoints."""
        self.guarded(self.post)

    def do_PUT(self) -> None:
        """Not allowed."""
        self.guarded(self.not_allowed)

    do_DELETE = do_PATCH = do_PUT

    def not_allowed(self) -> None:
        """405 for a method no endpoint takes."""
        self.close_connection = True
        raise RequestError(405, f"method {self.command} is not allowed here")

    def get(self) -> None:
        """Serves the page, its assets, the layout list and the command line's trace."""
        path = urlsplit(self.path).path
        if path in ("/", "/index.html"):
            self.send_static("index.html")
        elif path.startswith("/static/"):
            self.send_static(path[len("/static/"):])
        elif path == "/api/layouts":
            self.send_json(
                200,
                {
                    "layouts": layouts_info(),
                    "strategies": _core.strategy_names(),
                    "limits": {
                        "max_robots": MAX_ROBOTS,
                        "max_cells": MAX_CELLS,
                        "max_steps": MAX_STEPS,
                        "max_robot_steps": MAX_ROBOT_STEPS,
                        "max_body": MAX_BODY,
                    },
                    "trace": self.server.trace_text is not None,
                    "trace_name": self.server.trace_name,
                    "version": shelfrelay.__version__,
                },
            )
        elif path == "/api/trace":
            if self.server.trace_text is None:
                raise RequestError(404, "no trace was given on the command line (shelfrelay view TRACE.json)")
            self.send_bytes(200, self.server.trace_text.encode("utf-8"), "application/json; charset=utf-8")
        elif path == "/api/simulate":
            raise RequestError(405, "use POST for /api/simulate")
        else:
            raise RequestError(404, f"no such page: {path}")

    def post(self) -> None:
        """Runs a simulation (``/api/simulate``)."""
        path = urlsplit(self.path).path
        if path != "/api/simulate":
            self.read_body()
            raise RequestError(404, f"no such endpoint: POST {path}")
        raw = self.read_body()
        ctype = (self.headers.get("Content-Type") or "").split(";")[0].strip().lower()
        if ctype != "application/json":
            # Other pages' forms cannot send application/json without asking first (CORS).
            raise RequestError(415, f"the body must be JSON (Content-Type application/json), not {ctype or 'none'!r}")
        try:
            body = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise RequestError(400, f"the request body is not valid JSON: {e}") from None
        trace = simulate_request(body)
        self.send_bytes(200, trace.encode("utf-8"), "application/json; charset=utf-8")

    def send_static(self, name: str) -> None:
        """One file of ``static/`` (nothing outside it)."""
        target = (STATIC_DIR / name).resolve()
        if target.parent != STATIC_DIR or not target.is_file():
            raise RequestError(404, f"no such file: {name}")
        ctype = {
            ".js": "text/javascript; charset=utf-8",
            ".css": "text/css; charset=utf-8",
            ".html": "text/html; charset=utf-8",
        }.get(target.suffix) or mimetypes.guess_type(target.name)[0] or "application/octet-stream"
        self.send_bytes(200, target.read_bytes(), ctype)


def make_server(
    port: int = 8765,
    trace_text: str | None = None,
    trace_name: str | None = None,
    host: str = "127.0.0.1",
    verbose: bool = False,
) -> ViewerServer:
    """A viewer server listening on ``host:port`` (port 0: a free port); call ``serve_forever``.

    Raises:
        ShelfrelayError: the port cannot be used (in use, or not allowed).
    """
    try:
        return ViewerServer((host, port), trace_text=trace_text, trace_name=trace_name, verbose=verbose)
    except OSError as e:
        raise ShelfrelayError(
            f"cannot listen on {host}:{port}: {e.strerror or e}; choose another --port (0 picks a free one)"
        ) from None

"""The viewer server's request handler: one HTTP request of ``shelfrelay view``'s server (see
:mod:`shelfrelay.viewer.server` for the endpoints): the host and token checks, reading a body
within its limits, the routes, and the answers (a file, a trace in blocks, a live run streamed
chunk by chunk, a static asset). Uses :mod:`shelfrelay.viewer.api` for what a request may ask.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import secrets
import socket
import sys
import tempfile
import time
import traceback
from http.server import BaseHTTPRequestHandler
from typing import Any
from urllib.parse import parse_qs, urlsplit

import shelfrelay
from shelfrelay import _core
from shelfrelay.exceptions import InternalError, ShelfrelayError
from shelfrelay.viewer import SCRIPTS, STATIC_DIR, parse_json
from shelfrelay.viewer.api import (
    _clip,
    MAX_BODY,
    MAX_CELLS,
    MAX_ROBOTS,
    MAX_ROBOT_STEPS,
    MAX_STEPS,
    MAX_STREAM_STEPS,
    RequestError,
    STREAM_FLUSH,
    _start_in_slot,
    layouts_info,
    params_info,
    parse_request,
    simulate_request,
    with_orders,
)

#: The header (or query parameter ``token``) carrying the server's token on ``/api/`` requests.
TOKEN_HEADER = "X-Shelfrelay-Token"
# A too-large body is read and dropped up to this size (so the client gets the 413), then the
# connection is closed.
_DRAIN_LIMIT = 16_000_000
_HOST = re.compile(r"(?:127\.0\.0\.1|localhost|\[::1\])(?::[0-9]{1,5})?")
_LENGTH = re.compile(r"[0-9]{1,15}")
# Bytes of a trace file read and sent at once.
_BLOCK = 1 << 20
# The files GET /static/NAME serves: only these names, looked up, never joined into a path.
_STATIC_TYPES = {
    ".js": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".html": "text/html; charset=utf-8",
}
_STATIC_FILES = {name: STATIC_DIR / name for name in ("index.html", "style.css", *SCRIPTS)}


class Handler(BaseHTTPRequestHandler):
    """Answers one request; see the module doc for the endpoints."""

    #: The :class:`~shelfrelay.viewer.server.ViewerServer` that made this handler (not imported:
    #: the server module imports this one).
    server: Any
    server_version = "shelfrelay-viewer"
    protocol_version = "HTTP/1.1"

    # -- plumbing

    def log_message(self, format: str, *args: Any) -> None:
        """Logs requests only with ``--verbose`` (the default keeps the terminal quiet)."""
        if self.server.verbose:
            super().log_message(format, *args)

    def send_bytes(self, status: int, data: bytes, content_type: str, extra: dict[str, str] | None = None) -> None:
        """Sends one complete answer; the client has ``io_timeout`` seconds to take it."""
        self.server.watch(self.connection, self.server.io_timeout)
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(data)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        # The page's address holds the token: never send it on as a Referer.
        self.send_header("Referrer-Policy", "no-referrer")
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
        """Runs one endpoint; turns every exception into a JSON error answer. Then the client has
        ``io_timeout`` seconds for its next request."""
        try:
            self.check_host()
            self.check_token()
            fn()
        except RequestError as e:
            self.reply_error(e.status, e.message)
        except InternalError as e:
            self.reply_error(500, f"internal error: {e}")
        except ShelfrelayError as e:
            self.reply_error(400, str(e))
        except (ConnectionError, TimeoutError):
            self.close_connection = True
        except Exception as e:  # noqa: BLE001 (the server must survive any failure)
            traceback.print_exc(file=sys.stderr)
            self.reply_error(500, f"internal error ({type(e).__name__}); the server's terminal shows the details")
        finally:
            self.server.watch(self.connection, self.server.io_timeout)

    def reply_error(self, status: int, message: str) -> None:
        """Sends an error answer (then closes the connection: an unread body may follow) unless
        the connection is already gone."""
        self.close_connection = True
        try:
            self.send_error_json(status, message)
        except OSError:
            self.close_connection = True

    def check_host(self) -> None:
        """Refuses requests for another host name (a DNS-rebinding page cannot reach us): exactly
        one Host header, naming 127.0.0.1, localhost or [::1] with an optional port."""
        hosts = self.headers.get_all("Host") or []
        if len(hosts) != 1:
            raise RequestError(400, f"the request needs exactly one Host header, it has {len(hosts)}")
        host = hosts[0].strip().lower()
        if not host:
            raise RequestError(400, "the Host header is empty")
        if not _HOST.fullmatch(host):
            raise RequestError(
                403, f"this server answers requests for 127.0.0.1, localhost and [::1] only, not {_clip(host)}"
            )

    def check_token(self) -> None:
        """Refuses an ``/api/`` request without the server's token (403): in the header
        :data:`TOKEN_HEADER` or the query parameter ``token``. The page and its static files
        need none (they hold no token: the page reads it from its own address)."""
        parts = urlsplit(self.path)
        if not parts.path.startswith("/api/"):
            return
        given = self.headers.get_all(TOKEN_HEADER) or parse_qs(parts.query).get("token") or []
        if len(given) != 1 or not secrets.compare_digest(given[0].strip().encode(), self.server.token.encode()):
            self.close_connection = True
            raise RequestError(
                403,
                "this request needs the server's token: open the address shelfrelay view printed "
                f"(http://127.0.0.1:PORT/?token=...), or send it as the header {TOKEN_HEADER}",
            )

    def read_body(self) -> bytes:
        """The request body, at most :data:`MAX_BODY` bytes: exactly one Content-Length of digits
        0-9 (411 without one, 400 for anything else, 413 beyond the limit)."""
        lengths = self.headers.get_all("Content-Length") or []
        if "Transfer-Encoding" in self.headers or not lengths:
            self.close_connection = True
            raise RequestError(411, "the request needs a Content-Length header (and no Transfer-Encoding)")
        text = lengths[0].strip()
        if len(lengths) > 1 or not _LENGTH.fullmatch(text):
            self.close_connection = True
            shown = ", ".join(_clip(v, 20) for v in lengths)
            raise RequestError(400, f"bad Content-Length {shown}: give one, a whole number of bytes in digits 0-9")
        length = int(text)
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
        raw = self.rfile.read(length)
        if len(raw) < length:
            self.close_connection = True
            raise ConnectionResetError("the client sent less than its Content-Length")
        return raw

    def client_gone(self) -> bool:
        """Whether the client has closed its connection (looked at without waiting or reading)."""
        flags = getattr(socket, "MSG_DONTWAIT", None)
        if flags is None:
            return False
        try:
            return self.connection.recv(1, socket.MSG_PEEK | flags) == b""
        except BlockingIOError:
            return False
        except OSError:
            return True

    def admit(self) -> None:
        """Lets a simulation run only while its client is there and the answers waiting for
        their clients stay under ``max_pending`` bytes (503 otherwise)."""
        if self.client_gone():
            raise ConnectionResetError("the client went away before its simulation ran")
        srv = self.server
        if srv.pending >= srv.max_pending:
            raise RequestError(
                503,
                f"the server is busy: {srv.pending // 1_000_000} MB of answers wait for their clients "
                f"(the limit is {srv.max_pending // 1_000_000} MB); try again",
            )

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
        if self.headers.get("Content-Length", "0").strip() != "0" or "Transfer-Encoding" in self.headers:
            # A body this request does not read must not be taken for the next request.
            self.close_connection = True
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
                    "params": params_info(),
                    "limits": {
                        "max_robots": MAX_ROBOTS,
                        "max_cells": MAX_CELLS,
                        "max_steps": MAX_STEPS,
                        "max_robot_steps": MAX_ROBOT_STEPS,
                        "max_stream_steps": MAX_STREAM_STEPS,
                        "max_body": MAX_BODY,
                    },
                    "trace": self.server.trace_bytes is not None or self.server.trace_path is not None,
                    "trace_name": self.server.trace_name,
                    "version": shelfrelay.__version__,
                },
            )
        elif path == "/api/trace":
            if self.server.trace_path is not None:
                self.send_file(self.server.trace_path)
                return
            if self.server.trace_bytes is None:
                raise RequestError(404, "no trace was given on the command line (shelfrelay view TRACE.json)")
            self.send_bytes(200, self.server.trace_bytes, "application/json; charset=utf-8")
        elif path == "/api/simulate":
            raise RequestError(405, "use POST for /api/simulate")
        else:
            raise RequestError(404, f"no such page: {_clip(path)}")

    def post(self) -> None:
        """Runs a simulation (``/api/simulate``)."""
        path = urlsplit(self.path).path
        if path != "/api/simulate":
            self.read_body()
            raise RequestError(404, f"no such endpoint: POST {_clip(path)}")
        raw = self.read_body()
        self.server.watch(self.connection, None)  # the request is in: no deadline while we work
        ctype = (self.headers.get("Content-Type") or "").split(";")[0].strip().lower()
        if ctype != "application/json":
            # Other pages' forms cannot send application/json without asking first (CORS).
            raise RequestError(415, f"the body must be JSON (Content-Type application/json), not {_clip(ctype or 'none')}")
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise RequestError(400, "the request body is not valid JSON: it is not UTF-8 text") from None
        body = parse_json(text, "the request body")
        if isinstance(body, dict) and body.get("stream") is True:
            self.send_live_run(parse_request(body))
            return
        data = simulate_request(body, admit=self.admit, gone=self.client_gone)
        if self.client_gone():
            raise ConnectionResetError("the client went away during its simulation")
        with self.server.holding(len(data)):
            self.send_bytes(200, data, "application/json; charset=utf-8")

    def send_file(self, path: str) -> None:
        """A version 2 trace file, sent a block at a time (``application/gzip``)."""
        try:
            f = open(path, "rb")
        except OSError as e:
            raise RequestError(500, f"cannot read the trace file {path}: {e.strerror or e}") from None
        with f:
            size = os.fstat(f.fileno()).st_size
            self.server.watch(self.connection, self.server.io_timeout)
            self.send_response(200)
            self.send_header("Content-Type", "application/gzip")
            self.send_header("Content-Length", str(size))
            self.send_header("Cache-Control", "no-store")
            self.send_header("X-Content-Type-Options", "nosniff")
            self.end_headers()
            if self.command == "HEAD":
                return
            while block := f.read(_BLOCK):
                self.server.watch(self.connection, self.server.io_timeout)
                self.wfile.write(block)

    def send_live_run(self, run: dict[str, Any]) -> None:
        """Runs a streamed simulation and sends its version 2 trace while it is written
        (``Transfer-Encoding: chunked``): the core writes it to a temporary file, flushed every
        :data:`STREAM_FLUSH` seconds, and the new bytes go out as they appear. An error before
        the trace begins (a bad strategy, say) is a JSON error answer as usual. A client that
        goes away cancels its run (the slot is free again at once)."""
        fd, tmp = tempfile.mkstemp(prefix="shelfrelay-run-", suffix=".trace.gz")
        os.close(fd)
        cancel = _core.Cancel()
        future = None
        try:
            def simulate() -> Any:
                with with_orders(run) as kw:
                    return shelfrelay.simulate(trace=tmp, trace_flush=STREAM_FLUSH, cancel=cancel, **kw)

            future = _start_in_slot(simulate, self.admit)
            with open(tmp, "rb") as f:
                first = b""
                while not first and not future.done():
                    time.sleep(0.02)
                    first = f.read(_BLOCK)
                    if not first and self.client_gone():
                        raise ConnectionResetError("the client went away before its trace began")
                if not first:
                    future.result()  # raises what went wrong before the trace began
                    first = f.read(_BLOCK)
                self.send_response(200)
                self.send_header("Content-Type", "application/gzip")
                self.send_header("Transfer-Encoding", "chunked")
                self.send_header("Cache-Control", "no-store")
                self.send_header("X-Content-Type-Options", "nosniff")
                self.end_headers()
                block = first
                while True:
                    if block:
                        self.server.watch(self.connection, self.server.io_timeout)
                        self.wfile.write(b"%x\r\n%s\r\n" % (len(block), block))
                        self.wfile.flush()
                    elif future.done():
                        block = f.read(_BLOCK)
                        if not block:
                            break
                        continue
                    else:
                        time.sleep(STREAM_FLUSH / 2)
                        if self.client_gone():
                            raise ConnectionResetError("the client went away during its simulation")
                    block = f.read(_BLOCK)
                if future.exception() is not None:
                    # The trace is cut short: the page says so (it has no last line); no end chunk.
                    self.close_connection = True
                    return
                self.wfile.write(b"0\r\n\r\n")
        finally:
            if future is not None and not future.done():
                cancel.cancel()  # the client has gone (a failed write, a hang-up): stop its run
            with contextlib.suppress(OSError):
                os.unlink(tmp)

    def send_static(self, name: str) -> None:
        """One file of ``static/``, looked up by its name (nothing else is served)."""
        path = _STATIC_FILES.get(name)
        if path is None:
            raise RequestError(404, f"no such file: {_clip(name)}")
        self.send_bytes(200, path.read_bytes(), _STATIC_TYPES[path.suffix])

"""The viewer's small local HTTP server (``shelfrelay view``): :class:`ViewerServer` (connections,
their deadlines and limits) and :func:`make_server`. A request is answered by
:class:`~shelfrelay.viewer.handler.Handler`; what a request may ask, and the simulation threads,
are in :mod:`shelfrelay.viewer.api` (its names re-exported here).

Endpoints:

- ``GET /``: the page; ``GET /static/NAME``: its assets (``static/``). These need no token.
- ``GET /api/layouts``: the shipped layouts (with their maps), the strategies, the model
  parameters (:func:`params_info`), the limits, and whether a trace was given on the command line.
- ``GET /api/trace``: that trace (404 if none); a version 2 trace is sent from its file as it is
  read (``application/gzip``), never held in memory.
- ``POST /api/simulate`` (JSON body ``{"layout": NAME}`` or ``{"map": TEXT, "fmt": "map"|"toml",
  "name": NAME}``, plus ``strategy`` (a tag, tags separated by commas, or a list of tags: one per
  robot), ``robots``, ``seed``, ``params`` (model parameters by name) and ``stream``): runs
  :func:`shelfrelay.simulate` and answers its trace. Without ``stream`` the version 1 JSON, within
  :data:`MAX_ROBOT_STEPS`; with ``"stream": true`` the version 2 trace (``application/gzip``, sent
  chunked while the run goes on, so the page shows progress), up to :data:`MAX_STREAM_STEPS` steps
  whatever the fleet: its memory does not grow with the run. Only the built-in strategy tags
  (:func:`shelfrelay.strategies`) and the order models ``batch``/``poisson`` are accepted, or an
  order file's text (``orders_text``, uploaded as a map is): no field of a request is ever read
  as a path or a module name, so a request cannot make the server read a file or run code.

Every ``/api/`` request must carry the server's token (generated at start, in the address that
``shelfrelay view`` prints and opens: ``?token=...``), as the header ``X-Shelfrelay-Token`` or
the query parameter ``token``; without it the answer is 403. The page reads it from its address.

A bad request gets a 4xx answer ``{"error": message}``; any other failure a 500 with the same
shape. Every connection is handled in its own thread (``ThreadingHTTPServer``) and no exception
ends the server. What bounds it: :data:`IO_TIMEOUT` for a client to send a whole request or take a
whole answer (idle and stalled connections are closed), :data:`MAX_CONNECTIONS` connections at
once, :data:`MAX_CONCURRENT` simulations at once, and :data:`MAX_PENDING` bytes of finished answers
not yet taken by their clients.
"""

from __future__ import annotations

import contextlib
import errno
import json
import secrets
import socket
import sys
import threading
import time
from collections.abc import Iterator
from http.server import ThreadingHTTPServer
from typing import Any

from shelfrelay.exceptions import ShelfrelayError
from shelfrelay.viewer.api import (  # noqa: F401  (re-exported: they were defined here)
    IO_TIMEOUT,
    MAX_BODY,
    MAX_CELLS,
    MAX_CONCURRENT,
    MAX_CONNECTIONS,
    MAX_ORDERS_TEXT,
    MAX_PENDING,
    MAX_ROBOTS,
    MAX_ROBOT_STEPS,
    MAX_STEPS,
    MAX_STREAM_STEPS,
    STREAM_FLUSH,
    RequestError,
    layouts_info,
    params_info,
    parse_request,
    simulate_request,
)
from shelfrelay.viewer.handler import TOKEN_HEADER, Handler  # noqa: F401  (re-exported)

__all__ = [
    "IO_TIMEOUT",
    "MAX_BODY",
    "MAX_ORDERS_TEXT",
    "MAX_CELLS",
    "MAX_CONCURRENT",
    "MAX_CONNECTIONS",
    "MAX_PENDING",
    "MAX_ROBOTS",
    "MAX_ROBOT_STEPS",
    "MAX_STEPS",
    "MAX_STREAM_STEPS",
    "RequestError",
    "ViewerServer",
    "make_server",
    "simulate_request",
]


def _hang_up(conn: socket.socket) -> None:
    """Ends a connection another thread is blocked on: its read sees the end, its write fails."""
    try:
        conn.shutdown(socket.SHUT_RDWR)
    except OSError:
        pass


def _fd_limit() -> int | None:
    """The soft limit of open files of this process (None: no limit, or not known here)."""
    try:
        import resource
    except ImportError:  # not on this platform
        return None
    soft = resource.getrlimit(resource.RLIMIT_NOFILE)[0]
    return None if soft == resource.RLIM_INFINITY else soft


class ViewerServer(ThreadingHTTPServer):
    """The HTTP server, holding the trace given on the command line (if any), and what bounds
    it: a deadline for each open connection and the bytes of answers not yet taken."""

    daemon_threads = True
    # The listen backlog: socketserver's default of 5 resets connections under a burst of clients.
    request_queue_size = 128

    def __init__(
        self,
        address: tuple[str, int],
        trace_text: str | None = None,
        trace_name: str | None = None,
        verbose: bool = False,
        io_timeout: float = IO_TIMEOUT,
        trace_path: str | None = None,
        max_connections: int = MAX_CONNECTIONS,
        max_pending: int = MAX_PENDING,
        token: str | None = None,
    ) -> None:
        #: What every ``/api/`` request must carry (:data:`TOKEN_HEADER` or ``?token=``);
        #: random unless given.
        self.token = token if token else secrets.token_urlsafe(24)
        self.trace_bytes = trace_text.encode("utf-8") if trace_text is not None else None
        # A version 2 trace stays in its file and is sent from there.
        self.trace_path = trace_path
        self.trace_name = trace_name
        self.verbose = verbose
        self.io_timeout = io_timeout
        # Each connection holds one file descriptor: stay well inside the process's limit, so
        # accept() never fails with "Too many open files".
        limit = _fd_limit()
        self.max_connections = max_connections if limit is None else max(4, min(max_connections, (limit - 16) // 2))
        self.max_pending = max_pending
        self.pending = 0
        self._lock = threading.Lock()
        # Every open connection and when its client's time is up (None: the server is working).
        self._deadlines: dict[socket.socket, float | None] = {}
        super().__init__(address, Handler)

    @property
    def base_url(self) -> str:
        """The server's address without the token, ``http://127.0.0.1:PORT/``."""
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/"

    @property
    def url(self) -> str:
        """The page's address with the token, ``http://127.0.0.1:PORT/?token=TOKEN``: what
        ``shelfrelay view`` prints and opens (the page sends the token with its API calls)."""
        return f"{self.base_url}?token={self.token}"

    def watch(self, conn: socket.socket, seconds: float | None) -> None:
        """Gives the client of ``conn`` ``seconds`` from now (None: no limit while the server
        works for it); a connection already ended stays ended."""
        with self._lock:
            if conn in self._deadlines:
                self._deadlines[conn] = None if seconds is None else time.monotonic() + seconds

    @contextlib.contextmanager
    def holding(self, nbytes: int) -> Iterator[None]:
        """Counts an answer of ``nbytes`` in :attr:`pending` while it is being sent."""
        with self._lock:
            self.pending += nbytes
        try:
            yield
        finally:
            with self._lock:
                self.pending -= nbytes

    def process_request(self, request: Any, client_address: Any) -> None:
        """Starts the thread of a new connection, within :attr:`max_connections`: beyond it, the
        connection that has waited longest for its client is closed, or, if every one is being
        worked for, the new one is answered 503 at once."""
        victim = None
        with self._lock:
            full = len(self._deadlines) >= self.max_connections
            if full:
                waiting = [(d, c) for c, d in self._deadlines.items() if d is not None]
                if waiting:
                    victim = min(waiting, key=lambda dc: dc[0])[1]
                    del self._deadlines[victim]
                    full = False
            if not full:
                self._deadlines[request] = time.monotonic() + self.io_timeout
        if victim is not None:
            _hang_up(victim)
        if full:
            try:
                request.setblocking(False)
                request.send(_BUSY)
            except OSError:
                pass
            self.shutdown_request(request)
            return
        super().process_request(request, client_address)

    def shutdown_request(self, request: Any) -> None:
        """Closes a connection and forgets it."""
        with self._lock:
            self._deadlines.pop(request, None)
        super().shutdown_request(request)

    def service_actions(self) -> None:
        """Ends the connections whose client ran out of time (``serve_forever`` calls this at
        least twice a second)."""
        now = time.monotonic()
        with self._lock:
            late = [c for c, d in self._deadlines.items() if d is not None and d < now]
            for c in late:
                del self._deadlines[c]
        for c in late:
            _hang_up(c)

    def handle_error(self, request: Any, client_address: Any) -> None:
        """A client that resets its connection is no error of the server: no traceback."""
        if not isinstance(sys.exc_info()[1], (ConnectionError, TimeoutError)):
            super().handle_error(request, client_address)

    def get_request(self) -> Any:
        """Accepts a connection; out of file descriptors, waits a little instead of spinning."""
        try:
            return super().get_request()
        except OSError as e:
            if e.errno in (errno.EMFILE, errno.ENFILE):
                time.sleep(0.1)
            raise


_BUSY_BODY = json.dumps({"error": "the server is busy: too many connections; try again"}).encode()
_BUSY = (
    b"HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json; charset=utf-8\r\n"
    b"Content-Length: " + str(len(_BUSY_BODY)).encode() + b"\r\nConnection: close\r\n\r\n" + _BUSY_BODY
)


def make_server(
    port: int = 8765,
    trace_text: str | None = None,
    trace_name: str | None = None,
    trace_path: str | None = None,
    host: str = "127.0.0.1",
    verbose: bool = False,
    token: str | None = None,
    **limits: Any,
) -> ViewerServer:
    """A viewer server listening on ``host:port`` (port 0: a free port); call ``serve_forever``.
    It serves the version 1 trace ``trace_text`` or the version 2 trace file at ``trace_path``.
    ``limits`` may set ``io_timeout``, ``max_connections`` and ``max_pending`` (see
    :class:`ViewerServer`; the defaults are this module's constants). ``token``: what every
    ``/api/`` request must carry (default: a random one, :attr:`ViewerServer.token`; the page's
    address :attr:`ViewerServer.url` holds it).

    Raises:
        ShelfrelayError: the port cannot be used (in use, or not allowed).
    """
    try:
        return ViewerServer(
            (host, port), trace_text=trace_text, trace_name=trace_name, verbose=verbose,
            trace_path=trace_path, token=token, **limits,
        )
    except OSError as e:
        raise ShelfrelayError(
            f"cannot listen on {host}:{port}: {e.strerror or e}; choose another --port (0 picks a free one)"
        ) from None

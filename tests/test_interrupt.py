"""Ctrl-C and cancelled runs (issue 19, HANG-1 and HANG-2): SIGINT stops ``run``, ``sweep``,
``capacity`` and a Python strategy's run, exit 130, with the finished rows intact and no
traceback; a run's ``Cancel`` stops it. Each signal lands at a moment the test can see (the run's
trace file has grown, or its first row is written, or the strategy has been called), and the runs
are made to last far longer than the test waits: a process that ignores SIGINT fails the test."""

from __future__ import annotations

import csv
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import shelfrelay
from shelfrelay import _core

SHELFRELAY = [sys.executable, "-m", "shelfrelay.cli"]
# A lifelong run of this horizon takes hours: only a stop ends it within the test's wait.
FOREVER = "1000000000"


def wait_for(what: str, ok: object, proc: subprocess.Popen[bytes], limit: float = 120.0) -> None:
    """Waits until ``ok()`` (the process still running), else fails saying ``what``."""
    deadline = time.monotonic() + limit
    while not ok():  # type: ignore[operator]
        assert proc.poll() is None, f"the process ended before {what}: {proc.communicate()[1].decode()}"
        if time.monotonic() > deadline:
            proc.kill()
            proc.communicate()
            raise AssertionError(f"no {what} within {limit:.0f} s")
        time.sleep(0.02)


def interrupt(proc: subprocess.Popen[bytes]) -> str:
    """Sends SIGINT and returns stderr once the process has ended (it must end, exit 130)."""
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise AssertionError("SIGINT did not stop the process within 60 s") from None
    text = err.decode()
    assert proc.returncode == 130, text
    assert "Traceback" not in text and "interrupted" in text, text
    return text


def test_ctrl_c_stops_a_run_in_the_core(tmp_path: Path) -> None:
    trace = tmp_path / "t.trace.gz"
    proc = subprocess.Popen([*SHELFRELAY, "run", "--orders", "poisson", "--horizon", FOREVER, "--robots", "4",
                             "--trace", str(trace)], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL)
    # The trace's first bytes reach the file only once the core is stepping.
    wait_for("trace bytes", lambda: trace.exists() and trace.stat().st_size > 0, proc)
    interrupt(proc)


def test_ctrl_c_inside_a_python_strategy_is_no_strategy_failure(tmp_path: Path) -> None:
    marker = tmp_path / "called"
    (tmp_path / "stuck.py").write_text(
        "import pathlib, time\n"
        "class Stuck:\n"
        "    def choose_pick(self, view):\n"
        f"        pathlib.Path({str(marker)!r}).write_text('x')\n"
        "        while True:\n"
        "            time.sleep(0.01)\n"
        "    def choose_drop(self, view, cargo):\n"
        "        return view.destination_of(cargo)\n"
    )
    proc = subprocess.Popen([*SHELFRELAY, "run", "--strategy", f"{tmp_path / 'stuck.py'}:Stuck", "--robots", "1"],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL)
    wait_for("call of the strategy", marker.exists, proc)
    err = interrupt(proc)
    assert "failed" not in err and "StrategyError" not in err


def test_ctrl_c_stops_a_sweep_and_keeps_its_finished_rows(tmp_path: Path) -> None:
    sweep = tmp_path / "s.toml"
    # Grid order: the short run first, then one that lasts for ever (one worker: one at a time).
    sweep.write_text(f'layouts = ["paper-1"]\nrobots = [2]\nseeds = 1\nstrategies = ["cooperative"]\n'
                     f'[params]\norders = "poisson"\nhorizon = [2000, {FOREVER}]\n')
    out = tmp_path / "out"
    proc = subprocess.Popen([*SHELFRELAY, "sweep", str(sweep), "--out", str(out), "--jobs", "1"],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL)
    results = out / "results.csv"

    def rows() -> list[dict[str, str]]:
        text = results.read_text(encoding="utf-8") if results.exists() else ""
        return list(csv.DictReader(text[: text.rfind("\n") + 1].splitlines()))

    wait_for("first row", lambda: len(rows()) >= 1, proc)
    interrupt(proc)
    got = rows()
    assert len(got) == 1 and got[0]["horizon"] == "2000" and got[0]["finished"] == "true", got
    assert results.read_text(encoding="utf-8").endswith("\n")
    assert not (out / ".shelfrelay.lock").exists()


def test_ctrl_c_stops_capacity(tmp_path: Path) -> None:
    out = tmp_path / "cap"
    proc = subprocess.Popen([*SHELFRELAY, "capacity", "--rates", "5", "--robots", "1,2", "--seeds", "1",
                             "--horizon", FOREVER, "--out", str(out), "--jobs", "2"],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL)
    # The lock is taken just before the runs are handed out: from then on (runs under way or
    # about to start) Ctrl-C must stop them all.
    wait_for("lock file", (out / ".shelfrelay.lock").exists, proc)
    interrupt(proc)
    assert not (out / ".shelfrelay.lock").exists()


def test_a_cancelled_run_stops_and_says_so() -> None:
    cancel = _core.Cancel()
    timer = threading.Timer(0.5, cancel.cancel)
    timer.start()
    try:
        with pytest.raises(shelfrelay.ShelfrelayError, match="cancelled"):
            shelfrelay.simulate("paper-1", "cooperative", 2, orders="poisson", horizon=int(FOREVER), cancel=cancel)
    finally:
        timer.cancel()
    assert cancel.cancelled
    # The same run without a cancel is the run it always was.
    a = shelfrelay.simulate("paper-1", "cooperative", 3, seed=5, cancel=_core.Cancel())
    b = shelfrelay.simulate("paper-1", "cooperative", 3, seed=5)
    assert a.to_dict() == b.to_dict()


def test_world_step_stops_on_ctrl_c(tmp_path: Path) -> None:
    script = tmp_path / "step.py"
    script.write_text(
        "import sys\n"
        "import shelfrelay\n"
        "w = shelfrelay.World('paper-1', 'cooperative', 4, orders='poisson', horizon=10**9)\n"
        "try:\n"
        "    print('stepping', flush=True)\n"
        "    w.step(10**9)\n"
        "except KeyboardInterrupt:\n"
        "    print(f'interrupted at step {w.t}', file=sys.stderr)\n"
        "    sys.exit(130)\n"
    )
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stdout.readline() == b"stepping\n"
    time.sleep(0.5)  # inside step()
    interrupt(proc)


def test_a_streamed_run_whose_client_left_frees_its_slot(serve: object, monkeypatch: pytest.MonkeyPatch) -> None:
    import http.client
    import json

    from conftest import api_headers
    from shelfrelay.viewer import api as api_mod
    from shelfrelay.viewer import server as srv_mod

    monkeypatch.setattr(api_mod, "SLOT_WAIT", 30.0)  # the simulation slots are the API's (viewer/api.py)
    srv = serve()  # type: ignore[operator]
    heavy = {"layout": "large-50x50", "strategy": "cooperative", "robots": 50, "stream": True,
             "params": {"orders": "poisson", "horizon": 10**9}}
    for _ in range(srv_mod.MAX_CONCURRENT + 2):  # more closed tabs than slots
        conn = http.client.HTTPConnection("127.0.0.1", srv.server_address[1], timeout=60)
        conn.request("POST", "/api/simulate", json.dumps(heavy),
                     headers=api_headers(srv, **{"Content-Type": "application/json"}))
        resp = conn.getresponse()
        assert resp.status == 200
        resp.read(100)  # the run has begun streaming
        conn.close()  # the tab is closed
    conn = http.client.HTTPConnection("127.0.0.1", srv.server_address[1], timeout=120)
    conn.request("POST", "/api/simulate", json.dumps({"layout": "paper-1", "robots": 1}),
                 headers=api_headers(srv, **{"Content-Type": "application/json"}))
    resp = conn.getresponse()
    assert resp.status == 200, resp.read()
    conn.close()

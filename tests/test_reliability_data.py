"""Issue 10, data loss, sizes and messages: a kill never loses finished rows (D1), --resume with
another grid is refused (D2), one output directory serves one process at a time (D3), an existing
results.csv is not overwritten by mistake; sizes are checked before anything of that size is built
(C1 robots, C2 seeds, H5 grids); bad input gives a one-line error."""

from __future__ import annotations

import csv
import io
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import shelfrelay
from shelfrelay import ParameterError, cli
from shelfrelay.experiments.runner import LOCK_NAME, columns_for, output_lock
from shelfrelay.experiments import make_grid

SHELFRELAY = [sys.executable, "-m", "shelfrelay.cli"]


def csv_rows(text: str) -> list[dict[str, str]]:
    """The whole lines of a results.csv (a line cut off by a kill is left out)."""
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    return list(csv.DictReader(io.StringIO(text)))


# ---------------------------------------------------------------------------------------------
# D1: a kill during --resume keeps every finished row


def test_sigkill_at_random_moments_during_resume_keeps_every_finished_row(tmp_path: Path) -> None:
    seeds = 4000
    missing = set(range(100, seeds + 1, 100))  # 40 runs left to do, spread over the grid
    template = shelfrelay.sweep(layouts=["paper-1"], strategies=["individual"], robots=1, seeds=1)[0]
    columns = columns_for(make_grid(["paper-1"], ["individual"], 1, seeds))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    w.writeheader()
    for seed in range(1, seeds + 1):
        if seed not in missing:  # the metrics are copies: resume matches rows by their inputs only
            w.writerow({**template, "run": seed, "seed": seed, "finished": "true"})
    original_text = buf.getvalue()
    original = csv_rows(original_text)
    sweep_file = tmp_path / "s.toml"
    sweep_file.write_text(
        f'layouts = ["paper-1"]\nstrategies = ["individual"]\nrobots = 1\nseeds = {seeds}\n', encoding="utf-8"
    )

    def start(out: Path) -> subprocess.Popen[bytes]:
        out.mkdir()
        (out / "results.csv").write_text(original_text, encoding="utf-8")
        return subprocess.Popen([*SHELFRELAY, "sweep", str(sweep_file), "--out", str(out), "--jobs", "1", "--resume"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)

    def survived(out: Path) -> None:
        rows = {r["seed"]: r for r in csv_rows((out / "results.csv").read_text(encoding="utf-8"))}
        lost = [r["seed"] for r in original if rows.get(r["seed"]) is None]
        assert not lost, f"{len(lost)} of {len(original)} finished rows lost"
        changed = [r["seed"] for r in original if {**rows[r["seed"]], "run": r["run"]} != r]
        assert not changed, f"{len(changed)} rows changed"

    # A resume that is not killed, to know how long one takes; it runs exactly the 40 missing runs.
    t0 = time.monotonic()
    proc = start(tmp_path / "whole")
    _, err = proc.communicate(timeout=120)
    duration = time.monotonic() - t0
    assert proc.returncode == 0, err.decode()
    final = csv_rows((tmp_path / "whole" / "results.csv").read_text(encoding="utf-8"))
    assert [int(r["seed"]) for r in final] == list(range(1, seeds + 1))
    survived(tmp_path / "whole")

    # One kill at the first change of the file (where a rewrite in place is at its most fragile),
    # then kills at random moments of a resume.
    rng = random.Random(10)
    delays: list[float | None] = [None, *(rng.uniform(0.0, duration) for _ in range(5))]
    killed = 0
    for k, delay in enumerate(delays):
        out = tmp_path / f"kill{k}"
        proc = start(out)
        csv_path = out / "results.csv"
        before = csv_path.stat()
        deadline = time.monotonic() + (delay if delay is not None else 60.0)
        while time.monotonic() < deadline and proc.poll() is None:
            if delay is None:
                now = csv_path.stat()
                if (now.st_ino, now.st_size, now.st_mtime_ns) != (before.st_ino, before.st_size, before.st_mtime_ns):
                    break
            time.sleep(0.001)
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            killed += 1
        proc.communicate(timeout=60)
        survived(out)
    assert killed >= 3, "the resumes ended before most kills; make the file bigger"
    # A killed resume resumed again ends with the same file as the one never killed.
    proc = subprocess.run([*SHELFRELAY, "sweep", str(sweep_file), "--out", str(tmp_path / "kill0"), "--resume"],
                          capture_output=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr.decode()
    assert (tmp_path / "kill0" / "results.csv").read_bytes() == (tmp_path / "whole" / "results.csv").read_bytes()


# ---------------------------------------------------------------------------------------------
# D2: --resume with another grid; an existing results.csv without --resume

SMALL = ["--layouts", "paper-1", "--strategies", "individual", "--robots", "1"]


def test_resume_with_a_smaller_grid_is_refused_and_keeps_every_row(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r"
    assert cli.main(["reproduce", "--out", str(out), *SMALL, "--seeds", "6"]) == 0
    before = (out / "results.csv").read_bytes()
    capsys.readouterr()
    assert cli.main(["reproduce", "--out", str(out), *SMALL, "--seeds", "2", "--resume"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("shelfrelay: error: cannot resume: ") and err.count("\n") == 1
    assert "holds 4 of its 6 rows for runs that are not part of this grid" in err and "seed 3" in err
    assert (out / "results.csv").read_bytes() == before
    # A larger grid keeps the 6 rows, says so truly, and runs the other 2.
    assert cli.main(["reproduce", "--out", str(out), *SMALL, "--seeds", "8", "--resume"]) == 0
    assert "8 runs on 1 local cores (6 rows already in results.csv are kept)" in capsys.readouterr().err.replace(
        f"{shelfrelay.experiments.runner.default_jobs()} local", "1 local")
    rows = csv_rows((out / "results.csv").read_text(encoding="utf-8"))
    assert [r["seed"] for r in rows] == [str(s) for s in range(1, 9)]
    assert "".join(f"{line}\n" for line in before.decode().splitlines()[1:]) in (out / "results.csv").read_text()


def test_an_existing_results_csv_needs_resume_or_force(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r"
    assert cli.main(["reproduce", "--out", str(out), *SMALL, "--seeds", "3"]) == 0
    before = (out / "results.csv").read_bytes()
    capsys.readouterr()
    assert cli.main(["reproduce", "--out", str(out), *SMALL, "--seeds", "2"]) == 2
    err = capsys.readouterr().err
    assert "results.csv already exists and holds results; use --resume" in err and "--force" in err
    assert (out / "results.csv").read_bytes() == before
    with pytest.raises(ParameterError, match="already exists"):
        shelfrelay.sweep(layouts=["paper-1"], strategies=["individual"], robots=1, seeds=2, out=out)
    assert cli.main(["reproduce", "--out", str(out), *SMALL, "--seeds", "2", "--resume", "--force"]) == 2
    assert "give one" in capsys.readouterr().err
    assert cli.main(["reproduce", "--out", str(out), *SMALL, "--seeds", "2", "--force"]) == 0
    assert len(csv_rows((out / "results.csv").read_text(encoding="utf-8"))) == 2
    # A header alone (nothing finished) is not worth refusing for.
    (out / "results.csv").write_text("run,layout\n", encoding="utf-8")
    assert cli.main(["reproduce", "--out", str(out), *SMALL, "--seeds", "2"]) == 0


def test_resume_of_a_file_that_is_not_utf8_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r"
    out.mkdir()
    (out / "results.csv").write_bytes(b"run,layout\n1,\xff\xfe\n")
    assert cli.main(["reproduce", "--out", str(out), *SMALL, "--seeds", "2", "--resume"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("shelfrelay: error: cannot resume: ") and err.count("\n") == 1
    assert "is not UTF-8 text (byte 13 is 0xff)" in err


# ---------------------------------------------------------------------------------------------
# D3: one process per output directory


def test_a_second_sweep_into_a_directory_in_use_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r"
    out.mkdir()
    with output_lock(out):
        assert cli.main(["reproduce", "--out", str(out), *SMALL, "--seeds", "2"]) == 2
        with pytest.raises(ParameterError, match=rf"{out} is in use by process {os.getpid()} "):
            shelfrelay.sweep(layouts=["paper-1"], robots=1, seeds=1, out=out)
    err = capsys.readouterr().err
    assert f"shelfrelay: error: {out} is in use by process {os.getpid()} (another reproduce or sweep" in err
    assert not (out / "results.csv").exists()
    assert cli.main(["reproduce", "--out", str(out), *SMALL, "--seeds", "2"]) == 0  # free again


def test_two_processes_on_one_directory_and_a_lock_left_by_a_dead_process(tmp_path: Path) -> None:
    sweep_file = tmp_path / "s.toml"
    sweep_file.write_text('layouts = ["paper-2"]\nstrategies = ["individual"]\nrobots = [4, 5]\nseeds = 400\n',
                          encoding="utf-8")
    out = tmp_path / "r"
    first = subprocess.Popen([*SHELFRELAY, "sweep", str(sweep_file), "--out", str(out), "--jobs", "1"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and first.poll() is None:
            if (out / LOCK_NAME).exists() and (out / LOCK_NAME).read_text().strip() == str(first.pid):
                break
            time.sleep(0.01)
        second = subprocess.run([*SHELFRELAY, "sweep", str(sweep_file), "--out", str(out), "--resume"],
                                capture_output=True, text=True, timeout=60, check=False)
        assert first.poll() is None, "the first sweep ended too early; make it longer"
        assert second.returncode == 2
        assert second.stderr == (f"shelfrelay: error: {out} is in use by process {first.pid} (another reproduce "
                                 "or sweep writing there); wait until it ends, or use another --out directory\n")
    finally:
        first.send_signal(signal.SIGKILL)
        first.communicate(timeout=60)
    # The dead process's pid is still in the lock file; it does not block.
    assert (out / LOCK_NAME).read_text().strip() == str(first.pid)
    small = tmp_path / "small.toml"
    small.write_text('layouts = ["paper-1"]\nstrategies = ["individual"]\nrobots = 1\nseeds = 2\n', encoding="utf-8")
    assert cli.main(["sweep", str(small), "--out", str(out), "--force"]) == 0

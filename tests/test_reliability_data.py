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
from shelfrelay.experiments import make_grid
from shelfrelay.experiments.runner import LOCK_NAME, columns_for, output_lock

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

    # A resume that is not killed; it runs exactly the 40 missing runs.
    proc = start(tmp_path / "whole")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err.decode()
    final = csv_rows((tmp_path / "whole" / "results.csv").read_text(encoding="utf-8"))
    assert [int(r["seed"]) for r in final] == list(range(1, seeds + 1))
    survived(tmp_path / "whole")

    # Kills that land by construction, whatever the machine's speed: the resume runs in slices
    # of about a millisecond between SIGSTOPs, the file is looked at while it is stopped, and
    # the SIGKILL goes to the stopped process. The first kills come at the first change of the
    # file (where a rewrite in place is at its most fragile), the others some slices later.
    rng = random.Random(10)
    later = [0, 0, 0, *(rng.randint(1, 40) for _ in range(3))]
    killed = 0
    for k, extra in enumerate(later):
        out = tmp_path / f"kill{k}"
        proc = start(out)
        csv_path = out / "results.csv"
        before = csv_path.stat()
        changed_at = None
        slices = 0
        while True:
            time.sleep(0.001)
            proc.send_signal(signal.SIGSTOP)
            time.sleep(0.001)  # the stop takes effect
            if proc.poll() is not None:
                break
            now = csv_path.stat()
            if changed_at is None and (now.st_ino, now.st_size, now.st_mtime_ns) != (
                before.st_ino, before.st_size, before.st_mtime_ns
            ):
                changed_at = slices
            if changed_at is not None and slices - changed_at >= extra:
                proc.send_signal(signal.SIGKILL)
                killed += 1
                break
            slices += 1
            proc.send_signal(signal.SIGCONT)
        proc.communicate(timeout=60)
        survived(out)
    assert killed >= 3, "the first-change kills land on a stopped process: they cannot miss"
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


# ---------------------------------------------------------------------------------------------
# C1, C2, H5: sizes are checked before anything of that size is built


def peak_bytes(fn) -> tuple[BaseException | None, int]:
    """Runs ``fn``; returns what it raised and the peak of Python allocations during it."""
    import tracemalloc

    tracemalloc.start()
    error = None
    try:
        fn()
    except BaseException as e:  # noqa: BLE001 (returned to the test)
        error = e
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return error, peak


@pytest.mark.parametrize("robots", [10**7, 10**9, 2**62, 2**70, 10**5000], ids=["1e7", "1e9", "2^62", "2^70", "1e5000"])
def test_a_robot_count_over_the_parking_places_is_refused_before_any_allocation(robots: int) -> None:
    error, peak = peak_bytes(lambda: shelfrelay.simulate(layout="paper-1", robots=robots))
    assert isinstance(error, ParameterError), repr(error)
    assert "robots but layout \"paper-1\" has only 6 parking places" in str(error)
    assert len(str(error)) < 200
    assert peak < 2_000_000  # 10**7 robots as a list of tags would be 80 MB


def run_limited(args: list[str], max_bytes: int = 1_500_000_000) -> subprocess.CompletedProcess[str]:
    """``shelfrelay ARGS`` with its address space limited (a run needs well under 1 GB)."""
    import resource

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (max_bytes, max_bytes))

    return subprocess.run([*SHELFRELAY, *args], capture_output=True, text=True, timeout=60, check=False,
                          preexec_fn=limit)


def test_huge_robot_and_seed_counts_on_the_command_line_are_one_line_errors(tmp_path: Path) -> None:
    for args, message in [
        (["run", "--robots", "100000000"], "invalid parameter robots: 100000000 robots but layout \"paper-1\" has only 6"),
        (["run", "--robots", str(2**70)], "has only 6 parking places"),
        (["reproduce", "--seeds", "100000000", "--out", str(tmp_path / "a")], "invalid seeds: 100000000 seeds; the limit is 1000000"),
        (["reproduce", "--seeds", str(10**10), "--out", str(tmp_path / "b")], "invalid seeds: 10000000000 seeds"),
        (["reproduce", "--robots", "1-100000000", "--out", str(tmp_path / "c")], "has 100000000 values; the limit is 1000000"),
    ]:
        p = run_limited(args)
        assert p.returncode == 2, (args, p.stderr[-500:])
        assert p.stderr.startswith("shelfrelay: error: ") and p.stderr.count("\n") == 1, p.stderr[-500:]
        assert message in p.stderr
    assert not (tmp_path / "a").exists()


def test_seed_counts_are_checked_before_the_list_is_built(tmp_path: Path) -> None:
    from shelfrelay.experiments import load_sweep_file

    error, peak = peak_bytes(lambda: make_grid(["paper-1"], ["individual"], 1, 2_000_000))
    assert isinstance(error, ParameterError) and "2000000 seeds; the limit is 1000000" in str(error)
    assert peak < 2_000_000  # the old code built the 2,000,000 seeds first (about 80 MB)
    for seeds, message in [(10**10, "10000000000 seeds"), (range(1, 10**20), "more than 1000000 values"),
                           ([10**5000], "a whole number of more than 4300 digits is out of range")]:
        with pytest.raises(ParameterError, match=message):
            make_grid(["paper-1"], ["individual"], 1, seeds)
    for text, message in [('"' + "9" * 5000 + '"', r"invalid seeds: '9+\.\.\.9+' \(5000 characters\) is too large"),
                          ('"' + "9" * 25 + '"', "invalid seeds: 9{25} seeds; the limit is 1000000"),
                          ('"1-' + "9" * 5000 + '"', "is too large")]:
        f = tmp_path / "s.toml"
        f.write_text(f"layouts = ['paper-1']\nseeds = {text}\n", encoding="utf-8")
        with pytest.raises(ParameterError, match=message) as e:
            load_sweep_file(f)
        assert len(str(e.value)) < 200


def test_grid_size_is_checked_before_the_parameter_combinations(monkeypatch: pytest.MonkeyPatch) -> None:
    from shelfrelay import _core

    real, calls = _core.check_params, []

    def counting(pairs):
        calls.append(1)
        if len(calls) > 10_000:
            raise AssertionError("the parameter combinations are being checked before the grid's size")
        return real(pairs)

    monkeypatch.setattr(_core, "check_params", counting)
    names = ["gt", "gs", "gf", "gp", "gm"]
    with pytest.raises(ParameterError, match=r"the grid has 3200000 runs; the limit is 1000000"):
        make_grid(["paper-1"], ["individual"], 1, 1, {n: list(range(1, 21)) for n in names})
    assert len(calls) == 100  # one per value
    calls.clear()
    grid = make_grid(["paper-1"], ["individual"], 1, 1, {n: list(range(1, 5)) for n in names})
    assert len(grid) == 4**5 and len(calls) == 20 + 4**5


def test_repeated_value_check_grows_linearly(monkeypatch: pytest.MonkeyPatch) -> None:
    # Counted, not timed (no test may depend on the machine's speed): the old check compared each
    # value with every one before it, n * (n - 1) / 2 comparisons (2,000,000 for these 2,000);
    # one pass over a set compares a value only with those of the same hash.
    from shelfrelay.experiments import grid as grid_module

    class Counted(int):
        comparisons = 0

        def __eq__(self, other: object) -> bool:
            Counted.comparisons += 1
            return int.__eq__(self, other)

        __hash__ = int.__hash__

    n = 2000
    assert grid_module._first_repeat([Counted(i) for i in range(n)]) is None
    assert Counted.comparisons <= 4 * n, f"{Counted.comparisons} comparisons for {n} values"
    assert grid_module._first_repeat([Counted(i) for i in [*range(n), 7]]) == 7
    # ...and it is the check a grid's values go through.
    checked: list[int] = []
    real = grid_module._first_repeat
    monkeypatch.setattr(grid_module, "_first_repeat", lambda vs: checked.append(len(vs := list(vs))) or real(vs))
    assert len(make_grid(["paper-1"], ["individual"], 1, 1, {"gt": list(range(1, n + 1))})) == n
    assert n in checked
    monkeypatch.undo()
    with pytest.raises(ParameterError, match="parameter gt: value 7 is given twice"):
        make_grid(["paper-1"], ["individual"], 1, 1, {"gt": [*range(1, 16001), 7]})


# ---------------------------------------------------------------------------------------------
# Bad messages: one line, a ShelfrelayError, never a traceback


def shelfrelay_cmd(args: list[str], **kw) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*SHELFRELAY, *args], text=True, timeout=60, check=False, **kw)


@pytest.mark.parametrize("args", [["run"], ["run", "--json"], ["layouts"], ["layouts", "--show", "paper-1"]])
def test_output_to_a_full_disk_is_a_one_line_error(args: list[str]) -> None:
    with open("/dev/full", "w") as full:
        p = shelfrelay_cmd(args, stdout=full, stderr=subprocess.PIPE)
    assert p.returncode == 2
    assert p.stderr == "shelfrelay: error: cannot write to standard output: No space left on device\n"


@pytest.mark.parametrize("args", [["run", "--json"], ["layouts"]])
def test_output_to_a_closed_pipe_stops_quietly(args: list[str]) -> None:
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader is gone before anything is written (as `| head -c 100` after 100 bytes)
    try:
        p = shelfrelay_cmd(args, stdout=write_end, stderr=subprocess.PIPE)
    finally:
        os.close(write_end)
    assert p.returncode == 141  # 128 + SIGPIPE, as a Unix tool stopped by the signal
    assert p.stderr == ""


def test_bench_checks_its_json_path_before_the_benchmark(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    from shelfrelay import bench

    ran = []
    monkeypatch.setattr(bench, "run_bench", lambda **kw: ran.append(kw) or {})
    assert cli.main(["bench", "--quick", "--json", "/nonexistent-dir/b.json"]) == 2
    assert capsys.readouterr().err == (
        "shelfrelay: error: cannot write /nonexistent-dir/b.json: the folder /nonexistent-dir does not exist\n")
    assert ran == []
    assert cli.main(["run", "--trace", "/nonexistent-dir/t.json"]) == 2
    assert "cannot write the trace to /nonexistent-dir/t.json" in capsys.readouterr().err


def test_a_bad_scheduler_address_is_refused_before_anything_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert cli.main(["reproduce", "--out", str(out), "--backend", "dask", "--scheduler", "notanaddress"]) == 2
    assert capsys.readouterr().err == (
        "shelfrelay: error: invalid scheduler address 'notanaddress': missing port number in address "
        "'notanaddress'; allowed: an address like tcp://HOST:8786\n")
    assert not out.exists()


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: shelfrelay.Layout.from_text(None), r"^invalid layout text: None; allowed: a string$"),
        (lambda: shelfrelay.Layout.from_text(b"+-+\n"), r"^invalid layout text: a value of type bytes; allowed: a string \(decode bytes first"),
        (lambda: shelfrelay.Layout.from_text("x", fmt=3), r"^invalid layout format: a value of type int"),
        (lambda: shelfrelay.Layout.from_text("\ud800"), r"^invalid layout text: the string is not valid Unicode \(it has a lone surrogate\)$"),
        (lambda: shelfrelay.Layout.named(None), r"^invalid layout name: None; allowed: a string$"),
        (lambda: shelfrelay.Layout.named("paper-\udcff"), r"^invalid layout name: the string is not valid Unicode"),
        (lambda: shelfrelay.Layout.from_file(5), r"^invalid path: a value of type int; allowed: a file path \(a string or os\.PathLike\)$"),
        (lambda: shelfrelay.Layout.from_file("\ud800.txt"), r"^invalid path: cannot be a file name: "),
        (lambda: shelfrelay.simulate(trace="yes"), r"^invalid parameter trace: 'yes'; allowed: True, False or the path of a \.gz file"),
        (lambda: shelfrelay.simulate(layout="paper-\ud800"), r"^invalid layout name: the string is not valid Unicode"),
        (lambda: shelfrelay.simulate(strategy="individual,\ud800", robots=2), r"^invalid parameter strategy: '\\ud800' is not valid text \(a lone surrogate '\\ud800' at position 0\)$"),
        (lambda: shelfrelay.simulate(gt="\udcff"), r"^invalid parameter gt: '\\udcff' is not valid text"),
        (lambda: shelfrelay.simulate(gt=10**5000), r"^invalid parameter gt: a whole number of more than 4300 digits is too large$"),
        (lambda: shelfrelay.simulate(seed=10**5000), r"^invalid parameter seed: a whole number of more than 4300 digits; allowed"),
        (lambda: shelfrelay.simulate(seed=10**4000), r"^invalid parameter seed: 1000+\.\.\.0+ \(4001 digits\); allowed"),
        (lambda: shelfrelay.simulate(strategy=","), r"^invalid parameter strategy: an empty strategy name was given in ','; allowed: individual, cooperative"),
        (lambda: shelfrelay.simulate(strategy="individual,,cooperative", robots=3), r"an empty strategy name was given in 'individual,,cooperative'"),
        (lambda: shelfrelay.sweep(strategies=["individual"] * 3, robots=1, seeds=1), r"invalid strategies: 'individual' is given twice"),
    ],
)
def test_python_api_type_and_text_errors_are_shelfrelay_errors(call, message: str) -> None:
    with pytest.raises(shelfrelay.ShelfrelayError, match=message) as e:
        call()
    assert type(e.value) in (ParameterError, shelfrelay.LayoutError)
    assert "\n" not in str(e.value) and len(str(e.value)) < 200


def test_long_and_empty_command_line_values_get_short_messages(capsys: pytest.CaptureFixture[str]) -> None:
    for digits in (4000, 5000):
        with pytest.raises(SystemExit) as e:
            cli.main(["run", "--seed", "9" * digits])
        assert e.value.code == 2
        err = capsys.readouterr().err.splitlines()[-1]
        assert err == f"shelfrelay run: error: argument --seed: '{'9' * 27}...9999999' ({digits} characters) is too large"
    with pytest.raises(SystemExit):
        cli.main(["run", "--robots", "x" * 5000])
    assert capsys.readouterr().err.splitlines()[-1].endswith("(5000 characters) is not a whole number")
    assert cli.main(["run", "--seed", "9" * 25]) == 2
    assert "invalid parameter seed: 9999999999999999999999999; allowed" in capsys.readouterr().err
    assert cli.main(["run", "--strategy", ","]) == 2
    err = capsys.readouterr().err
    assert err.startswith("shelfrelay: error: invalid parameter strategy: an empty strategy name was given in ','")
    assert "strategies for" not in err


def test_a_sweep_layout_that_is_a_directory_says_so(tmp_path: Path) -> None:
    from shelfrelay.experiments import load_sweep_file

    for name in ("maps", "maps.txt"):
        (tmp_path / name).mkdir()
        f = tmp_path / "s.toml"
        f.write_text(f"layouts = [{name!r}]\n", encoding="utf-8")
        with pytest.raises(shelfrelay.LayoutError, match=rf"layouts: layout file .*{name} is a directory; allowed: a map or TOML file"):
            load_sweep_file(f)

"""The Dask backend: the same runs as tasks on a Dask scheduler give the same rows in the same order."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import shelfrelay

# dask[distributed] is a test dependency (pyproject's `test` extra); CI installs it, so no skip.
from distributed import LocalCluster
from shelfrelay import ShelfrelayError, cli

GRID = dict(
    layouts=["paper-1", "paper-2"],
    strategies=["individual", "cooperative"],
    robots=[1, 3],
    seeds=2,
    params={"gt": [22, 30]},
)


def test_dask_local_cluster_gives_the_rows_of_the_local_backend() -> None:
    local = shelfrelay.sweep(**GRID, jobs=2)
    on_dask = shelfrelay.sweep(**GRID, jobs=2, backend="dask")
    assert len(local) == 32
    assert on_dask == local


def test_dask_on_an_existing_scheduler_writes_the_same_csv(tmp_path: Path) -> None:
    small = dict(GRID, params={})
    local = tmp_path / "local"
    shelfrelay.sweep(**small, out=local)
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        remote = tmp_path / "remote"
        rows = shelfrelay.sweep(**small, backend="dask", scheduler=cluster.scheduler_address, out=remote)
        # The command line reaches the same scheduler; --resume finds nothing left to run.
        sweep_file = tmp_path / "s.toml"
        sweep_file.write_text(
            'layouts = ["paper-1", "paper-2"]\nstrategies = ["individual", "cooperative"]\nrobots = [1, 3]\nseeds = 2\n',
            encoding="utf-8",
        )
        assert cli.main(["sweep", str(sweep_file), "--out", str(tmp_path / "cli"), "--backend", "dask",
                         "--scheduler", cluster.scheduler_address]) == 0
    assert len(rows) == 16
    reference = (local / "results.csv").read_text(encoding="utf-8")
    assert (remote / "results.csv").read_text(encoding="utf-8") == reference
    assert (tmp_path / "cli" / "results.csv").read_text(encoding="utf-8") == reference


def test_missing_dask_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    with pytest.raises(ShelfrelayError, match=r"the dask backend needs Dask: pip install shelfrelay\[dask\]"):
        shelfrelay.sweep(layouts=["paper-1"], robots=1, seeds=1, backend="dask")


def test_missing_dask_fails_before_any_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)
    out = tmp_path / "out"
    assert cli.main(["reproduce", "--out", str(out), "--backend", "dask", "--seeds", "1"]) == 2
    assert "pip install shelfrelay[dask]" in capsys.readouterr().err
    assert not out.exists()

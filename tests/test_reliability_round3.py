"""Issue 19, the memory, wrong-result and file defects found in round 3, one test per class: an
order file is read at most up to its cap whatever it is (MEM-1), a byte order mark is accepted and
messages show text as written, a bool is no id (WR-4), neither in what a strategy returns nor in what it asks its view, an env stepped by two threads at once is
a clear error, output files get the user's umask and the lock file goes at the end, capacity can
--resume, and a gzip bomb is refused before it is unpacked (MEM-2, HANG-3)."""

from __future__ import annotations

import os
import stat
import threading
from pathlib import Path

import pytest
import shelfrelay
from shelfrelay import ShelfrelayError, StrategyError, cli
from shelfrelay.experiments.runner import LOCK_NAME


def test_an_endless_order_file_is_read_only_up_to_its_cap() -> None:
    with pytest.raises(ShelfrelayError, match=r"more than 67108864 bytes \(64 MiB\), the limit for an order file"):
        shelfrelay.simulate("paper-1", "cooperative", 2, orders="/dev/zero", horizon=100)


def test_a_fifo_order_file_is_read_as_it_comes(tmp_path: Path) -> None:
    fifo = tmp_path / "orders.fifo"
    os.mkfifo(fifo)

    def feed() -> None:
        with open(fifo, "w", encoding="utf-8") as f:
            f.write("0,any,1\n5,any,2\n")

    t = threading.Thread(target=feed, daemon=True)
    t.start()
    r = shelfrelay.simulate("paper-1", "cooperative", 2, orders=str(fifo), horizon=500)
    t.join(timeout=10)
    assert r.orders is not None and r.orders["arrived"] == 2


def test_an_order_file_with_a_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    plain, marked = tmp_path / "plain.csv", tmp_path / "marked.csv"
    plain.write_text("step,shelf,destination\n0,any,1\n10,any,D2\n", encoding="utf-8")
    marked.write_text("\ufeffstep,shelf,destination\n0,any,1\n10,any,D2\n", encoding="utf-8")
    a = shelfrelay.simulate("paper-1", "cooperative", 2, orders=str(plain), horizon=400)
    b = shelfrelay.simulate("paper-1", "cooperative", 2, orders=str(marked), horizon=400)
    assert (a.steps, a.delivered, a.orders["arrived"]) == (b.steps, b.delivered, b.orders["arrived"])
    headless = tmp_path / "headless.csv"
    headless.write_text("\ufeff0,any,1\n", encoding="utf-8")
    assert shelfrelay.simulate("paper-1", "cooperative", 1, orders=str(headless), horizon=400).orders["arrived"] == 1


def test_order_file_messages_show_the_text_as_written(tmp_path: Path) -> None:
    f = tmp_path / "bad.csv"
    f.write_text("0,any,Dé\u00a0x\n", encoding="utf-8")
    with pytest.raises(ShelfrelayError) as e:
        shelfrelay.simulate("paper-1", "cooperative", 1, orders=str(f), horizon=100)
    assert 'destination "Dé\u00a0x" is not a destination number' in str(e.value)
    assert "\\u{" not in str(e.value)


class _Answers:
    def __init__(self, pick: object) -> None:
        self.pick = pick

    def choose_pick(self, view: object) -> object:
        return self.pick

    def choose_drop(self, view: object, cargo: int) -> object:
        return view.destination_of(cargo)  # type: ignore[attr-defined]


@pytest.mark.parametrize("answer", [True, False, (True, None), (0, True)])
def test_a_bool_is_no_cargo_id(answer: object) -> None:
    with pytest.raises(StrategyError, match=r"\(a bool\) where a whole number"):
        shelfrelay.simulate("paper-1", [_Answers(answer)], 1)


class _Asks:
    """A strategy that asks its view one question with a bool where an id or a coordinate goes."""

    def __init__(self, method: str, arg: object) -> None:
        self.method, self.arg = method, arg

    def choose_pick(self, view: object) -> object:
        getattr(view, self.method)(self.arg)
        return None

    def choose_drop(self, view: object, cargo: int) -> object:
        return None


@pytest.mark.parametrize(
    ("method", "arg"),
    [("cargo", True), ("destination_of", False), ("pick_cost", True),
     ("on_shelf", (True, 0)), ("occupant", (0, False)), ("cost_to", (1, True)), ("drop_cost", (True, True))],
)
def test_a_view_takes_no_bool_for_an_id_or_a_coordinate(method: str, arg: object) -> None:
    with pytest.raises(StrategyError) as e:
        shelfrelay.simulate("paper-1", [_Asks(method, arg)], 1)
    text = f"{e.value} {e.value.__cause__!r}"
    assert "(a bool) where a whole number (a cargo id or a coordinate) belongs" in text, text


def test_a_view_still_takes_whole_numbers() -> None:
    seen: list[object] = []

    class Asks:
        def choose_pick(self, view: object) -> object:
            seen.append((view.cargo(0)["id"], view.on_shelf(view.cargo(0)["cell"])))  # type: ignore[attr-defined]
            return 0 if not seen[1:] else None

        def choose_drop(self, view: object, cargo: int) -> object:
            return view.destination_of(cargo)  # type: ignore[attr-defined]

    shelfrelay.simulate("paper-1", [Asks()], 1, max_steps=50)
    assert seen[0] == (0, 0)


def test_a_dispatch_env_serves_one_thread_at_a_time() -> None:
    pytest.importorskip("gymnasium")
    from shelfrelay.rl import DispatchEnv

    env = DispatchEnv("paper-1", robots=2)
    env.reset(seed=1)
    # Two threads stepping one env: one clear ShelfrelayError (never RuntimeError "Already borrowed").
    errors: list[BaseException] = []
    stop = threading.Event()

    def hammer() -> None:
        try:
            for _ in range(20_000):
                if stop.is_set():
                    return
                _, _, term, trunc, info = env.step(int(info_mask_first(env)))
                if term or trunc:
                    env.reset(seed=1)
        except BaseException as e:  # noqa: BLE001 (what the threads saw is the point)
            errors.append(e)
            stop.set()

    threads = [threading.Thread(target=hammer) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    stop.set()
    assert all(isinstance(e, ShelfrelayError) for e in errors), [repr(e) for e in errors]


def info_mask_first(env: object) -> int:
    """The first action the env's last observation allows."""
    mask = env._last["action_mask"]  # type: ignore[attr-defined]
    return int(mask.argmax())


def test_results_get_the_umask_and_the_lock_goes(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        out = tmp_path / "out"
        shelfrelay.sweep(["paper-1"], ["individual"], robots=1, seeds=2, out=out)
        assert stat.S_IMODE((out / "results.csv").stat().st_mode) == 0o640
    finally:
        os.umask(old)
    assert not (out / LOCK_NAME).exists()
    assert not list(out.glob(".*.tmp"))


def test_capacity_resumes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cap"
    argv = ["capacity", "--rates", "5", "--robots", "1", "--seeds", "2", "--horizon", "600",
            "--strategies", "individual", "--out", str(out)]
    assert cli.main(argv) == 0
    first = (out / "results.csv").read_text(encoding="utf-8")
    capsys.readouterr()
    assert cli.main(argv) == 2
    assert "use --resume" in capsys.readouterr().err
    assert cli.main([*argv, "--resume"]) == 0
    assert (out / "results.csv").read_text(encoding="utf-8") == first
    assert not (out / LOCK_NAME).exists()


def _bomb(path: Path, header: str, filler: bytes, copies: int) -> Path:
    import gzip

    with gzip.open(path, "wb", compresslevel=9) as f:
        f.write(header.encode() + b"\n")
        for _ in range(copies):
            f.write(filler)
    return path


def test_a_gzip_bomb_is_refused_before_it_is_unpacked(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    import gzip

    from shelfrelay import viewer

    real = tmp_path / "real.trace.gz"
    shelfrelay.simulate("paper-1", "cooperative", 2, trace=str(real))
    header = gzip.open(real, "rt", encoding="utf-8").readline().rstrip("\n")
    monkeypatch.setattr(viewer, "_RATIO_FREE", 1_000_000)  # the same rule, at a size a test can write
    bomb = _bomb(tmp_path / "bomb.trace.gz", header, b"\n" * (1 << 20), 40)  # 40 MB in ~40 KB
    with pytest.raises(ShelfrelayError, match="more than 50 times its .* bytes .*gzip bomb"):
        viewer.check_stream(bomb)
    with pytest.raises(ShelfrelayError, match="gzip bomb"):
        viewer.read_stream(bomb)
    for argv in (["export-html", str(bomb), "-o", str(tmp_path / "b.html")], ["view", "--no-browser", str(bomb)]):
        assert cli.main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "gzip bomb" in err and "Traceback" not in err, err
    # A real trace is not touched by the rule (it unpacks to about 5 times its size) ...
    assert viewer.check_stream(real)["format"] == "shelfrelay-trace"
    # ... and the events read into memory are bounded too.
    with pytest.raises(ShelfrelayError, match="more than 10 events, more than read_stream holds"):
        viewer.read_stream(real, max_events=10)
    monkeypatch.setattr(viewer, "MAX_PAGE_EVENTS", 10)
    with pytest.raises(ShelfrelayError, match="more than 10 events, more than the viewer reads"):
        viewer.check_stream(real)

"""A run's time series, :class:`TimeSeries` (``RunResult.series()``, ``World.series()``): columns
of counts every few steps (docs/stepping.md). Uses :mod:`shelfrelay.checks` and
:mod:`shelfrelay.notebook_tables`.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from typing import Any

from shelfrelay.checks import require_pandas, shown
from shelfrelay.exceptions import ParameterError

__all__ = ["ORDER_SERIES_COLUMNS", "SERIES_COLUMNS", "TimeSeries"]

#: The columns of a time series, in order: the step, cargo delivered so far, robots by what they
#: are doing at the end of the step (the five add up to the fleet), and waits started so far.
SERIES_COLUMNS = ("t", "delivered", "moving", "handling", "waiting", "idle", "parked", "waits")
#: The columns a run with arriving orders adds: orders arrived so far, and the backlog (arrived,
#: not delivered yet).
ORDER_SERIES_COLUMNS = ("arrived", "backlog")


class TimeSeries(Mapping[str, list[int]]):
    """A run's time series as columns: a read-only mapping from each of :data:`SERIES_COLUMNS`
    (and, for a run with arriving orders, :data:`ORDER_SERIES_COLUMNS`) to its list of values, one
    per row. Rows are every ``every`` steps from step 0, and the last step
    of the run (or of the world so far). ``as_frame()`` gives a pandas ``DataFrame``.
    """

    def __init__(self, columns: Mapping[str, list[int]], every: int) -> None:
        names = [*SERIES_COLUMNS, *(k for k in ORDER_SERIES_COLUMNS if k in columns)]
        self._columns = {k: list(columns[k]) for k in names}
        #: Steps between rows (the last row may be closer: it is the last step).
        self.every = every

    @classmethod
    def from_json(cls, text: str, every: int | None = None) -> TimeSeries:
        """The series the core recorded (JSON), keeping every ``every``-th step (a multiple of the
        recorded interval; ``None``: all rows) and the last row."""
        d = json.loads(text)
        recorded = int(d["every"])
        if every is None:
            return cls(d, recorded)
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ParameterError(f"invalid parameter every: {shown(every)}; allowed: a whole number, 1 or more")
        if every % recorded:
            raise ParameterError(
                f"invalid parameter every: {every}; this series was recorded every {recorded} "
                f"step(s), so allowed: a multiple of {recorded}"
            )
        ts = d["t"]
        keep = [i for i, t in enumerate(ts) if t % every == 0 or i == len(ts) - 1]
        names = [*SERIES_COLUMNS, *(k for k in ORDER_SERIES_COLUMNS if k in d)]
        return cls({k: [d[k][i] for i in keep] for k in names}, every)

    def __getitem__(self, key: str) -> list[int]:
        return self._columns[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._columns)

    def __len__(self) -> int:
        return len(self._columns)

    @property
    def rows(self) -> int:
        """The number of rows."""
        return len(self._columns["t"])

    def as_dict(self) -> dict[str, list[int]]:
        """The columns as a plain dict of lists."""
        return {k: list(v) for k, v in self._columns.items()}

    def as_frame(self) -> Any:
        """The series as a pandas ``DataFrame`` indexed by step ``t`` (the ``shelfrelay[frames]``
        extra).

        Raises:
            ShelfrelayError: pandas is not installed, naming the extra.
        """
        pd = require_pandas("TimeSeries.as_frame()")
        return pd.DataFrame(self._columns).set_index("t")

    def __repr__(self) -> str:
        return f"TimeSeries(rows={self.rows}, every={self.every})"

    def _repr_html_(self) -> str:
        """A table of the series for a notebook (:func:`shelfrelay.notebook.series_html`)."""
        from shelfrelay.notebook_tables import series_html

        return series_html(self)

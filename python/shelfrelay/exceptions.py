"""The exceptions shelfrelay raises: one hierarchy, rooted at :class:`ShelfrelayError`.

The classes live in the native core (so Rust errors map onto them directly) and are re-exported
here. ``ParameterError`` is raised for a bad value of an argument, ``UnknownNameError`` for an
unknown layout, strategy or parameter name (its message lists the valid ones), ``LayoutError`` for a
layout that cannot be parsed or cannot work (its message names the file, line and column, or the
cell), ``StrategyError`` for a strategy written in Python that raised or answered against the rules
(naming the robot and the step; the Python exception is its ``__cause__``), and ``InternalError``
for a bug in shelfrelay.
"""

from shelfrelay._core import (
    InternalError,
    LayoutError,
    ParameterError,
    ShelfrelayError,
    StrategyError,
    UnknownNameError,
)

__all__ = [
    "InternalError",
    "LayoutError",
    "ParameterError",
    "ShelfrelayError",
    "StrategyError",
    "UnknownNameError",
]

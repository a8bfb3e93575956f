"""Strategies written in Python, named by text so they go wherever a strategy tag goes: the command
line (``shelfrelay run --strategy my_rules.py:Nearest``), sweep files and ``sweep()``, mixed fleets
(``"my_rules.py:Nearest,cooperative"``), and Dask workers (which load the name again).

A name is ``FILE.py:NAME`` (a Python file, relative to the working directory) or ``MODULE:NAME``
(an importable module, such as ``my_package.rules``); ``NAME`` is a class in it, made once per
robot with no arguments, or an object with ``choose_pick(view)`` and ``choose_drop(view, cargo)``
(see ``docs/stepping.md``). Built-in tags never contain ``:``. The name is the strategy's label in
results, so a results.csv row says which file and class produced it.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
import threading
from pathlib import Path
from typing import Any

from shelfrelay.exceptions import UnknownNameError

__all__ = ["SPEC_FORMS", "is_spec", "load_strategy", "rebase"]

#: The forms of a name, for messages and help texts.
SPEC_FORMS = "FILE.py:NAME or MODULE:NAME (a class or object with choose_pick and choose_drop)"

_lock = threading.Lock()
#: Files loaded so far: (resolved path, modification time) -> module.
_files: dict[tuple[str, int], Any] = {}


def is_spec(tag: Any) -> bool:
    """Whether ``tag`` names a Python strategy (``FILE.py:NAME`` or ``MODULE:NAME``)."""
    return isinstance(tag, str) and ":" in tag


def _is_file(where: str) -> bool:
    return where.endswith(".py") or "/" in where or "\\" in where


def rebase(spec: str, base_dir: Path) -> str:
    """``spec`` with a relative ``FILE.py`` read from ``base_dir`` (as a sweep file's relative
    paths are); other names unchanged."""
    where, _, name = spec.rpartition(":")
    if not is_spec(spec) or not _is_file(where.strip()) or Path(where.strip()).is_absolute():
        return spec
    return f"{base_dir / where.strip()}:{name}"


def _load_file(path: Path, spec: str) -> Any:
    try:
        key = (str(path.resolve()), path.stat().st_mtime_ns)
    except OSError as e:
        raise UnknownNameError(
            f"unknown strategy {spec!r}: cannot read {path}: {e.strerror}; allowed: {SPEC_FORMS}"
        ) from None
    with _lock:
        if key in _files:
            return _files[key]
        name = f"shelfrelay_strategy_{len(_files)}_{path.stem}"
        loader = importlib.util.spec_from_file_location(name, path)
        if loader is None or loader.loader is None:
            raise UnknownNameError(f"unknown strategy {spec!r}: {path} is not a Python file; allowed: {SPEC_FORMS}")
        module = importlib.util.module_from_spec(loader)
        sys.modules[name] = module  # so that pickling and dataclasses find the module
        try:
            loader.loader.exec_module(module)
        except Exception as e:
            del sys.modules[name]
            raise UnknownNameError(
                f"strategy {spec!r}: running {path} raised {type(e).__name__}: {e}"
            ) from e
        _files[key] = module
        return module


def load_strategy(spec: str) -> Any:
    """The class or object ``spec`` names (see the module's doc).

    Raises:
        UnknownNameError: the file or module cannot be found or loaded, or has no such name (the
            message says which, and the forms allowed).
    """
    where, _, name = spec.rpartition(":")
    where, name = where.strip(), name.strip()
    if not where or not name.isidentifier():
        raise UnknownNameError(f"unknown strategy {spec!r}: not of the form {SPEC_FORMS}")
    if _is_file(where):
        module = _load_file(Path(where), spec)
    else:
        try:
            module = importlib.import_module(where)
        except ImportError as e:
            raise UnknownNameError(
                f"unknown strategy {spec!r}: cannot import module {where!r} ({e}); allowed: {SPEC_FORMS}"
            ) from None
        except Exception as e:
            raise UnknownNameError(f"strategy {spec!r}: importing {where} raised {type(e).__name__}: {e}") from e
    try:
        return getattr(module, name)
    except AttributeError:
        found = sorted(k for k, v in vars(module).items() if isinstance(v, type) and not k.startswith("_"))
        raise UnknownNameError(
            f"unknown strategy {spec!r}: {where} has no {name!r}"
            + (f"; its classes: {', '.join(found)}" if found else "")
        ) from None

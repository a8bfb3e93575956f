"""Checks the project's structure (issue 24): no source file over 600 lines, no import cycle.

Usage: ``python tools/structure.py`` prints every problem and exits 1 if there is one (0 and a
one-line summary if there is none). ``tests/test_structure.py`` runs it. ``--uses`` prints what
each file of the core crate uses, ``--py-uses`` what each module of the Python package imports:
the tables in docs/architecture.md.

What it checks:

- **Size.** Every ``.rs``, ``.py`` and ``.js`` file of the project (not under a ``tests/`` folder,
  not in ``.venv``, ``target`` or other build output) has at most ``LIMIT`` lines, not counting a
  Rust file's ``#[cfg(test)]`` modules (a file that is itself such a module, like
  ``layout/movingai/tests.rs``, is not counted at all).
- **No import cycle** among the modules (module = file) of the core crate, of the binding crate
  and of the Python package ``python/shelfrelay``.

  Rust: an edge is every path that starts with ``crate::``, ``super::`` or ``self::``, in a
  ``use`` line or in code, and every ``use`` of a child module the file declares (``mod x;`` ...
  ``use x::Y``). A path leads to the deepest module file it names
  (``crate::orders::spec::OrderSpec`` -> ``orders/spec.rs``; ``crate::orders::OrderSpec`` ->
  ``orders/mod.rs``). Not counted: comments (doc links), test modules, and a module's use of its
  own submodules (``world.rs`` -> ``world/motion.rs``; ``trace.rs`` re-exporting
  ``trace/stream.rs``): a module declares its submodules and they are part of it, so a child
  reaching back to its parent with ``super::`` is no cycle; what a submodule uses outside its
  parent counts as used by the parent too (and so on up), so ``p -> q -> p`` through a child of
  ``p`` is a cycle.

  Python: every ``import``/``from ... import`` anywhere in a file, in functions and under
  ``if TYPE_CHECKING:`` too (a cycle hidden in a function is still a cycle of the design).
  ``from pkg import name`` leads to ``pkg/name.py`` when that is a module, else to
  ``pkg/__init__.py``.

``PENDING`` lists the files other work is still splitting: they are left out of both checks until
they land split (then remove them from the list).
"""

from __future__ import annotations

import ast
import os
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LIMIT = 600

# Files still being split by work in progress (issue 24), left out of both checks; the lead
# shrinks this list when each lands split on main.
PENDING: set[str] = set()

SKIP_DIRS = {".git", ".venv", "venv", "target", "node_modules", "build", "dist", "__pycache__",
             "tests"}
EXTS = (".rs", ".py", ".js")

RUST_CRATES = {
    "core crate": "crates/shelfrelay-core/src",
    "binding crate": "crates/shelfrelay-py/src",
}
PY_PACKAGE = "python/shelfrelay"


def source_files(root: Path = ROOT) -> list[Path]:
    """Every .rs, .py and .js file of the project, tests and build output left out."""
    out = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d not in SKIP_DIRS and not d.startswith("."))
        for f in sorted(filenames):
            if f.endswith(EXTS):
                out.append(Path(dirpath) / f)
    return out


def rel(p: Path, root: Path = ROOT) -> str:
    return p.relative_to(root).as_posix()


# ---------------------------------------------------------------- Rust


_CHAR = re.compile(r"'(?:\\(?:u\{[0-9a-fA-F]+\}|x[0-9a-fA-F]{2}|.)|[^\\'\n])'")


def strip_comments(text: str) -> str:
    """Rust text with comments and string literals blanked (newlines kept, so lines still count)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append("\n" * text.count("\n", i, j))
            i = j
        elif c == "r" and re.match(r'r#*"', text[i:i + 10]) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")):
            m = re.match(r'r(#*)"', text[i:])
            end = text.find('"' + m.group(1), i + len(m.group(0)))
            end = n if end < 0 else end + 1 + len(m.group(1))
            out.append('""' + "\n" * text.count("\n", i, end))
            i = end
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j + 1
        elif c == "'" and (m := _CHAR.match(text, i)):
            out.append("' '")
            i = m.end()
        else:
            out.append(c)
            i += 1
    return "".join(out)


def _block_end(text: str, open_at: int) -> int:
    """The index just after the brace that closes the one at `open_at` (comments stripped)."""
    depth = 0
    for j in range(open_at, len(text)):
        if text[j] == "{":
            depth += 1
        elif text[j] == "}":
            depth -= 1
            if depth == 0:
                return j + 1
    return len(text)


_TEST_MOD = re.compile(r"#\[cfg\(test\)\]\s*(?:#\[[^\]]*\]\s*)*(?:pub(?:\([^)]*\))?\s+)?mod\s+(\w+)\s*([;{])")


def without_tests(code: str) -> tuple[str, list[str]]:
    """Rust code (comments stripped) with its `#[cfg(test)]` modules blanked (lines kept), and
    the names of test modules kept in files of their own (`#[cfg(test)] mod tests;`)."""
    files = []
    while True:
        m = _TEST_MOD.search(code)
        if not m:
            return code, files
        if m.group(2) == ";":
            files.append(m.group(1))
            end = m.end()
        else:
            end = _block_end(code, m.end() - 1)
        code = code[: m.start()] + "\n" * code.count("\n", m.start(), end) + code[end:]


def rust_lines(text: str) -> int:
    """Lines of a Rust file without its `#[cfg(test)]` modules (their lines are not counted)."""
    total = text.count("\n") + (0 if text.endswith("\n") or not text else 1)
    return total - _blanked_test_lines(text)


def _blanked_test_lines(text: str) -> int:
    stripped = strip_comments(text)
    n = 0
    while True:
        m = _TEST_MOD.search(stripped)
        if not m:
            return n
        end = m.end() if m.group(2) == ";" else _block_end(stripped, m.end() - 1)
        n += stripped.count("\n", m.start(), end) + 1
        stripped = stripped[: m.start()] + stripped[end:]


def rust_modules(src: Path) -> dict[tuple[str, ...], Path]:
    """The module path (`()` for the crate root) of every file of a crate's `src`, test files
    (`#[cfg(test)] mod x;`) left out."""
    mods: dict[tuple[str, ...], Path] = {}
    for p in sorted(src.rglob("*.rs")):
        parts = p.relative_to(src).with_suffix("").parts
        if parts in (("lib",), ("main",)):
            parts = ()
        elif parts[-1] == "mod":
            parts = parts[:-1]
        mods[tuple(parts)] = p
    tests = set()
    for path, p in mods.items():
        _, test_files = without_tests(strip_comments(p.read_text(encoding="utf-8")))
        tests.update(path + (t,) for t in test_files)
    return {k: v for k, v in mods.items() if k not in tests}


def _use_trees(code: str):
    """Every `use` statement's paths, expanded (`use a::{b, c::d}` -> a::b, a::c::d)."""
    for m in re.finditer(r"\buse\s+([^;]+);", code):
        tree = re.sub(r"\s+as\s+\w+", "", m.group(1))  # `use a::B as C` uses a::B
        yield from _expand(re.sub(r"\s+", "", tree))


def _expand(tree: str, prefix: str = ""):
    brace = tree.find("{")
    if brace < 0:
        yield prefix + tree
        return
    head, body = tree[:brace], tree[brace + 1: tree.rfind("}")]
    depth, start = 0, 0
    for i, c in enumerate(body + ","):
        if c == "{":
            depth += 1
        elif c == "}":
            depth -= 1
        elif c == "," and depth == 0:
            part = body[start:i]
            start = i + 1
            if part:
                yield from _expand(part, prefix + head)


_PATH = re.compile(r"(?<![\w:])((?:crate|super|self)(?:::\w+)+)")


def rust_edges(mods: dict[tuple[str, ...], Path], contain: bool = True) -> dict[tuple[str, ...], set[tuple[str, ...]]]:
    """The modules each module uses (see the module docstring for what counts); with `contain`,
    a module also uses what its submodules use outside it."""
    THROUGH.clear()
    edges = {}
    for me, p in mods.items():
        code, _ = without_tests(strip_comments(p.read_text(encoding="utf-8")))
        children = set(re.findall(r"^\s*(?:pub(?:\([^)]*\))?\s+)?mod\s+(\w+)\s*;", code, re.M))
        paths = []
        for u in _use_trees(code):
            u = u.lstrip(":")
            first = u.split("::")[0]
            if first in ("crate", "super", "self") or first in children:
                paths.append(u if first != "self" or "::" in u else "self")
        code_wo_use = re.sub(r"\buse\s+[^;]+;", "", code)
        paths += _PATH.findall(code_wo_use)
        out = set()
        for path in paths:
            target = resolve(me, path.split("::"), mods, children)
            # A module's own submodules are part of it: using them is no edge.
            if target is not None and target[: len(me)] != me:
                out.add(target)
        edges[me] = out
    # ... and what they use outside it, it uses: a submodule's uses count for every module that
    # contains it (else p -> q -> p through p's child would go unseen).
    for me, targets in list(edges.items()) if contain else ():
        for n in range(len(me)):
            parent = me[:n]
            if parent in edges:
                for t in targets:
                    if t[:n] != parent and t not in edges[parent]:
                        edges[parent].add(t)
                        THROUGH[(parent, t)] = me
    return edges


#: `(module, target) -> submodule` for the uses a module has only through one of its submodules
#: (see `rust_edges`), so a cycle's message can name it.
THROUGH: dict[tuple, tuple] = {}


def _chain(c: list, mods: dict, root: Path) -> str:
    """A cycle as `a -> b (through its b/x.rs) -> a`."""
    out = []
    for i, m in enumerate(c):
        step = rel(mods[m], root)
        nxt = c[i + 1] if i + 1 < len(c) else None
        if nxt is not None and (m, nxt) in THROUGH:
            step += f" (through its {rel(mods[THROUGH[(m, nxt)]], root)})"
        out.append(step)
    return " -> ".join(out)


def resolve(me, segs, mods, children):
    """The deepest known module a path names, from module `me`."""
    here = list(me)
    i = 0
    if segs[0] == "crate":
        here, i = [], 1
    else:
        while i < len(segs) and segs[i] in ("super", "self"):
            if segs[i] == "super":
                here = here[:-1]
            i += 1
        if i == 0 and segs[0] in children:
            here = list(me)
    best = tuple(here)
    for s in segs[i:]:
        here.append(s)
        if tuple(here) in mods:
            best = tuple(here)
        else:
            break
    return best if best in mods else None


# ---------------------------------------------------------------- Python


def py_modules(pkg: Path) -> dict[tuple[str, ...], Path]:
    """The dotted name (as a tuple, `shelfrelay` first) of every module file of the package."""
    mods = {}
    for p in sorted(pkg.rglob("*.py")):
        parts = (pkg.name,) + p.relative_to(pkg).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[parts] = p
    return mods


def py_edges(mods: dict[tuple[str, ...], Path]) -> dict[tuple[str, ...], set[tuple[str, ...]]]:
    """The package modules each module imports (anywhere in the file). A native module (a `.pyi`
    stub or a compiled file beside the sources, like `_core`) is not a module of this check."""
    native = set()
    for p in mods.values():
        for f in p.parent.iterdir():
            if f.suffix in (".pyi", ".so", ".pyd") and not (f.with_suffix(".py")).exists():
                base = next(k for k, v in mods.items() if v == p)
                pkg = base if p.name == "__init__.py" else base[:-1]
                native.add(pkg + (f.name.split(".")[0],))
    edges = {}
    for me, p in mods.items():
        tree = ast.parse(p.read_text(encoding="utf-8"), filename=str(p))
        is_pkg = p.name == "__init__.py"
        out = set()
        for node in ast.walk(tree):
            targets = []
            if isinstance(node, ast.Import):
                targets = [tuple(a.name.split(".")) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = list(me if is_pkg else me[:-1])
                    base = base[: len(base) - (node.level - 1)]
                else:
                    base = []
                base += node.module.split(".") if node.module else []
                for a in node.names:
                    sub = tuple(base) + (a.name,)
                    targets.append(sub if sub in mods or sub in native else tuple(base))
            for t in targets:
                if any(t[: len(n)] == n for n in native):
                    continue
                while t and t not in mods:
                    t = t[:-1]
                if t and t != me:
                    out.add(t)
        edges[me] = out
    return edges


# ---------------------------------------------------------------- cycles


def cycles(edges: dict) -> list[list]:
    """The cycles of a graph: one per strongly connected component of more than one node (or a
    node using itself), as a path through it."""
    index, low, stack, on, comps = {}, {}, [], set(), []
    counter = [0]

    def strong(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(edges):
        if v not in index:
            strong(v)
    return [_one_cycle(c, edges) for c in comps]


def _one_cycle(comp, edges):
    """A shortest cycle through the first node of a strongly connected component."""
    inside = set(comp)
    start = comp[0]
    prev = {start: None}
    queue = [start]
    for v in queue:
        for w in sorted(edges.get(v, ())):
            if w == start:
                path = [v]
                while prev[path[-1]] is not None:
                    path.append(prev[path[-1]])
                return list(reversed(path)) + [start]
            if w in inside and w not in prev:
                prev[w] = v
                queue.append(w)
    return comp


# ---------------------------------------------------------------- report


def problems(root: Path = ROOT, pending=PENDING, limit: int = LIMIT) -> list[str]:
    """Every structure problem of the project at `root`, one line each."""
    out = []
    for p in source_files(root):
        r = rel(p, root)
        if r in pending:
            continue
        text = p.read_text(encoding="utf-8")
        n = rust_lines(text) if p.suffix == ".rs" else text.count("\n") + (not text.endswith("\n") and bool(text))
        if p.suffix == ".rs" and _is_test_file(p):
            continue
        if n > limit:
            out.append(f"{r}: {n} lines (tests excluded); allowed: at most {limit}: split it by the concepts it holds")
    for name, src in RUST_CRATES.items():
        mods = rust_modules(root / src)
        mods = {k: v for k, v in mods.items() if rel(v, root) not in pending}
        edges = rust_edges(mods)
        for c in cycles(edges):
            out.append(f"import cycle in the {name}: {_chain(c, mods, root)}")
    pkg = root / PY_PACKAGE
    mods = {k: v for k, v in py_modules(pkg).items() if rel(v, root) not in pending}
    edges = py_edges(mods)
    for c in cycles(edges):
        chain = " -> ".join(rel(mods[m], root) for m in c)
        out.append(f"import cycle in the Python package: {chain}")
    return out


def _is_test_file(p: Path) -> bool:
    """Whether a Rust file is a test module of its parent (`#[cfg(test)] mod NAME;`)."""
    name = p.stem
    for parent in (p.parent / "mod.rs", p.parent.with_suffix(".rs"), p.parent / "lib.rs"):
        if parent.exists() and parent != p:
            _, files = without_tests(strip_comments(parent.read_text(encoding="utf-8")))
            if name in files:
                return True
    return False


def uses_table(root: Path = ROOT) -> str:
    """A Markdown table of what each file of the core crate uses of the crate (its own submodules
    left out), for docs/architecture.md."""
    src = root / RUST_CRATES["core crate"]
    mods = rust_modules(src)
    edges = rust_edges(mods, contain=False)
    lines = ["| File | Uses |", "|---|---|"]
    for m in sorted((m for m in mods if m), key=lambda m: rel(mods[m], src)):
        uses = sorted({rel(mods[t], src) for t in edges[m] if t})
        lines.append(f"| `{rel(mods[m], src)}` | {', '.join(f'`{u}`' for u in uses) or 'nothing of the crate'} |")
    return "\n".join(lines)


def py_uses_table(root: Path = ROOT) -> str:
    """A Markdown table of what each module of the Python package imports of the package (in
    functions too), for docs/architecture.md."""
    pkg = root / PY_PACKAGE
    mods = py_modules(pkg)
    edges = py_edges(mods)
    lines = ["| Module | Imports |", "|---|---|"]
    for m in sorted(mods, key=lambda m: rel(mods[m], pkg)):
        uses = sorted({rel(mods[t], pkg) for t in edges[m]})
        lines.append(f"| `{rel(mods[m], pkg)}` | {', '.join(f'`{u}`' for u in uses) or 'nothing of the package'} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Prints the structure problems; exit 1 if there is any. `--uses` / `--py-uses`: prints the
    core crate's / the Python package's table of uses instead (docs/architecture.md)."""
    argv = sys.argv[1:] if argv is None else argv
    if argv == ["--uses"]:
        print(uses_table())
        return 0
    if argv == ["--py-uses"]:
        print(py_uses_table())
        return 0
    found = problems()
    for line in found:
        print(line)
    if found:
        print(f"{len(found)} structure problem(s)", file=sys.stderr)
        return 1
    pending = f" ({len(PENDING)} file(s) pending: {', '.join(sorted(PENDING))})" if PENDING else ""
    print(f"structure ok: no source file over {LIMIT} lines, no import cycle{pending}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

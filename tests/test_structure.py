"""The project's structure (issue 24): no source file over 600 lines, no import cycle.

``tools/structure.py`` is the checker (its docstring says what counts); these tests run it on the
project and check that it finds what it should on small made-up projects.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import structure  # noqa: E402


def test_the_project_has_no_long_file_and_no_import_cycle() -> None:
    found = structure.problems()
    assert found == [], "\n".join(found)


def test_pending_files_exist() -> None:
    # A name left in PENDING after its file was split away would hide nothing: drop it.
    missing = [p for p in structure.PENDING if not (ROOT / p).exists()]
    assert missing == []


def _project(tmp_path: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        p = tmp_path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text, encoding="utf-8")
    (tmp_path / structure.PY_PACKAGE).mkdir(parents=True, exist_ok=True)
    for src in structure.RUST_CRATES.values():
        (tmp_path / src).mkdir(parents=True, exist_ok=True)
    return tmp_path


def test_a_long_file_is_found_but_test_code_is_not_counted(tmp_path: Path) -> None:
    core = structure.RUST_CRATES["core crate"]
    body = "fn f() {}\n" * 590
    tests = "#[cfg(test)]\nmod tests {\n    #[test]\n    fn t() {\n        let s = \"}\";\n    }\n" + "    // x\n" * 50 + "}\n"
    root = _project(tmp_path, {
        f"{core}/lib.rs": "mod ok;\nmod long;\n",
        f"{core}/ok.rs": body + tests,
        f"{core}/long.rs": body + "fn g() {}\n" * 11,
        "python/shelfrelay/big.py": "x = 1\n" * 601,
        "python/shelfrelay/viewer/static/app.js": "let a;\n" * 600,
        "tests/test_huge.py": "x = 1\n" * 5000,
    })
    found = structure.problems(root, pending=set())
    assert any(f.startswith(f"{core}/long.rs: 601 lines") for f in found), found
    assert any(f.startswith("python/shelfrelay/big.py: 601 lines") for f in found), found
    assert not any("ok.rs" in f or "app.js" in f or "test_huge" in f for f in found), found
    assert structure.problems(root, pending={f"{core}/long.rs", "python/shelfrelay/big.py"}) == []


def test_rust_cycles_through_use_lines_and_paths_are_found(tmp_path: Path) -> None:
    core = structure.RUST_CRATES["core crate"]
    root = _project(tmp_path, {
        f"{core}/lib.rs": "pub mod a;\npub mod b;\npub mod c;\n",
        f"{core}/a.rs": "use crate::b::{self, Thing};\n// crate::c::X in a comment is no use\n",
        f"{core}/b.rs": "pub struct Thing;\nfn f() { crate::c::g(); }\n",
        f"{core}/c.rs": "pub fn g() {}\nuse crate::{error::E, a::Y};\n",
    })
    found = structure.problems(root, pending=set())
    assert len(found) == 1 and "import cycle in the core crate" in found[0], found
    assert all(f"{core}/{m}.rs" in found[0] for m in "abc"), found
    # Only in a comment, or only in a test module: no edge, no cycle.
    (root / core / "c.rs").write_text(
        "pub fn g() {}\n/* use crate::a::Y; */\n#[cfg(test)]\nmod tests {\n    use crate::a::Y;\n}\n"
    )
    assert structure.problems(root, pending=set()) == []


def test_a_module_may_use_its_children_but_not_a_module_that_uses_it(tmp_path: Path) -> None:
    core = structure.RUST_CRATES["core crate"]
    root = _project(tmp_path, {
        f"{core}/lib.rs": "pub mod p;\npub mod q;\n",
        f"{core}/p/mod.rs": "mod kid;\npub use kid::K;\npub use self::kid::K as K2;\npub struct P;\n",
        f"{core}/p/kid.rs": "use super::P;\npub struct K;\n",
        f"{core}/q.rs": "pub struct Q;\n",
    })
    # The parent re-exports its child, the child uses the parent: one module, no cycle.
    assert structure.problems(root, pending=set()) == []
    # A child using a module outside its parent that uses the parent: a cycle.
    (root / core / "p/kid.rs").write_text("use super::P;\nuse crate::q::Q;\npub struct K;\n")
    (root / core / "q.rs").write_text("pub struct Q;\nfn f() -> crate::p::P { crate::p::P }\n")
    found = structure.problems(root, pending=set())
    assert len(found) == 1 and "p/mod.rs" in found[0] and "q.rs" in found[0], found
    assert "(through its crates/shelfrelay-core/src/p/kid.rs)" in found[0], found


def test_python_cycles_count_imports_inside_functions(tmp_path: Path) -> None:
    root = _project(tmp_path, {
        "python/shelfrelay/__init__.py": "from shelfrelay.one import f\n",
        "python/shelfrelay/one.py": "def f():\n    from shelfrelay import two\n    return two\n",
        "python/shelfrelay/two.py": "from . import one\n",
        "python/shelfrelay/_core.pyi": "def x() -> None: ...\n",
        "python/shelfrelay/three.py": "from shelfrelay import _core\nfrom shelfrelay._core import x\n",
    })
    found = structure.problems(root, pending=set())
    assert len(found) == 1 and "import cycle in the Python package" in found[0], found
    assert "one.py" in found[0] and "two.py" in found[0] and "three.py" not in found[0], found

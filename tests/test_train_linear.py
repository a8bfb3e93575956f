"""examples/rl/train_linear.py: saved weights are checked before use (its evaluations of the shipped
weights are docs/rl.md's output blocks, which tests/test_docs.py reruns)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "examples" / "rl" / "train_linear.py"


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=120)


def test_bad_weights_files_are_refused_with_the_reason(tmp_path):
    p = run("--weights", str(tmp_path / "missing.json"))
    assert p.returncode != 0 and "cannot read weights from" in p.stderr and "missing.json" in p.stderr
    short = tmp_path / "short.json"
    short.write_text(json.dumps({"weights": [0.0, 1.0]}))
    p = run("--weights", str(short))
    assert p.returncode != 0 and "holds 2 weights; allowed: 20" in p.stderr


def test_the_shipped_weights_have_the_scripts_shape():
    for layout in ("paper-1", "paper-2"):
        w = json.loads((SCRIPT.parent / f"linear-{layout}.json").read_text())
        assert w["layout"] == layout and w["robots"] == 4 and len(w["weights"]) == 20

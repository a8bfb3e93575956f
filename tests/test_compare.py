"""`python -m shelfrelay.experiments.compare`: the table and its Welch verdicts, bad input."""

from __future__ import annotations

from shelfrelay.experiments.compare import main


def test_compare_prints_means_ratio_and_verdict(capsys):
    assert main(["--layouts", "paper-1", "--robots", "4", "--seeds", "1-5", "--strategies", "relay,individual"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("| layout | robots | relay | individual | relay / best other | Welch 95% |")
    row = [c.strip() for c in out[2].strip("|").split("|")]
    assert row[:2] == ["paper-1", "4"]
    relay, ind = float(row[2]), float(row[3])
    assert row[4] == f"{relay / ind:.2f} (individual)"
    assert row[5] == "better", "relay is far faster than individual here (docs/model.md)"


def test_compare_tests_the_first_k_each_against_those_after_it(capsys):
    args = ["--layouts", "paper-1", "--robots", "4", "--seeds", "1-4", "--strategies", "adaptive,relay,individual",
            "--tested", "2"]
    assert main(args) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].endswith("| adaptive / best other | Welch 95% | relay / best after it | Welch 95% |")
    row = [c.strip() for c in out[2].strip("|").split("|")]
    adaptive, relay, ind = map(float, row[2:5])
    assert row[5].endswith(f"({'relay' if relay <= ind else 'individual'})")
    assert row[7] == f"{relay / ind:.2f} (individual)"
    assert main(args[:-1] + ["3"]) == 2
    assert "invalid --tested 3; allowed: 1 to 2" in capsys.readouterr().err


def test_compare_refuses_bad_input(capsys):
    assert main(["--strategies", "relay,nope", "--robots", "1", "--seeds", "1"]) == 2
    assert "nope" in capsys.readouterr().err
    assert main(["--param", "gt"]) == 2
    assert "NAME=VALUE" in capsys.readouterr().err
    assert main(["--seeds", "x"]) == 2

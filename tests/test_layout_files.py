"""Layout files: the byte cap, the file named in every error, BOM and line ends, extensions."""

from __future__ import annotations

import os
import re

import pytest
import shelfrelay
from shelfrelay import Layout, LayoutError
from shelfrelay.cli import main

TINY = "+-+D\n|S|.\nP-+.\n"
# An empty shelf at (3, 2) with a track only on its left: cooperative robots handed cargo onto it
# that nobody could pick up, and the run jammed ("4 of 5 delivered").
DEAD = "+-+-+D\n|S|S|D\n|S|s..\n|S|S|D\nPP+-+.\n"
CAP = "larger than 16777216 bytes (16 MiB), the limit for a layout file"
CAP_RE = re.escape(CAP)


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_an_endless_file_is_read_only_up_to_the_cap(capsys):
    with pytest.raises(LayoutError, match=rf"^/dev/zero: invalid layout: the file is {CAP_RE}"):
        Layout.from_file("/dev/zero")
    assert main(["run", "--layout", "/dev/zero"]) == 2
    err = capsys.readouterr().err
    assert err == f"shelfrelay: error: /dev/zero: invalid layout: the file is {CAP}\n"


def test_a_file_over_the_cap_is_refused_and_one_at_it_is_read(tmp_path):
    text = TINY + "# " + "x" * (16 * 1024 * 1024 - len(TINY) - 2)
    at_cap = tmp_path / "at-cap.txt"
    at_cap.write_text(text)
    assert Layout.from_file(at_cap).name == "at-cap"
    over = tmp_path / "over.txt"
    over.write_text(text + "x")
    with pytest.raises(LayoutError, match=CAP_RE):
        Layout.from_file(over)


def test_layout_errors_name_the_file(tmp_path, capsys):
    dead = tmp_path / "dead.txt"
    dead.write_text(DEAD)
    want = f"{dead}: invalid layout at cell (x=3, y=2): this empty shelf has a track only on its left"
    with pytest.raises(LayoutError) as e:
        Layout.from_file(dead)
    assert str(e.value).startswith(want)
    assert main(["run", "--layout", str(dead), "--robots", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"shelfrelay: error: {want}") and err.count("\n") == 1
    bad = tmp_path / "bad.toml"
    bad.write_text("tables = 3\nplaces = 0\ndestinations = 1\n")
    with pytest.raises(shelfrelay.ParameterError, match=rf"^{re.escape(str(bad))}: invalid parameter places: 0"):
        Layout.from_file(bad)
    latin1 = tmp_path / "latin1.txt"
    latin1.write_bytes(b"+-+D\n|S|\xe9\nP-+.\n")
    with pytest.raises(LayoutError, match=rf"^{re.escape(str(latin1))}: invalid layout: the file is not UTF-8"):
        Layout.from_file(latin1)


def test_a_byte_order_mark_and_cr_or_crlf_line_ends_are_read(tmp_path):
    want = Layout.from_text(TINY).to_map()
    for name, data in [
        ("bom.txt", "\ufeff" + TINY),
        ("cr.txt", TINY.replace("\n", "\r")),
        ("crlf.txt", TINY.replace("\n", "\r\n")),
        ("bom-cr.txt", "\ufeff" + TINY.replace("\n", "\r")),
    ]:
        f = tmp_path / name
        f.write_bytes(data.encode())
        assert Layout.from_file(f).to_map() == want, name
    fam = "tables = 3\nplaces = 4\ndestinations = 2\n"
    f = tmp_path / "bom.toml"
    f.write_bytes(("\ufeff" + fam).encode())
    assert (Layout.from_file(f).width, Layout.from_file(f).height) == (8, 6)
    assert Layout.from_text("\ufeff" + TINY).to_map() == want


def test_the_toml_extension_is_read_in_any_case(tmp_path, monkeypatch):
    f = tmp_path / "fam.TOML"
    f.write_text('name = "fam"\ntables = 3\nplaces = 4\ndestinations = 2\n')
    lay = Layout.from_file(f)
    assert (lay.name, lay.width, lay.height, lay.cargo) == ("fam", 8, 6, 12)
    # A bare file name with an upper-case extension is a file, not a shipped layout's name.
    monkeypatch.chdir(tmp_path)
    assert shelfrelay.simulate("fam.TOML", "individual", 1, seed=1).finished


def test_a_sweep_reads_layout_files_through_the_cap_and_in_any_case(tmp_path):
    # The sweep's layout spec ships the file's text to workers: the core reads (and caps) the file
    # before Python reads its text, and `.TOML` is TOML there too.
    from shelfrelay.experiments.grid import make_grid

    with pytest.raises(LayoutError, match=rf"^layouts: /dev/zero: invalid layout: the file is {CAP_RE}"):
        make_grid(["/dev/zero"], ["individual"], [1], [1])
    f = tmp_path / "fam.TOML"
    f.write_text('name = "fam"\ntables = 3\nplaces = 4\ndestinations = 2\n')
    grid = make_grid([str(f)], ["individual"], [1], [1])
    assert grid.layouts[0].fmt == "toml"


def test_one_way_maps_and_the_one_way_family_from_python_and_the_command_line(tmp_path, capsys):
    ring = "+>+D\n^SvD\n^SvD\nP<P.\n"
    assert Layout.from_text(ring).to_map() == ring
    # A one-way network that cuts a shelf off is refused, naming the cell; so is a bad `flow`.
    cut = "+>+>+D\n^S^Sv.\n^SvSv.\nP<+<+.\n"
    with pytest.raises(LayoutError, match=r"^invalid layout at cell \(x=2, y=1\): one-way flow: the track serving"):
        Layout.from_text(cut)
    family = tmp_path / "oneway.toml"
    family.write_text('tables = 2\nplaces = 3\ndestinations = 1\nflow = "one-way"\n')
    assert Layout.from_file(family).to_map().splitlines()[0] == "+>+>+."
    family.write_text('tables = 2\nplaces = 3\ndestinations = 1\nflow = "both"\n')
    assert main(["run", "--layout", str(family)]) == 2
    err = capsys.readouterr().err
    assert err == (
        f'shelfrelay: error: {family}: invalid parameter flow: "both" is not a flow; '
        'allowed: "two-way" (the default) or "one-way"\n'
    )
    # One-way runs travel through pickling (sweeps) unchanged.
    import pickle

    assert pickle.loads(pickle.dumps(Layout.from_text(ring))).to_map() == ring

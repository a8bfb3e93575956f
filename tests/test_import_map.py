"""MovingAI / League of Robot Runners ``.map`` files: recognised wherever a layout is accepted,
converted by the documented defaults (docs/layouts.md, "MovingAI maps"), and both strategies
deliver every cargo on them. The maps are in tests/data (see tests/data/README.md for sources and
licences)."""

from __future__ import annotations

import http.client
import json
from pathlib import Path
from typing import Any

import pytest
import shelfrelay
from conftest import api_headers
from shelfrelay import Layout, LayoutError, ParameterError
from shelfrelay.cli import main
from shelfrelay.importmap import import_map

DATA = Path(__file__).parent / "data"
MOVINGAI = DATA / "warehouse-10-20-10-2-1.map"
LORR = DATA / "lorr-warehouse-crop.map"


def test_movingai_warehouse_loads_with_the_default_conversion() -> None:
    lay = Layout.from_file(MOVINGAI)
    # 161 x 63 transposed (its aisles run left-right), plus a one-cell border.
    assert (lay.width, lay.height) == (65, 163)
    # Each 10 x 2 shelf block keeps the row facing the alley on its right: 200 blocks x 10.
    assert lay.cargo == 2000
    assert len(lay.destinations) == 159 and len(lay.parking) == 61
    assert "MovingAI map converted (transposed)" in lay.description
    rows = lay.to_map().splitlines()
    # The open area above the shelves is straight rails crossed by the alleys, not turntables.
    assert rows[5].startswith("..+--+--+--+") and "|.S|" in rows[40]


def test_lorr_map_uses_emitters_as_destinations_and_service_points_for_shelves() -> None:
    m = import_map(LORR)
    assert m.transposed and m.destinations == 20 and m.shelves == 600
    # Only blocked cells with a service point on their right are shelves: the 172 others (the
    # map's edge blocks beside the emitters) stay walls.
    assert m.blocked == 772


@pytest.mark.parametrize("strategy", ["individual", "cooperative"])
def test_both_strategies_deliver_every_cargo_on_the_movingai_warehouse(strategy: str) -> None:
    r = shelfrelay.simulate(layout=MOVINGAI, strategy=strategy, robots=20, seed=1)
    assert r.finished and r.delivered == r.cargo == 2000, r.reason


@pytest.mark.parametrize(("strategy", "seed"), [("individual", 1), ("individual", 2), ("individual", 3),
                                             ("cooperative", 1)])
def test_every_robot_returns_to_its_own_place_on_the_movingai_warehouse(strategy: str, seed: int) -> None:
    # return_to = own: 20 individual robots on seed 1 jammed here after the last delivery (robots
    # on each other's places in the parking corridor) until places deeper in the corridor
    # were filled first (docs/model.md, "Which parking place").
    w = shelfrelay.World(MOVINGAI, strategy, robots=20, seed=seed, return_to="own")
    r = w.run()
    assert r.finished and r.delivered == 2000, r.reason
    places = Layout.from_file(MOVINGAI).parking
    at = {rob["id"]: (rob["x"], rob["y"]) for rob in w.snapshot()["robots"]}
    assert at == {i: tuple(places[i]) for i in range(20)}


@pytest.mark.parametrize("strategy", ["individual", "cooperative"])
def test_both_strategies_deliver_every_cargo_on_the_lorr_warehouse(strategy: str) -> None:
    r = shelfrelay.simulate(layout=LORR, strategy=strategy, robots=10, seed=1)
    assert r.finished and r.delivered == r.cargo == 600, r.reason


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("strategy", ["individual", "cooperative"])
def test_twenty_robots_on_the_lorr_crop(strategy: str, seed: int) -> None:
    # They jammed in the rooms at the crop's left edge (two corridors to a column serving two
    # destinations) until pocket control (seed 1), and two robots swapping ends of a room's
    # column (individual seed 2, cooperative seed 3) until making room off the other's way and
    # stepping aside (docs/model.md, "Crowds that never gridlock").
    r = shelfrelay.simulate(layout=LORR, strategy=strategy, robots=20, seed=seed)
    assert r.finished and r.delivered == r.cargo == 600, r.reason


def test_import_map_command_writes_a_map_that_loads(tmp_path: Path, capsys: Any) -> None:
    out = tmp_path / "w.txt"
    args = ["import-map", str(MOVINGAI), "--out", str(out), "--destinations", "right:12", "--parking", "bottom:20"]
    assert main(args) == 0
    said = capsys.readouterr().out
    assert said.startswith(f"wrote {out}: 2000 shelves of 4444 blocked cells, 12 destinations, 20 parking places")
    lay = Layout.from_file(out)
    assert (lay.cargo, len(lay.destinations), len(lay.parking)) == (2000, 12, 20)
    assert main(args) == 2 and "exists; pass --force" in capsys.readouterr().err
    assert main([*args, "--force"]) == 0


def test_bad_maps_and_options_get_clear_messages(tmp_path: Path, capsys: Any) -> None:
    bad = tmp_path / "bad.map"
    bad.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n")
    with pytest.raises(LayoutError, match=r"bad.map:6:2: unknown MovingAI map character 'x'; allowed:"):
        Layout.from_file(bad)
    bad.write_text("type octile\nheight 3\nwidth 3\nmap\n...\n...\n")
    with pytest.raises(LayoutError, match="the map has 2 rows, the header says height 3"):
        Layout.from_file(bad)
    bad.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n...\n")
    with pytest.raises(LayoutError, match="no shelf is left: no blocked cell has a free cell on its right"):
        Layout.from_file(bad)
    with pytest.raises(LayoutError, match="no emitter cells 'E'"):
        import_map(MOVINGAI, destinations="emitters")
    with pytest.raises(ParameterError, match="allowed: bottom, top, left, right"):
        import_map(MOVINGAI, parking="middle")
    assert main(["import-map", "layouts/paper-1.toml"]) == 2
    assert "not a MovingAI map" in capsys.readouterr().err


def test_the_viewer_accepts_an_uploaded_movingai_map(serve: Any) -> None:
    srv = serve()
    body = {"map": LORR.read_text(), "fmt": "map", "name": "lorr", "strategy": "individual", "robots": 2,
            "seed": 1, "params": {"max_steps": 200}}
    conn = http.client.HTTPConnection("127.0.0.1", srv.server_address[1], timeout=60)
    conn.request("POST", "/api/simulate", body=json.dumps(body).encode(), headers=api_headers(srv, **{"Content-Type": "application/json"}))
    resp = conn.getresponse()
    data = resp.read()
    conn.close()
    assert resp.status == 200, data[:300]
    trace = json.loads(data)
    assert trace["layout"]["name"] == "lorr"

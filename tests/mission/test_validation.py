from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from swarmctl.errors import MissionError, UserError
from swarmctl.mission import Mission, load_mission, mission_from_text
from swarmctl.world import save_movingai

BASE = """\
name: test
world:
  map: room.map
  cell_size_m: 2.0
  victims: [[1, 8], [3, 3]]
  hazards: []
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [1, 2], sysid: 2}
sensor: {range_cells: 1, sectors: 72}
flight: {altitude_m: 1.5, speed_mps: 2.0, arrival_tolerance_m: 0.3, setpoint_rate_hz: 20}
battery: {capacity_s: 1800, low_fraction: 0.25, critical_fraction: 0.10}
planner: {algorithm: gwo-iql, seed: 0, params: {}}
limits: {max_steps: 5000}
"""


@pytest.fixture
def base_dir(tmp_path: Path) -> Path:
    """A 6x10 room: walls around, a wall stub at (3, 5), a closed pocket at (4, 8)."""
    b = np.zeros((6, 10), dtype=bool)
    b[0, :] = b[-1, :] = b[:, 0] = b[:, -1] = True
    b[3, 5] = True
    b[3:5, 7] = True
    b[3, 8] = True  # (4, 8) is enclosed by (3, 8), (4, 7), (5, 8) and (4, 9)
    save_movingai(tmp_path / "room.map", b)
    return tmp_path


def load(text: str, base_dir: Path) -> Mission:
    return mission_from_text(text, "m.yaml", base_dir)


def error(text: str, base_dir: Path) -> MissionError:
    with pytest.raises(MissionError) as info:
        load(text, base_dir)
    assert isinstance(info.value, UserError)
    assert "\n" not in str(info.value)
    return info.value


def line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def test_base_mission_loads_with_its_values(base_dir):
    m = load(BASE, base_dir)
    assert m.name == "test" and m.world.shape == (6, 10)
    assert m.starts == {"uav1": (1, 1), "uav2": (1, 2)}
    assert m.fleet[1].sysid == 2 and m.fleet[0].sysid is None and m.fleet[0].connect is None
    assert m.sensor.range_cells == 1 and m.sensor.cell_size_m == 2.0
    assert m.step_duration_s == 1.0 and m.battery_steps == 1800
    assert m.gps_denied and m.origin is None and m.signing is None and m.network is None


def test_defaults_fill_everything_optional(base_dir):
    text = "world: {map: room.map, victims: [[1, 8]]}\nfleet: [{id: a, start: [1, 1]}]\n"
    m = load(text, base_dir)
    assert m.name == "m" and m.cell_size_m == 2.0 and m.description == ""
    assert m.flight.speed_mps == 2.0 and m.battery.capacity_s == 1800.0
    assert m.planner.algorithm == "gwo" and m.planner.seed == 0
    assert m.limits.max_steps == 5000 and m.limits.max_time_s is None


def test_step_duration_follows_cell_size_and_speed(base_dir):
    text = BASE.replace("cell_size_m: 2.0", "cell_size_m: 3.0").replace(
        "speed_mps: 2.0", "speed_mps: 1.5"
    )
    m = load(text, base_dir)
    assert m.step_duration_s == 2.0 and m.battery_steps == 900


def test_with_planner_swaps_only_the_planner(base_dir):
    m = load(BASE, base_dir)
    other = m.with_planner("random", seed=4, params={"epsilon": 0.1})
    assert (other.planner.algorithm, other.planner.seed) == ("random", 4)
    assert other.planner.params == {"epsilon": 0.1}
    assert other.world is m.world and m.planner.algorithm == "gwo-iql"
    assert m.with_planner(seed=9).planner.algorithm == "gwo-iql"


def test_generated_world_and_optional_sections(base_dir):
    (base_dir / "keys").mkdir()
    (base_dir / "keys" / "fleet.key").write_bytes(bytes(32))
    (base_dir / "q.npz").write_bytes(b"")
    text = """\
world:
  generate: {kind: tunnel, seed: 4, length_cells: 40, cross_every_cells: 12}
  victims: [[2, 20]]
  origin: {lat_deg: 46.6, lon_deg: 8.6, alt_m: 1100}
  gps_denied: false
fleet:
  - {id: uav1, start: [1, 1], connect: "udpin:0.0.0.0:14540", sysid: 1}
network: "udpin:0.0.0.0:14550"
planner: {qtable_in: q.npz, qtable_out: out/q.npz}
limits: {max_steps: 10, max_time_s: 60}
signing: {key_file: keys/fleet.key}
"""
    m = load(text, base_dir)
    assert m.world.shape == (12, 40)
    assert m.origin.lat_deg == 46.6 and not m.gps_denied
    assert m.fleet[0].connect == "udpin:0.0.0.0:14540" and m.network == "udpin:0.0.0.0:14550"
    assert m.planner.qtable_in == base_dir / "q.npz"
    assert m.planner.qtable_out == base_dir / "out" / "q.npz"
    assert m.signing.key_file == base_dir / "keys" / "fleet.key" and m.signing.require
    assert m.limits.max_time_s == 60.0


def test_load_mission_resolves_the_map_next_to_the_file(base_dir):
    (base_dir / "sub").mkdir()
    path = base_dir / "sub" / "m.yaml"
    path.write_text(BASE.replace("map: room.map", "map: ../room.map"))
    m = load_mission(path)
    assert m.path == path and m.world.shape == (6, 10)


@pytest.mark.parametrize(
    ("old", "new", "needle", "words"),
    [
        ("limits:", "limit:", "limit:", "limit: unknown key 'limit' (did you mean 'limits'?)"),
        (
            "{id: uav1, start",
            "{id: uav1, strat",
            "uav1",
            "fleet[0].strat: unknown key 'strat' (did you mean 'start'?)",
        ),
        ("sectors: 72", "sectors: many", "sectors", "sensor.sectors: expected an integer, got str"),
        (
            "range_cells: 1,",
            "range_cells: far,",
            "range_cells",
            "sensor.range_cells: expected a number",
        ),
        ("cell_size_m: 2.0", "cell_size_m: 0", "cell_size_m", "world.cell_size_m: must be > 0"),
        ("speed_mps: 2.0", "speed_mps: -1", "speed_mps", "flight.speed_mps: must be > 0"),
        ("max_steps: 5000", "max_steps: 0", "max_steps", "limits.max_steps: must be >= 1"),
        (
            "start: [1, 2]",
            "start: [9, 2]",
            "uav2",
            "fleet[1].start: cell [9, 2] is outside the 6x10 map",
        ),
        ("start: [1, 2]", "start: [1, 2, 3]", "uav2", "fleet[1].start: expected a cell"),
        ("start: [1, 2]", "start: [3, 5]", "uav2", "fleet[1].start: cell [3, 5] is on a wall"),
        (
            "[[1, 8], [3, 3]]",
            "[[1, 8], [0, 3]]",
            "victims",
            "world.victims[1]: cell [0, 3] is on a wall",
        ),
        (
            "[[1, 8], [3, 3]]",
            "[[1, 8], [4, 8]]",
            "victims",
            "world.victims[1]: victim [4, 8] is unreachable from every start",
        ),
        ("[[1, 8], [3, 3]]", "[[1, 8], [1, 8]]", "victims", "world.victims[1]: duplicate victim"),
        (
            "start: [1, 2]",
            "start: [1, 1]",
            "uav2",
            "fleet[1].start: start [1, 1] already taken by fleet[0]",
        ),
        ("{id: uav2", "{id: uav1", "start: [1, 2]", "fleet[1].id: duplicate id 'uav1'"),
        ("sysid: 2", "sysid: 0", "sysid", "fleet[1].sysid: must be in 1..254, got 0"),
        ("sysid: 2", "sysid: 256", "sysid", "fleet[1].sysid: must be in 1..254, got 256"),
        ("sysid: 2", "sysid: two", "sysid", "fleet[1].sysid: expected an integer"),
        (
            "critical_fraction: 0.10",
            "critical_fraction: 0.3",
            "critical_fraction",
            "battery.critical_fraction: must be below low_fraction",
        ),
        (
            "arrival_tolerance_m: 0.3",
            "arrival_tolerance_m: 1.5",
            "arrival_tolerance_m",
            "flight.arrival_tolerance_m: must be below half a cell",
        ),
        ("seed: 0,", "seed: -1,", "seed", "planner.seed: must be >= 0"),
        ("params: {}", "params: [1]", "params", "planner.params: expected a mapping"),
        ("name: test", "name: test\nnetwork: 5", "network", "network: expected a non-empty string"),
        (
            "name: test",
            "name: test\nnetwork: 'udpin:0.0.0.0'",
            "network",
            "network: bad MAVLink endpoint",
        ),
        (
            "{id: uav1, start: [1, 1]}",
            "{id: uav1, start: [1, 1], connect: 'pigeon:14540'}",
            "uav1",
            "fleet[0].connect: bad MAVLink endpoint",
        ),
        (
            "hazards: []",
            "hazards: [{kind: flood, cell: [1, 1]}]",
            "hazards",
            "world.hazards[0].kind: unknown hazard kind 'flood'",
        ),
        (
            "hazards: []",
            "hazards: [{kind: fir, cell: [1, 1]}]",
            "hazards",
            "(did you mean 'fire'?)",
        ),
        (
            "hazards: []",
            "hazards:\n    - {kind: fire, cell: [1, 1], start_s: 0}",
            "kind: fire",
            "world.hazards[0]: missing required key 'spread_cells_per_min'",
        ),
        (
            "hazards: []",
            "hazards:\n    - {kind: smoke, cell: [1, 1], start_s: 0, "
            "spread_cells_per_min: 1, max_radius_cells: 2, range_scale: 1.5}",
            "kind: smoke",
            "world.hazards[0].range_scale: must be in (0, 1]",
        ),
        (
            "hazards: []",
            "hazards:\n    - {kind: fire, cell: [3, 5], start_s: 0, "
            "spread_cells_per_min: 1, max_radius_cells: 2}",
            "kind: fire",
            "world.hazards[0].cell: cell [3, 5] is on a wall",
        ),
        (
            "hazards: []",
            "hazards:\n    - {kind: collapse, cells: [[1, 4], [7, 4]], at_s: 5}",
            "kind: collapse",
            "world.hazards[0].cells[1]: cell [7, 4] is outside",
        ),
        (
            "hazards: []",
            "hazards:\n    - {kind: collapse, cells: [[1, 4]], at_s: -5}",
            "kind: collapse",
            "world.hazards[0].at_s: must be >= 0",
        ),
        (
            "hazards: []",
            "gps_denied: yes please",
            "gps_denied",
            "world.gps_denied: expected true or false",
        ),
        (
            "hazards: []",
            "origin: {lat_deg: 95, lon_deg: 8, alt_m: 0}",
            "origin",
            "world.origin.lat_deg: must be in -90..90",
        ),
        (
            "limits: {max_steps: 5000}",
            "signing: {key_file: nope.key}",
            "signing",
            "signing.key_file: file not found",
        ),
        ("params: {}", "qtable_in: missing.npz", "qtable_in", "planner.qtable_in: file not found"),
    ],
)
def test_validation_errors_name_line_key_path_and_problem(base_dir, old, new, needle, words):
    assert old in BASE
    text = BASE.replace(old, new, 1)
    exc = error(text, base_dir)
    assert words in str(exc)
    assert exc.where == f"m.yaml:{line_of(text, needle)}"
    assert str(exc).startswith(exc.where + ": ")


def test_missing_required_sections(base_dir):
    exc = error("name: x\nworld: {map: room.map, victims: []}\n", base_dir)
    assert "missing required key 'fleet'" in str(exc) and exc.where == "m.yaml:1"
    exc = error("world: {map: room.map}\nfleet: [{id: a, start: [1, 1]}]\n", base_dir)
    assert "world: missing required key 'victims'" in str(exc)
    exc = error("world: {map: room.map, victims: []}\nfleet: []\n", base_dir)
    assert "fleet: the fleet needs at least one UAV" in str(exc) and exc.where == "m.yaml:2"


def test_map_and_generate_are_exclusive(base_dir):
    text = BASE.replace("map: room.map", "map: room.map\n  generate: {kind: maze, seed: 1}")
    assert "exactly one of 'map'" in str(error(text, base_dir))


def test_a_map_that_fails_to_load_names_both_files(base_dir):
    (base_dir / "bad.map").write_text("type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n")
    exc = error(BASE.replace("map: room.map", "map: bad.map"), base_dir)
    assert exc.where == "m.yaml:3"
    assert "world.map: cannot load map:" in str(exc) and "bad.map:6:" in str(exc)
    assert "unknown map character 'x'" in str(exc)
    exc = error(BASE.replace("map: room.map", "map: gone.map"), base_dir)
    assert "map file not found" in str(exc) and exc.where == "m.yaml:3"


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        ("{kind: maze}", "world.generate: missing required key 'seed'"),
        (
            "{kind: maz, seed: 1}",
            "world.generate.kind: unknown map kind 'maz' (did you mean 'maze'?)",
        ),
        (
            "{kind: maze, seed: 1, colums: 40}",
            "world.generate.colums: unknown key 'colums' (did you mean 'cols'?)",
        ),
        ("{kind: maze, seed: 1, loop_fraction: 3}", "world.generate: loop_fraction must be in"),
        ("{kind: maze, seed: 1.5}", "world.generate.seed: expected an integer"),
    ],
)
def test_generate_errors(base_dir, spec, words):
    text = BASE.replace("map: room.map", f"generate: {spec}")
    exc = error(text, base_dir)
    assert words in str(exc) and exc.where == "m.yaml:3"


def test_yaml_syntax_error_is_one_line_with_its_line_number(base_dir):
    text = BASE.replace("sectors: 72}", "sectors: 72")
    exc = error(text, base_dir)
    assert "YAML syntax error" in str(exc)
    assert exc.where == f"m.yaml:{line_of(text, 'flight:')}"
    exc = error("world:\n  map: [a\n", base_dir)
    assert "YAML syntax error" in str(exc) and exc.where == "m.yaml:3"


def test_duplicate_keys_are_rejected_at_the_second_one(base_dir):
    text = BASE.replace("  hazards: []", "  hazards: []\n  victims: [[1, 8]]")
    exc = error(text, base_dir)
    assert "world.victims: duplicate key" in str(exc) and exc.where == "m.yaml:7"
    exc = error(
        BASE.replace("start: [1, 2], sysid", "start: [1, 2], start: [1, 3], sysid"), base_dir
    )
    assert "fleet[1].start: duplicate key" in str(exc)


def test_top_level_must_be_a_mapping(base_dir):
    exc = error("- just\n- a list\n", base_dir)
    assert "<top level>: expected a mapping, got list" in str(exc)
    empty = str(error("", base_dir))  # an empty file is a mapping with every key missing
    assert "missing required key 'world'" in empty and "expected a mapping" not in empty


def test_missing_mission_file(tmp_path):
    with pytest.raises(MissionError, match="mission file not found"):
        load_mission(tmp_path / "nope.yaml")


def test_anchors_and_aliases_within_the_limits_are_allowed(base_dir):
    text = BASE.replace(
        "hazards: []",
        "hazards:\n    - &fire {kind: fire, cell: [1, 4], start_s: 0, spread_cells_per_min: 1,"
        " max_radius_cells: 2}\n    - *fire",
    )
    m = load(text, base_dir)
    hazards = m.world.hazards.hazards
    assert len(hazards) == 2 and hazards[0] == hazards[1]


def test_the_yaml_node_limit_counts_aliases_at_their_full_size(base_dir):
    from swarmctl.mission import MAX_YAML_NODES

    wide = "[" + ", ".join(["0"] * 999) + "]"  # 1,000 nodes
    aliases = MAX_YAML_NODES // 1000  # with the anchor itself, just past the limit
    text = f"description: &w {wide}\nname: [{', '.join(['*w'] * aliases)}]\nworld: 1\n"
    exc = error(text, base_dir)
    assert str(exc) == "m.yaml:2: YAML error: aliases expand past 200000 YAML nodes (the limit)"
    fewer = f"description: &w {wide}\nname: [{', '.join(['*w'] * (aliases - 5))}]\nworld: 1\n"
    assert "missing required key" in str(error(fewer, base_dir))  # within: validation runs

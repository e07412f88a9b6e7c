"""A corpus of malformed missions and maps, each driven through the real CLI (``swarmctl fly``,
some also ``swarmctl bench``): one exact line on stderr, exit code 2, no traceback, nothing on
stdout, at once and in bounded memory (bombs and oversized maps must be refused before they
cost anything). The files are written by the tests; the large ones only where size is the point.
"""

from __future__ import annotations

import importlib
import os
import re
import signal
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from swarmctl import cli
from swarmctl.world import save_movingai

#: a bad input must be answered within this many wall seconds (they take milliseconds)
ANSWER_S = 5.0
#: and must not allocate more than this while being refused (tracemalloc peak)
PEAK_BYTES = 32 << 20

BASE = """\
name: corpus
world:
  map: room.map
  victims: [[1, 8], [3, 3]]
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [1, 2], sysid: 2}
sensor: {range_cells: 1, sectors: 72}
flight: {speed_mps: 2.0}
battery: {low_fraction: 0.25, critical_fraction: 0.10}
limits: {max_steps: 50}
"""

#: a mission around a map under test: the map is named on line 2
ON_MAP = "world:\n  map: bad.map\n  victims: []\nfleet: [{id: a, start: [1, 1]}]\n"
HEADER = "type octile\nheight 3\nwidth 4\nmap\n"


def base(old: str, new: str) -> str:
    assert old in BASE, old
    return BASE.replace(old, new, 1)


def billion_laughs() -> str:
    text = 'a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]\n'
    for prev, name in zip("abcdefgh", "bcdefghi", strict=True):
        text += f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]\n"
    return text


def write_big_row_map(path: Path) -> None:
    """A map whose first row is 50 MB long (written a MB at a time)."""
    with path.open("wb") as fh:
        fh.write(HEADER.encode())
        for _ in range(50):
            fh.write(b"." * (1 << 20))
        fh.write(b"\n....\n....\n")


Content = str | bytes | Callable[[Path], None]


@dataclass(frozen=True)
class Case:
    """Files to write (besides ``room.map``), and the expected stderr line: ``{d}`` is the test's
    folder and ``{m}`` the mission file ``{d}/m.yaml``."""

    id: str
    files: dict[str, Content]
    line: str
    exact: bool = True  # False: ``line`` is the start of the line (the rest is PyYAML's wording)


def mission(text: Content, line: str, exact: bool = True, **more: Content) -> dict:
    return {"files": {"m.yaml": text, **more}, "line": line, "exact": exact}


def on_map(content: Content, line: str) -> dict:
    return mission(
        ON_MAP, "{m}:2: world.map: cannot load map: {d}/bad.map:" + line, **{"bad.map": content}
    )


CASES = [
    # --- YAML itself ---
    Case(
        "unknown-key",
        **mission(
            base("limits:", "limit:"), "{m}:11: limit: unknown key 'limit' (did you mean 'limits'?)"
        ),
    ),
    Case(
        "unclosed-flow",
        **mission(
            base("sectors: 72}", "sectors: 72"),
            "{m}:9: YAML syntax error: ",
            exact=False,
        ),
    ),
    Case(
        "tab-indent",
        **mission(
            base("  map: room.map", "\tmap: room.map"),
            "{m}:3: YAML syntax error: ",
            exact=False,
        ),
    ),
    Case(
        "duplicate-key",
        **mission(
            base("limits: {max_steps: 50}", "limits: {max_steps: 50}\nlimits: {max_steps: 9}"),
            "{m}:12: limits: duplicate key",
        ),
    ),
    Case(
        "billion-laughs",
        **mission(
            billion_laughs(), "{m}:6: YAML error: aliases expand past 200000 YAML nodes (the limit)"
        ),
    ),
    Case(
        "alias-in-own-anchor",
        **mission("world: &w {map: *w}\n", "{m}:1: YAML error: alias *w inside its own anchor"),
    ),
    Case(
        "nesting-100-deep",
        **mission(
            "world: " + "[" * 100 + "]" * 100 + "\n",
            "{m}:1: YAML error: collections nested deeper than 20 levels",
        ),
    ),
    Case(
        "5000-digit-integer",
        **mission(
            base("max_steps: 50", "max_steps: " + "9" * 5000),
            "{m}:11: YAML error: bad value '99999999999999999999999999...: Exceeds the limit "
            "(4300 digits) for integer string conversion: value has 5000 digits",
        ),
    ),
    Case(
        "impossible-date",
        **mission(
            base("name: corpus", "name: 2024-13-45"),
            "{m}:1: YAML error: bad value '2024-13-45': month must be in 1..12",
        ),
    ),
    Case(
        "nul-character",
        **mission(
            base("name: corpus", "name: cor\x00pus"),
            "{m}:1: YAML error: control character U+0000 is not allowed",
        ),
    ),
    Case(
        "not-utf8",
        **mission(
            base("flight: {speed_mps: 2.0}", "flight: {speed_mps: 2.0} # caf\xe9").encode(
                "latin-1"
            ),
            "{m}:9: not UTF-8 text (byte 0xe9)",
        ),
    ),
    Case(
        "two-documents",
        **mission(
            BASE + "---\nname: again\n",
            "{m}:12: YAML error: but found another document",
        ),
    ),
    Case(
        "undefined-alias",
        **mission(
            base("victims: [[1, 8], [3, 3]]", "victims: *cells"),
            "{m}:4: YAML error: found undefined alias 'cells'",
        ),
    ),
    Case(
        "python-tag",
        **mission(
            base("name: corpus", "name: !!python/object/apply:os.system [echo]"),
            "{m}:1: YAML error: could not determine a constructor for the tag "
            "'tag:yaml.org,2002:python/object/apply:os.system'",
        ),
    ),
    Case(
        "top-level-list",
        **mission("- a\n- b\n", "{m}:1: <top level>: expected a mapping, got list"),
    ),
    Case(
        "over-1-mib",
        **mission(
            BASE + "# " + "x" * (1 << 20) + "\n", "{m}: mission file larger than 1048576 bytes"
        ),
    ),
    Case(
        "long-value-is-shortened",
        **mission(
            base("sectors: 72", "sectors: [" + ", ".join(map(str, range(10_000))) + "]"),
            "{m}:8: sensor.sectors: expected an integer, got list [0, 1, 2, 3, 4, 5, 6, 7, 8, "
            "9, 10, 11, 12, 13, 14, 15, 16...",
        ),
    ),
    # --- values ---
    Case(
        "empty-fleet",
        **mission(
            "world: {map: room.map, victims: []}\nfleet: []\n",
            "{m}:2: fleet: the fleet needs at least one UAV",
        ),
    ),
    Case(
        "start-on-wall",
        **mission(
            base("start: [1, 2]", "start: [3, 5]"),
            "{m}:7: fleet[1].start: cell [3, 5] is on a wall",
        ),
    ),
    Case(
        "start-outside",
        **mission(
            base("start: [1, 2]", "start: [60, 2]"),
            "{m}:7: fleet[1].start: cell [60, 2] is outside the 6x10 map",
        ),
    ),
    Case(
        "victim-unreachable",
        **mission(
            base("[[1, 8], [3, 3]]", "[[1, 8], [4, 8]]"),
            "{m}:4: world.victims[1]: victim [4, 8] is unreachable from every start",
        ),
    ),
    Case(
        "sysid-256",
        **mission(
            base("sysid: 2", "sysid: 256"), "{m}:7: fleet[1].sysid: must be in 1..254, got 256"
        ),
    ),
    Case(
        "sysid-255-is-the-controllers",
        **mission(
            base("sysid: 2", "sysid: 255"), "{m}:7: fleet[1].sysid: must be in 1..254, got 255"
        ),
    ),
    Case(
        "fleet-of-300",
        **mission(
            "world: {map: room.map, victims: []}\nfleet: ["
            + ", ".join(f"{{id: u{i}, start: [1, 1]}}" for i in range(300))
            + "]\n",
            "{m}:2: fleet: 300 UAVs: at most 254, one MAVLink system id each (255 is the "
            "controller's)",
        ),
    ),
    Case(
        "nan-speed",
        **mission(
            base("speed_mps: 2.0", "speed_mps: .nan"),
            "{m}:9: flight.speed_mps: must be finite, got nan",
        ),
    ),
    Case(
        "infinite-steps",
        **mission(
            base("max_steps: 50", "max_steps: .inf"),
            "{m}:11: limits.max_steps: expected an integer, got float inf",
        ),
    ),
    Case(
        "critical-above-low",
        **mission(
            base("critical_fraction: 0.10", "critical_fraction: 0.5"),
            "{m}:10: battery.critical_fraction: must be below low_fraction (0.25), got 0.5",
        ),
    ),
    Case(
        "endless-fire-radius",
        **mission(
            base(
                "  victims:",
                "  hazards: [{kind: fire, cell: [1, 4], start_s: 0, "
                "spread_cells_per_min: 1, max_radius_cells: 1000000000}]\n  victims:",
            ),
            "{m}:4: world.hazards[0].max_radius_cells: must be in 0..10, got 1000000000",
        ),
    ),
    Case(
        "sensor-beyond-uint16",
        **mission(
            base("range_cells: 1", "range_cells: 1.0e+9"),
            "{m}:8: sensor.range_cells: 1000000000.0 cells of 2.0 m is beyond the 655.35 m an "
            "OBSTACLE_DISTANCE can report",
        ),
    ),
    Case(
        "hazard-kind",
        **mission(
            base("  victims:", "  hazards: [{kind: flood}]\n  victims:"),
            "{m}:4: world.hazards[0].kind: unknown hazard kind 'flood' "
            "(valid: fire, smoke, collapse)",
        ),
    ),
    Case(
        "map-and-generate",
        **mission(
            base("map: room.map", "map: room.map\n  generate: {kind: maze, seed: 1}"),
            "{m}:3: world: give exactly one of 'map' (a .map file) or 'generate'",
        ),
    ),
    Case(
        "bad-endpoint",
        **mission(
            base("{id: uav1, start: [1, 1]}", "{id: uav1, start: [1, 1], connect: 'pigeon:1'}"),
            "{m}:6: fleet[0].connect: bad MAVLink endpoint 'pigeon:1': unknown scheme 'pigeon'; "
            "expected udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT or "
            "serial:DEVICE[:BAUD]",
        ),
    ),
    # --- generated maps: refused before any allocation ---
    Case(
        "maze-100001",
        **mission(
            base("map: room.map", "generate: {kind: maze, seed: 1, rows: 100001, cols: 100001}"),
            "{m}:3: world.generate: map of 100001x100001 cells exceeds the limit of 10000 "
            "cells a side",
        ),
    ),
    Case(
        "roadmap-4-million-cells",
        **mission(
            base("map: room.map", "generate: {kind: roadmap, seed: 1, rows: 2000, cols: 2000}"),
            "{m}:3: world.generate: map of 2000x2000 = 4000000 cells exceeds the limit of 1000000 "
            "cells",
        ),
    ),
    Case(
        "tunnel-million-long",
        **mission(
            base("map: room.map", "generate: {kind: tunnel, seed: 1, length_cells: 1000000}"),
            "{m}:3: world.generate: map of 12x1000000 cells exceeds the limit of 10000 "
            "cells a side",
        ),
    ),
    Case(
        "tunnel-billion-vehicles",
        **mission(
            base("map: room.map", "generate: {kind: tunnel, seed: 1, vehicles: 1000000000}"),
            "{m}:3: world.generate: vehicles and vehicle_length_cells must be <= length_cells",
        ),
    ),
    # --- mission and map files ---
    Case("mission-missing", files={}, line="{m}: mission file not found"),
    Case("mission-is-a-folder", files={"m.yaml/x": ""}, line="{m}: not a regular file"),
    Case(
        "map-missing",
        **mission(ON_MAP, "{m}:2: world.map: cannot load map: {d}/bad.map: map file not found"),
    ),
    Case(
        "map-is-a-folder",
        files={"m.yaml": ON_MAP, "bad.map/x": ""},
        line="{m}:2: world.map: cannot load map: {d}/bad.map: not a regular file",
    ),
    Case("map-empty", **on_map("", "1: header incomplete (need type, height, width, map)")),
    Case(
        "map-50-mb-row",
        **on_map(write_big_row_map, "5: row has more than 6 characters, width is 4"),
    ),
    Case(
        "map-header-line-1-mb",
        **on_map("type " + "o" * (1 << 20) + "\n", "1: header line longer than 256 characters"),
    ),
    Case(
        "map-100001",
        **on_map(
            "type octile\nheight 100001\nwidth 100001\nmap\n",
            "2: map of 100001x100001 cells exceeds the limit of 10000 cells a side",
        ),
    ),
    Case(
        "map-width-huge",
        **on_map(
            "type octile\nheight 3\nwidth 10000000\nmap\n",
            "3: map of 3x10000000 cells exceeds the limit of 10000 cells a side",
        ),
    ),
    Case(
        "map-height-200-digits",
        **on_map(
            f"type octile\nheight {'9' * 200}\nwidth 4\nmap\n",
            "2: height 999999999999... exceeds 10000",
        ),
    ),
    Case(
        "map-width-zero",
        **on_map("type octile\nheight 3\nwidth 0\nmap\n", "3: width must be positive, got 0"),
    ),
    Case(
        "map-height-word",
        **on_map(
            "type octile\nheight tall\nwidth 4\nmap\n", "2: height must be an integer, got 'tall'"
        ),
    ),
    Case(
        "map-type-grid",
        **on_map(
            "type grid\nheight 3\nwidth 4\nmap\n",
            "1: unsupported map type 'grid' (expected 'octile')",
        ),
    ),
    Case(
        "map-unknown-char",
        **on_map(HEADER + "....\n..x.\n....\n", "6: unknown map character 'x' at column 3"),
    ),
    Case(
        "map-non-ascii",
        **on_map(
            (HEADER + "....\n.\xe9..\n....\n").encode("latin-1"),
            "6: unknown map character 'é' at column 2",
        ),
    ),
    Case(
        "map-short-row",
        **on_map(HEADER + "....\n...\n....\n", "6: row has 3 characters, width is 4"),
    ),
    Case(
        "map-too-few-rows", **on_map(HEADER + "....\n....\n\n\n", "7: too few rows: 2 of height 3")
    ),
    Case(
        "map-too-many-rows",
        **on_map(HEADER + "....\n....\n....\n\n....\n", "8: too many rows for height 3"),
    ),
]


def test_the_corpus_is_large_and_every_case_distinct():
    assert len(CASES) >= 40
    assert len({c.id for c in CASES}) == len(CASES)
    assert len({c.line for c in CASES}) == len(CASES)
    doc = (Path(__file__).parents[2] / "docs" / "mission-format.md").read_text(encoding="utf-8")
    assert f"drives {len(CASES)} malformed missions and maps" in " ".join(doc.split())


def _write(folder: Path, files: dict[str, Content]) -> None:
    blocked = np.zeros((6, 10), dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    blocked[3, 5] = True
    blocked[3:5, 7] = blocked[3, 8] = True  # (4, 8) is walled in
    save_movingai(folder / "room.map", blocked)
    for name, content in files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if callable(content):
            content(path)
        elif isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")


def _on_alarm(signum: int, frame: object) -> None:
    raise TimeoutError("no answer: the input hangs the command")


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str, float, int]:
    """``swarmctl ARGV`` in-process: (exit code, stdout, stderr, wall seconds, peak bytes).

    The subcommand's modules are imported first, outside the measurement; an alarm turns a hang
    into a failure instead of a stuck test run."""
    cli.build_parser(list(argv))
    capsys.readouterr()
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    signal.alarm(int(6 * ANSWER_S))
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        code = cli.main(list(argv))
    finally:
        seconds = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    out, err = capsys.readouterr()
    return code, out, err, seconds, peak


def assert_one_line(
    result: tuple[int, str, str, float, int], expected: str, exact: bool = True
) -> None:
    code, out, err, seconds, peak = result
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1
    if exact:
        assert lines == [expected]
    else:
        assert lines[0].startswith(expected) and len(lines[0]) > len(expected)
    assert (code, out) == (2, "")
    assert seconds < ANSWER_S
    assert peak < PEAK_BYTES


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_fly_refuses_with_one_line(tmp_path, capsys, case):
    _write(tmp_path, case.files)
    m = tmp_path / "m.yaml"
    logs = tmp_path / "logs"
    result = run_cli(capsys, "fly", str(m), "--logs", str(logs), "--no-live")
    line = case.line.replace("{m}", str(m)).replace("{d}", str(tmp_path))
    assert_one_line(result, f"swarmctl fly: error: {line}", case.exact)
    assert not logs.exists()  # refused before anything flew or was recorded


@pytest.mark.parametrize(
    "case_id", ["billion-laughs", "maze-100001", "map-50-mb-row", "not-utf8", "start-on-wall"]
)
def test_bench_refuses_the_same_inputs_with_the_same_line(tmp_path, capsys, case_id):
    importlib.import_module(
        "swarmctl.bench.output"
    )  # bench.run's own import, kept out of the timing
    case = next(c for c in CASES if c.id == case_id)
    _write(tmp_path, case.files)
    m = tmp_path / "m.yaml"
    result = run_cli(capsys, "bench", str(m), "--runs", "1", "--jobs", "1")
    line = case.line.replace("{m}", str(m)).replace("{d}", str(tmp_path))
    assert_one_line(result, f"swarmctl bench: error: {line}", case.exact)


# --- output folders that cannot be made or written ---


def _blocker(tmp_path: Path) -> Path:
    blocker = tmp_path / "afile"
    blocker.write_text("a file, not a folder\n")
    return blocker


def test_fly_logs_under_a_file_is_one_line_before_anything_flies(tmp_path, capsys):
    _write(tmp_path, {"m.yaml": BASE})
    logs = _blocker(tmp_path) / "logs"
    code, out, err, seconds, _ = run_cli(
        capsys, "fly", str(tmp_path / "m.yaml"), "--logs", str(logs), "--no-live"
    )
    assert "Traceback" not in err and (code, out) == (2, "") and seconds < ANSWER_S
    assert re.fullmatch(
        rf"swarmctl fly: error: --logs {re.escape(str(logs))}: cannot create the records folder "
        r"corpus-\d{8}T\d{6}Z \(Not a directory\)\n",
        err,
    )


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_fly_logs_in_a_read_only_folder_is_one_line(tmp_path, capsys):
    _write(tmp_path, {"m.yaml": BASE})
    logs = tmp_path / "read-only"
    logs.mkdir(mode=0o555)
    code, out, err, _, _ = run_cli(
        capsys, "fly", str(tmp_path / "m.yaml"), "--logs", str(logs), "--no-live"
    )
    assert (code, out) == (2, "") and "Traceback" not in err
    assert re.fullmatch(
        rf"swarmctl fly: error: --logs {re.escape(str(logs))}: cannot create the records folder "
        r"corpus-\d{8}T\d{6}Z \(Permission denied\)\n",
        err,
    )


def test_bench_figures_under_a_file_is_one_line(tmp_path, capsys):
    _write(tmp_path, {"m.yaml": BASE})
    figures = _blocker(tmp_path) / "figures"
    argv = ["bench", str(tmp_path / "m.yaml"), "--runs", "1", "--jobs", "1"]
    argv += ["--algorithms", "random", "--max-steps", "5", "--figures", str(figures)]
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert err.splitlines()[-1] == f"swarmctl bench: error: {figures}: Not a directory"

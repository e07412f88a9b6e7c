"""Sweep files: a YAML grid over missions or worlds, planners and their parameters, fleet sizes
and sensor ranges (format in docs/sweep.md), validated into :class:`SweepSpec`.

Every mistake is one :class:`~swarmctl.errors.UserError` naming the file and the key.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from swarmctl.bench.runs import VICTIM_PLACEMENTS
from swarmctl.errors import UserError
from swarmctl.planning.engine import STOP_WHEN
from swarmctl.planning.registry import ALGORITHMS, make_planner
from swarmctl.world.generate import KINDS

_KEYS = (
    "name",
    "missions",
    "worlds",
    "victims",
    "algorithms",
    "params",
    "fleet_sizes",
    "sensor_ranges",
    "runs",
    "seed",
    "max_steps",
    "stop_when",
    "victim_placement",
)


@dataclass(frozen=True)
class Point:
    """One grid point: a world (mission file path, ``.map`` path or generator spec), a planner
    with parameters, a fleet size (None = the mission's fleet) and a sensor range (None = the
    mission's)."""

    world: str | dict[str, Any]
    world_kind: str  # "mission", "map" or "generate"
    algorithm: str
    params: dict[str, Any]
    agents: int | None
    sensor_range: float | None

    @property
    def key(self) -> str:
        """A stable id of the point (the resume key, with the run index)."""
        return json.dumps(
            [self.world, self.algorithm, self.params, self.agents, self.sensor_range],
            sort_keys=True,
        )

    def label(self) -> dict[str, Any]:
        if isinstance(self.world, str):
            world = Path(self.world).stem
        else:  # kind-seed and the generator's other parameters
            spec = dict(self.world)
            extra = ",".join(f"{k}={spec[k]}" for k in sorted(spec) if k not in ("kind", "seed"))
            world = f"{spec['kind']}-{spec.get('seed', 0)}" + (f" {extra}" if extra else "")
        return {
            "world": world,
            "algorithm": self.algorithm,
            "params": json.dumps(self.params, sort_keys=True) if self.params else "",
            "agents": self.agents,
            "sensor_range": self.sensor_range,
        }


@dataclass(frozen=True)
class SweepSpec:
    name: str
    points: tuple[Point, ...]
    victims: int
    runs: int
    seed: int
    max_steps: int | None
    stop_when: str
    victim_placement: str  # "file" or "random" (missions: each one's victims drawn per run)
    digest: str  # of the normalised spec: a resumed sweep must be the same sweep

    @property
    def total_runs(self) -> int:
        return len(self.points) * self.runs


def _fail(source: str, key: str, problem: str) -> None:
    raise UserError(f"{source}: {key}: {problem}")


def _list(source: str, doc: Mapping[str, Any], key: str, default: list[Any]) -> list[Any]:
    value = doc.get(key, default)
    if not isinstance(value, list) or not value:
        _fail(source, key, f"expected a non-empty list, got {value!r}")
    return value


def _int(source: str, doc: Mapping[str, Any], key: str, default: int | None, lo: int) -> int | None:
    value = doc.get(key, default)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        _fail(source, key, f"expected an integer >= {lo}, got {value!r}")
    return value


def _worlds(source: str, base: Path, doc: Mapping[str, Any]) -> list[tuple[str | dict, str]]:
    if ("missions" in doc) == ("worlds" in doc):
        _fail(source, "missions", "give exactly one of 'missions' (mission files) or 'worlds'")
    if "missions" in doc:
        out: list[tuple[str | dict, str]] = []
        for i, m in enumerate(_list(source, doc, "missions", [])):
            path = base / str(m)
            if not path.is_file():
                _fail(source, f"missions[{i}]", f"no such mission file: {path}")
            out.append((str(path.resolve()), "mission"))
        return out
    out = []
    for i, w in enumerate(_list(source, doc, "worlds", [])):
        if isinstance(w, dict):
            if w.get("kind") not in KINDS:
                _fail(source, f"worlds[{i}].kind", f"expected one of {', '.join(KINDS)}")
            out.append((dict(w), "generate"))
        else:
            path = base / str(w)
            if not path.is_file():
                _fail(source, f"worlds[{i}]", f"no such map file: {path}")
            out.append((str(path.resolve()), "map"))
    return out


def _param_grid(source: str, doc: Mapping[str, Any]) -> list[dict[str, Any]]:
    params = doc.get("params", {}) or {}
    if not isinstance(params, dict):
        _fail(source, "params", f"expected a mapping of parameter: [values], got {params!r}")
    names = sorted(params)
    values = []
    for n in names:
        v = params[n]
        values.append(v if isinstance(v, list) and v else [v])
    return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*values)]


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file."""
    path = Path(path)
    source = str(path)
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UserError(f"{source}: no such sweep file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{source}: cannot read sweep file ({exc})") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{source}:{mark.line + 1}" if mark is not None else source
        raise UserError(f"{where}: YAML syntax error") from None
    if not isinstance(doc, dict):
        raise UserError(f"{source}: expected a mapping at the top level")
    for key in doc:
        if key not in _KEYS:
            _fail(source, str(key), f"unknown key (valid: {', '.join(_KEYS)})")
    worlds = _worlds(source, path.parent, doc)
    algorithms = _list(source, doc, "algorithms", ["gwo-iql"])
    for i, a in enumerate(algorithms):
        if a not in ALGORITHMS:
            _fail(source, f"algorithms[{i}]", f"unknown algorithm {a!r} ({', '.join(ALGORITHMS)})")
    grid = _param_grid(source, doc)
    for a in algorithms:
        for params in grid:
            try:
                make_planner(a, params)
            except UserError as exc:
                _fail(source, "params", f"{a}: {exc}")
    sizes = _list(source, doc, "fleet_sizes", [None])
    for i, n in enumerate(sizes):
        if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
            _fail(source, f"fleet_sizes[{i}]", f"expected an integer >= 1, got {n!r}")
    if any(kind != "mission" for _, kind in worlds) and None in sizes:
        sizes = [4 if n is None else n for n in sizes]
    ranges = _list(source, doc, "sensor_ranges", [None])
    for i, r in enumerate(ranges):
        if r is not None and (isinstance(r, bool) or not isinstance(r, int | float) or r <= 0):
            _fail(source, f"sensor_ranges[{i}]", f"expected a number > 0, got {r!r}")
    stop_when = doc.get("stop_when", "explored")
    if stop_when not in STOP_WHEN:
        _fail(source, "stop_when", f"expected one of {', '.join(STOP_WHEN)}, got {stop_when!r}")
    placement = doc.get("victim_placement", "file")
    if placement not in VICTIM_PLACEMENTS:
        _fail(
            source,
            "victim_placement",
            f"expected one of {', '.join(VICTIM_PLACEMENTS)}, got {placement!r}",
        )
    points = tuple(
        Point(w, kind, a, p, n, None if r is None else float(r))
        for (w, kind), a, p, n, r in itertools.product(worlds, algorithms, grid, sizes, ranges)
    )
    spec = dict(
        name=str(doc.get("name", path.stem)),
        victims=_int(source, doc, "victims", 3, 0),
        runs=_int(source, doc, "runs", 5, 1),
        seed=_int(source, doc, "seed", 0, 0),
        max_steps=_int(source, doc, "max_steps", None, 1),
        stop_when=stop_when,
        victim_placement=placement,
    )
    digest = hashlib.sha256(
        json.dumps([spec, [p.key for p in points]], sort_keys=True).encode()
    ).hexdigest()[:16]
    return SweepSpec(points=points, digest=digest, **spec)  # type: ignore[arg-type]

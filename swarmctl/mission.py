"""Mission files: YAML → a validated, immutable :class:`Mission`.

Every mistake becomes a :class:`~swarmctl.errors.MissionError` whose ``where`` is
``file:line`` of the offending node (from the YAML node marks) and whose problem names the key
path (``fleet[1].start``). The format is documented in ``docs/mission-format.md``.
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import yaml

from swarmctl.errors import MapError, MissionError, UserError
from swarmctl.wire.endpoint import parse_endpoint
from swarmctl.wire.grid import Cell, in_bounds
from swarmctl.wire.sensor import MAX_SECTORS, SensorModel
from swarmctl.world.generate import KINDS, generate, param_names
from swarmctl.world.hazards import Collapse, Fire, Hazard, Smoke
from swarmctl.world.maps import load_movingai
from swarmctl.world.truth import World
from swarmctl.world.victims import draw_victims


@dataclass(frozen=True)
class FleetEntry:
    """One UAV: its id, start cell and (optionally) its own MAVLink endpoint and system id."""

    id: str
    start: Cell
    connect: str | None = None
    sysid: int | None = None


@dataclass(frozen=True)
class PlannerSpec:
    """Which planner to run; ``params`` are checked by the planner registry, not here."""

    algorithm: str = "gwo"
    """The planner that measures best on the paper and tunnel suites (docs/results.md, "Which
    planner measures best"; a test keeps the two the same)."""
    seed: int = 0
    params: Mapping[str, Any] = field(default_factory=dict)
    qtable_in: Path | None = None
    qtable_out: Path | None = None


@dataclass(frozen=True)
class FlightSpec:
    """How the UAVs fly between cell centres."""

    altitude_m: float = 1.5
    speed_mps: float = 2.0
    arrival_tolerance_m: float = 0.3
    setpoint_rate_hz: float = 20.0


@dataclass(frozen=True)
class BatterySpec:
    """Battery endurance in flight seconds and the warning levels as fractions of it."""

    capacity_s: float = 1800.0
    low_fraction: float = 0.25
    critical_fraction: float = 0.10


@dataclass(frozen=True)
class Limits:
    """When a mission stops even if it is not done (``max_time_s`` None = no time limit)."""

    max_steps: int = 5000
    max_time_s: float | None = None


@dataclass(frozen=True)
class GeoOrigin:
    """Geodetic position of the grid's cell (0, 0) centre, e.g. the tunnel portal."""

    lat_deg: float
    lon_deg: float
    alt_m: float


@dataclass(frozen=True)
class SigningSpec:
    """MAVLink 2 message signing: the 32-byte key file and whether unsigned input is refused."""

    key_file: Path
    require: bool = True


@dataclass(frozen=True)
class Mission:
    """A validated mission: the truth world, the fleet and every flight and planner setting."""

    name: str
    path: Path | None
    description: str
    world: World
    cell_size_m: float
    fleet: tuple[FleetEntry, ...]
    network: str | None
    sensor: SensorModel
    flight: FlightSpec
    battery: BatterySpec
    planner: PlannerSpec
    limits: Limits
    origin: GeoOrigin | None
    gps_denied: bool
    signing: SigningSpec | None
    victims_random: int | None = None
    """``world.victims: {random: N}``: N victims drawn from the planner seed (the run's seed),
    redrawn whenever the seed changes; None = the file's fixed placement."""
    #: fewest UAVs that must be ready in the air for the search to start (None: at least one)
    fleet_min: int | None = None

    @property
    def step_duration_s(self) -> float:
        """Seconds of flight per joint step (one cell at cruise speed): bench's mission clock."""
        return self.cell_size_m / self.flight.speed_mps

    @property
    def battery_steps(self) -> int:
        """Joint steps a full battery lasts."""
        return int(self.battery.capacity_s / self.step_duration_s)

    @property
    def starts(self) -> dict[str, Cell]:
        """Start cell of every UAV, by id, in fleet order."""
        return {entry.id: entry.start for entry in self.fleet}

    def with_planner(
        self,
        algorithm: str | None = None,
        seed: int | None = None,
        params: Mapping[str, Any] | None = None,
    ) -> Mission:
        """The same mission with another planner, seed or planner parameters."""
        planner = dataclasses.replace(
            self.planner,
            algorithm=self.planner.algorithm if algorithm is None else algorithm,
            seed=self.planner.seed if seed is None else seed,
            params=dict(self.planner.params if params is None else params),
        )
        return dataclasses.replace(self, planner=planner)._drawn()

    def with_random_victims(self) -> Mission:
        """The same mission with as many victims as it has, drawn per run (``bench --victims
        random``) instead of placed by the file."""
        count = self.victims_random or len(self.world.victims)
        return dataclasses.replace(self, victims_random=count)._drawn()

    def _drawn(self) -> Mission:
        """The victims of this mission's seed when they are drawn per run (else itself)."""
        if self.victims_random is None:
            return self
        starts = list(self.starts.values())
        count, seed = self.victims_random, self.planner.seed
        victims = draw_victims(self.world, starts, self.sensor, count, seed)
        return dataclasses.replace(self, world=self.world.with_victims(victims))


# --- schema -------------------------------------------------------------------------------

_TOP_KEYS = (
    "name",
    "description",
    "world",
    "fleet",
    "fleet_min",
    "network",
    "sensor",
    "flight",
    "battery",
    "planner",
    "limits",
    "signing",
)
_WORLD_KEYS = ("map", "generate", "cell_size_m", "victims", "hazards", "origin", "gps_denied")
_FLEET_KEYS = ("id", "start", "connect", "sysid")
_SENSOR_KEYS = ("range_cells", "sectors", "angle_offset_deg", "min_distance_cm")
_FLIGHT_KEYS = tuple(f.name for f in dataclasses.fields(FlightSpec))
_BATTERY_KEYS = tuple(f.name for f in dataclasses.fields(BatterySpec))
_PLANNER_KEYS = tuple(f.name for f in dataclasses.fields(PlannerSpec))
_LIMITS_KEYS = tuple(f.name for f in dataclasses.fields(Limits))
_ORIGIN_KEYS = tuple(f.name for f in dataclasses.fields(GeoOrigin))
_SIGNING_KEYS = tuple(f.name for f in dataclasses.fields(SigningSpec))
_HAZARD_KEYS = {
    "fire": ("kind", "cell", "start_s", "spread_cells_per_min", "max_radius_cells"),
    "smoke": ("kind", "cell", "start_s", "spread_cells_per_min", "max_radius_cells", "range_scale"),
    "collapse": ("kind", "cells", "at_s"),
}

KeyPath = tuple[str | int, ...]

#: highest vehicle system id: MAVLink ids are 1..255 and the controller is 255
#: (``fleet.link``'s ``source_system``), whose own packets the fleet never takes for a vehicle's
MAX_VEHICLE_SYSID = 254
#: OBSTACLE_DISTANCE's distances are uint16 centimetres (MAVLink common.xml)
_UINT16_MAX = 65535


def _format_path(path: KeyPath) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else part)
    return out or "<top level>"


class _Doc:
    """The loaded YAML values plus their node tree, to turn key paths into line numbers."""

    def __init__(self, source: str, root: yaml.Node | None) -> None:
        self.source = source
        self.root = root

    def line(self, path: KeyPath) -> int:
        """1-based line of the node at ``path`` (or of its deepest existing ancestor)."""
        node = self.root
        if node is None:
            return 1
        for part in path:
            child = _child(node, part)
            if child is None:
                break
            node = child
        return node.start_mark.line + 1

    def key_line(self, path: KeyPath) -> int:
        """1-based line of the *key* at the end of ``path`` (for unknown keys)."""
        parent = self.root
        for part in path[:-1]:
            parent = _child(parent, part)
        if isinstance(parent, yaml.MappingNode):
            for key_node, _ in parent.value:
                if key_node.value == path[-1]:
                    return key_node.start_mark.line + 1
        return self.line(path)

    def fail(self, path: KeyPath, problem: str, *, at_key: bool = False) -> NoReturn:
        line = self.key_line(path) if at_key else self.line(path)
        raise MissionError(f"{self.source}:{line}", f"{_format_path(path)}: {problem}")


def _child(node: yaml.Node | None, part: str | int) -> yaml.Node | None:
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            if key_node.value == part:
                return value_node
    if isinstance(node, yaml.SequenceNode) and isinstance(part, int) and part < len(node.value):
        return node.value[part]
    return None


def _unknown(
    doc: _Doc, path: KeyPath, name: object, valid: Sequence[str], what: str = "key"
) -> NoReturn:
    """Fail on an unknown key (or kind), suggesting the closest valid one."""
    close = difflib.get_close_matches(str(name), list(valid), n=1)
    hint = f"did you mean '{close[0]}'?" if close else f"valid: {', '.join(valid)}"
    at_key = what == "key"
    doc.fail(path, f"unknown {what} {_show(str(name))} ({hint})", at_key=at_key)


def _reject_duplicate_keys(doc: _Doc, node: yaml.Node | None, path: KeyPath) -> None:
    """YAML keeps the last of two equal keys silently; a mission file must not have any."""
    if isinstance(node, yaml.MappingNode):
        seen: set[str] = set()
        for key_node, value_node in node.value:
            key = str(key_node.value)
            if key in seen:
                line = key_node.start_mark.line + 1
                raise MissionError(
                    f"{doc.source}:{line}", f"{_format_path(path + (key,))}: duplicate key"
                )
            seen.add(key)
            _reject_duplicate_keys(doc, value_node, path + (key,))
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _reject_duplicate_keys(doc, item, path + (i,))


def _show(value: object, limit: int = 60) -> str:
    """``repr`` of a value, shortened: an error message stays one readable line."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _type_name(value: object) -> str:
    return "null" if value is None else type(value).__name__


def _mapping(
    doc: _Doc, value: object, path: KeyPath, keys: Sequence[str], required: Sequence[str] = ()
) -> dict[str, Any]:
    """``value`` as a mapping with only ``keys`` (suggesting the closest one) and ``required``."""
    if value is None:
        value = {}
    if not isinstance(value, dict):
        doc.fail(path, f"expected a mapping, got {_type_name(value)}")
    for key in value:
        if not isinstance(key, str) or key not in keys:
            _unknown(doc, path + (str(key),), key, keys)
    for key in required:
        if key not in value:
            doc.fail(path, f"missing required key '{key}'")
    return value


def _number(
    doc: _Doc, value: object, path: KeyPath, *, positive: bool = False, non_negative: bool = False
) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        doc.fail(path, f"expected a number, got {_type_name(value)} {_show(value)}")
    if not np.isfinite(value):
        doc.fail(path, f"must be finite, got {_show(value)}")
    if positive and value <= 0:
        doc.fail(path, f"must be > 0, got {_show(value)}")
    if non_negative and value < 0:
        doc.fail(path, f"must be >= 0, got {_show(value)}")
    return float(value)


def _fraction(doc: _Doc, value: object, path: KeyPath, *, include_one: bool) -> float:
    v = _number(doc, value, path)
    if not (0 < v < 1 or (include_one and v == 1)):
        doc.fail(path, f"must be in (0, 1{']' if include_one else ')'}, got {_show(value)}")
    return v


def _integer(
    doc: _Doc, value: object, path: KeyPath, lo: int | None = None, hi: int | None = None
) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        doc.fail(path, f"expected an integer, got {_type_name(value)} {_show(value)}")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        bounds = f">= {lo}" if hi is None else f"in {lo}..{hi}"
        doc.fail(path, f"must be {bounds}, got {_show(value)}")
    return value


def _string(doc: _Doc, value: object, path: KeyPath) -> str:
    if not isinstance(value, str) or not value.strip():
        doc.fail(path, f"expected a non-empty string, got {_type_name(value)} {_show(value)}")
    return value


def _endpoint(doc: _Doc, value: object, path: KeyPath) -> str:
    """A MAVLink connection string that ``swarmctl.wire.endpoint`` can parse."""
    text = _string(doc, value, path)
    try:
        parse_endpoint(text)
    except UserError as exc:
        doc.fail(path, str(exc))
    return text


def _boolean(doc: _Doc, value: object, path: KeyPath) -> bool:
    if not isinstance(value, bool):
        doc.fail(path, f"expected true or false, got {_type_name(value)} {_show(value)}")
    return value


def _list(doc: _Doc, value: object, path: KeyPath) -> list[Any]:
    if value is None:
        return []
    if not isinstance(value, list):
        doc.fail(path, f"expected a list, got {_type_name(value)}")
    return value


def _cell(
    doc: _Doc, value: object, path: KeyPath, blocked: np.ndarray, *, free: bool = True
) -> Cell:
    """A ``[row, col]`` inside the map and (if ``free``) not on a wall."""
    if (
        not isinstance(value, list)
        or len(value) != 2
        or any(isinstance(v, bool) or not isinstance(v, int) for v in value)
    ):
        doc.fail(path, f"expected a cell [row, col] of two integers, got {_show(value)}")
    cell = (int(value[0]), int(value[1]))
    rows, cols = blocked.shape
    if not in_bounds(blocked.shape, cell):
        doc.fail(path, f"cell {list(cell)} is outside the {rows}x{cols} map")
    if free and blocked[cell]:
        doc.fail(path, f"cell {list(cell)} is on a wall")
    return cell


def _path(doc: _Doc, value: object, path: KeyPath, base_dir: Path, *, must_exist: bool) -> Path:
    p = Path(_string(doc, value, path))
    p = p if p.is_absolute() else base_dir / p
    if must_exist and not p.is_file():
        doc.fail(path, f"file not found: {p}")
    return p


# --- sections -----------------------------------------------------------------------------


def _load_walls(doc: _Doc, world: dict[str, Any], base_dir: Path) -> np.ndarray:
    if ("map" in world) == ("generate" in world):
        doc.fail(("world",), "give exactly one of 'map' (a .map file) or 'generate'")
    if "map" in world:
        map_path = _path(doc, world["map"], ("world", "map"), base_dir, must_exist=False)
        try:
            return load_movingai(map_path)
        except MapError as exc:
            doc.fail(("world", "map"), f"cannot load map: {exc}")
    where = ("world", "generate")
    raw = world["generate"]
    if not isinstance(raw, dict):
        doc.fail(where, f"expected a mapping, got {_type_name(raw)}")
    for key in ("kind", "seed"):
        if key not in raw:
            doc.fail(where, f"missing required key '{key}'")
    kind = _string(doc, raw["kind"], where + ("kind",))
    if kind not in KINDS:
        _unknown(doc, where + ("kind",), kind, KINDS, what="map kind")
    seed = _integer(doc, raw["seed"], where + ("seed",), lo=0)
    params = {k: v for k, v in raw.items() if k not in ("kind", "seed")}
    for key in params:
        if key not in param_names(kind):
            _unknown(doc, where + (str(key),), key, ("kind", "seed", *param_names(kind)))
    try:
        return generate(kind, seed, **params)
    except ValueError as exc:
        doc.fail(where, str(exc))


def _victims(doc: _Doc, value: object, walls: np.ndarray) -> tuple[list[Cell], int | None]:
    """``world.victims``: a list of cells (fixed placement), or ``{random: N}`` (N drawn per
    run, after the fleet and sensor are known)."""
    path: KeyPath = ("world", "victims")
    if isinstance(value, dict):
        spec = _mapping(doc, value, path, ("random",), required=("random",))
        return [], _integer(doc, spec["random"], path + ("random",), lo=1)
    if value is not None and not isinstance(value, list):
        doc.fail(path, f"expected a list of cells or {{random: N}}, got {_type_name(value)}")
    return [_cell(doc, v, path + (i,), walls) for i, v in enumerate(_list(doc, value, path))], None


def _hazard(doc: _Doc, value: object, path: KeyPath, walls: np.ndarray) -> Hazard:
    if not isinstance(value, dict) or "kind" not in value:
        doc.fail(path, "expected a mapping with 'kind' (fire, smoke or collapse)")
    kind = value["kind"]
    if kind not in _HAZARD_KEYS:
        _unknown(doc, path + ("kind",), kind, tuple(_HAZARD_KEYS), what="hazard kind")
    keys = _HAZARD_KEYS[kind]
    h = _mapping(doc, value, path, keys, required=keys)
    if kind == "collapse":
        cells = _list(doc, h["cells"], path + ("cells",))
        if not cells:
            doc.fail(path + ("cells",), "a collapse needs at least one cell")
        return Collapse(
            cells=tuple(
                _cell(doc, c, path + ("cells", i), walls, free=False) for i, c in enumerate(cells)
            ),
            at_s=_number(doc, h["at_s"], path + ("at_s",), non_negative=True),
        )
    common = dict(
        cell=_cell(doc, h["cell"], path + ("cell",), walls),
        start_s=_number(doc, h["start_s"], path + ("start_s",), non_negative=True),
        spread_cells_per_min=_number(
            doc, h["spread_cells_per_min"], path + ("spread_cells_per_min",), non_negative=True
        ),
        max_radius_cells=_integer(  # a radius past the map changes nothing, and costs a list
            doc, h["max_radius_cells"], path + ("max_radius_cells",), lo=0, hi=max(walls.shape)
        ),
    )
    if kind == "fire":
        return Fire(**common)
    scale = _fraction(doc, h["range_scale"], path + ("range_scale",), include_one=True)
    return Smoke(**common, range_scale=scale)


def _fleet(doc: _Doc, value: object, walls: np.ndarray) -> tuple[FleetEntry, ...]:
    items = _list(doc, value, ("fleet",))
    if not items:
        doc.fail(("fleet",), "the fleet needs at least one UAV")
    if len(items) > MAX_VEHICLE_SYSID:
        doc.fail(
            ("fleet",),
            f"{len(items)} UAVs: at most {MAX_VEHICLE_SYSID}, one MAVLink system id each "
            f"(255 is the controller's)",
        )
    fleet: list[FleetEntry] = []
    ids: dict[str, int] = {}
    starts: dict[Cell, int] = {}
    sysids: dict[int, int] = {}
    for i, item in enumerate(items):
        path: KeyPath = ("fleet", i)
        e = _mapping(doc, item, path, _FLEET_KEYS, required=("id", "start"))
        uav_id = _string(doc, str(e["id"]) if isinstance(e["id"], int) else e["id"], path + ("id",))
        if uav_id in ids:
            doc.fail(path + ("id",), f"duplicate id {_show(uav_id)} (also fleet[{ids[uav_id]}])")
        ids[uav_id] = i
        start = _cell(doc, e["start"], path + ("start",), walls)
        if start in starts:
            doc.fail(
                path + ("start",), f"start {list(start)} already taken by fleet[{starts[start]}]"
            )
        starts[start] = i
        connect = e.get("connect")
        if connect is not None:
            connect = _endpoint(doc, connect, path + ("connect",))
        sysid = e.get("sysid")
        if sysid is not None:
            sysid = _integer(doc, sysid, path + ("sysid",), lo=1, hi=MAX_VEHICLE_SYSID)
            if sysid in sysids:
                doc.fail(
                    path + ("sysid",), f"duplicate sysid {sysid} (also fleet[{sysids[sysid]}])"
                )
            sysids[sysid] = i
        fleet.append(FleetEntry(id=uav_id, start=start, connect=connect, sysid=sysid))
    return tuple(fleet)


def _sensor(doc: _Doc, value: object, cell_size_m: float) -> SensorModel:
    s = _mapping(doc, value, ("sensor",), _SENSOR_KEYS)
    default = SensorModel()
    range_cells = _number(
        doc, s.get("range_cells", default.range_cells), ("sensor", "range_cells"), positive=True
    )
    if range_cells * cell_size_m * 100.0 > _UINT16_MAX:
        doc.fail(
            ("sensor", "range_cells"),
            f"{range_cells} cells of {cell_size_m} m is beyond the "
            f"{_UINT16_MAX / 100} m an OBSTACLE_DISTANCE can report",
        )
    return SensorModel(
        range_cells=range_cells,
        cell_size_m=cell_size_m,
        sectors=_integer(
            doc, s.get("sectors", default.sectors), ("sensor", "sectors"), lo=1, hi=MAX_SECTORS
        ),
        angle_offset_deg=_number(
            doc, s.get("angle_offset_deg", default.angle_offset_deg), ("sensor", "angle_offset_deg")
        ),
        min_distance_cm=_integer(
            doc,
            s.get("min_distance_cm", default.min_distance_cm),
            ("sensor", "min_distance_cm"),
            lo=0,
            hi=_UINT16_MAX,
        ),
    )


def _flight(doc: _Doc, value: object, cell_size_m: float) -> FlightSpec:
    f = _mapping(doc, value, ("flight",), _FLIGHT_KEYS)
    d = FlightSpec()
    spec = FlightSpec(
        **{
            k: _number(doc, f.get(k, getattr(d, k)), ("flight", k), positive=True)
            for k in _FLIGHT_KEYS
        }
    )
    if spec.arrival_tolerance_m >= cell_size_m / 2:
        doc.fail(
            ("flight", "arrival_tolerance_m"),
            f"must be below half a cell ({cell_size_m / 2} m), got {spec.arrival_tolerance_m}",
        )
    return spec


def _battery(doc: _Doc, value: object) -> BatterySpec:
    b = _mapping(doc, value, ("battery",), _BATTERY_KEYS)
    d = BatterySpec()
    capacity = _number(
        doc, b.get("capacity_s", d.capacity_s), ("battery", "capacity_s"), positive=True
    )
    low = _fraction(
        doc, b.get("low_fraction", d.low_fraction), ("battery", "low_fraction"), include_one=False
    )
    critical = _fraction(
        doc,
        b.get("critical_fraction", d.critical_fraction),
        ("battery", "critical_fraction"),
        include_one=False,
    )
    if critical >= low:
        doc.fail(
            ("battery", "critical_fraction"), f"must be below low_fraction ({low}), got {critical}"
        )
    return BatterySpec(capacity, low, critical)


def _planner(doc: _Doc, value: object, base_dir: Path) -> PlannerSpec:
    p = _mapping(doc, value, ("planner",), _PLANNER_KEYS)
    d = PlannerSpec()
    params = p.get("params") or {}
    if not isinstance(params, dict):
        doc.fail(("planner", "params"), f"expected a mapping, got {_type_name(params)}")
    q_in, q_out = p.get("qtable_in"), p.get("qtable_out")
    return PlannerSpec(
        algorithm=_string(doc, p.get("algorithm", d.algorithm), ("planner", "algorithm")),
        seed=_integer(doc, p.get("seed", d.seed), ("planner", "seed"), lo=0),
        params=dict(params),
        qtable_in=None
        if q_in is None
        else _path(doc, q_in, ("planner", "qtable_in"), base_dir, must_exist=True),
        qtable_out=None
        if q_out is None
        else _path(doc, q_out, ("planner", "qtable_out"), base_dir, must_exist=False),
    )


def _limits(doc: _Doc, value: object) -> Limits:
    lim = _mapping(doc, value, ("limits",), _LIMITS_KEYS)
    max_time = lim.get("max_time_s")
    return Limits(
        max_steps=_integer(
            doc, lim.get("max_steps", Limits.max_steps), ("limits", "max_steps"), lo=1
        ),
        max_time_s=None
        if max_time is None
        else _number(doc, max_time, ("limits", "max_time_s"), positive=True),
    )


def _origin(doc: _Doc, value: object) -> GeoOrigin | None:
    if value is None:
        return None
    path: KeyPath = ("world", "origin")
    o = _mapping(doc, value, path, _ORIGIN_KEYS, required=_ORIGIN_KEYS)
    lat = _number(doc, o["lat_deg"], path + ("lat_deg",))
    lon = _number(doc, o["lon_deg"], path + ("lon_deg",))
    if not -90 <= lat <= 90:
        doc.fail(path + ("lat_deg",), f"must be in -90..90, got {lat}")
    if not -180 <= lon <= 180:
        doc.fail(path + ("lon_deg",), f"must be in -180..180, got {lon}")
    return GeoOrigin(lat, lon, _number(doc, o["alt_m"], path + ("alt_m",)))


def _signing(doc: _Doc, value: object, base_dir: Path) -> SigningSpec | None:
    if value is None:
        return None
    s = _mapping(doc, value, ("signing",), _SIGNING_KEYS, required=("key_file",))
    return SigningSpec(
        key_file=_path(doc, s["key_file"], ("signing", "key_file"), base_dir, must_exist=True),
        require=_boolean(doc, s.get("require", True), ("signing", "require")),
    )


# --- YAML ---------------------------------------------------------------------------------

#: largest mission file read (the bundled missions are under 2 KB)
MAX_MISSION_BYTES = 1 << 20
#: deepest nesting of YAML collections (the format itself needs 4)
MAX_YAML_DEPTH = 20
#: most YAML nodes a mission may hold, each alias counted at the full size of what it repeats
MAX_YAML_NODES = 200_000


def _start_events(loader: Any, text: str) -> None:
    """Start the event source of a loader built on ``_EVENTS``."""
    if yaml.__with_libyaml__:
        yaml.cyaml.CParser.__init__(loader, text)
    else:
        yaml.reader.Reader.__init__(loader, text)
        yaml.scanner.Scanner.__init__(loader)
        yaml.parser.Parser.__init__(loader)


#: where YAML events come from: libyaml's C parser when PyYAML has it (several times faster on a
#: large file), else PyYAML's own; nodes are always built by PyYAML's Composer, bounded below
_EVENTS: tuple[type, ...] = (
    (yaml.cyaml.CParser,)
    if yaml.__with_libyaml__
    else (yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser)
)


class _MissionLoader(
    yaml.composer.Composer, *_EVENTS, yaml.constructor.SafeConstructor, yaml.resolver.Resolver
):
    """PyYAML's safe loader with bounds, so that no document of a few bytes costs minutes.

    An alias repeats its anchor's whole node, and the validation walks every repeat: ten aliases
    of ten aliases of ... (a "billion laughs" bomb) would take forever. So anchors and aliases
    are allowed, but the document counted with every alias expanded may hold at most
    ``MAX_YAML_NODES`` nodes; an alias inside its own anchor (an endless document), nesting
    deeper than ``MAX_YAML_DEPTH`` (the composer recurses) and values Python refuses to build
    (an integer of 5,000 digits, the date 2024-13-45) are errors at their line.
    """

    def __init__(self, text: str) -> None:
        _start_events(self, text)
        yaml.composer.Composer.__init__(self)
        yaml.constructor.SafeConstructor.__init__(self)
        yaml.resolver.Resolver.__init__(self)
        self._depth = 0
        self._nodes = 0
        self._open_anchors: set[str] = set()
        self._sizes: dict[int, int] = {}

    def compose_node(self, parent: yaml.Node | None, index: object) -> yaml.Node:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            if event.anchor in self._open_anchors:
                self._refuse(f"alias *{event.anchor} inside its own anchor", event)
            node = super().compose_node(parent, index)
            self._count(self._size(node), event)
            return node
        self._count(1, event)
        if not isinstance(event, yaml.SequenceStartEvent | yaml.MappingStartEvent):
            return super().compose_node(parent, index)
        self._depth += 1
        if self._depth > MAX_YAML_DEPTH:
            self._refuse(f"collections nested deeper than {MAX_YAML_DEPTH} levels", event)
        if event.anchor is not None:
            self._open_anchors.add(event.anchor)
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1
            self._open_anchors.discard(event.anchor)

    def _size(self, node: yaml.Node) -> int:
        """Nodes under ``node`` with aliases expanded (memoised: shared nodes are counted once)."""
        key = id(node)
        if key not in self._sizes:
            children: list[yaml.Node] = []
            if isinstance(node, yaml.SequenceNode):
                children = node.value
            elif isinstance(node, yaml.MappingNode):
                children = [n for pair in node.value for n in pair]
            self._sizes[key] = 1 + sum(self._size(child) for child in children)
        return self._sizes[key]

    def _count(self, nodes: int, event: yaml.Event) -> None:
        self._nodes += nodes
        if self._nodes > MAX_YAML_NODES:
            what = "aliases expand" if isinstance(event, yaml.AliasEvent) else "the mission grows"
            self._refuse(f"{what} past {MAX_YAML_NODES} YAML nodes (the limit)", event)

    def _refuse(self, problem: str, event: yaml.Event) -> NoReturn:
        raise yaml.composer.ComposerError(None, None, problem, event.start_mark)

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        try:
            return super().construct_object(node, deep)
        except (ValueError, OverflowError) as exc:  # int("9" * 5000), date(2024, 13, 45)
            raise yaml.constructor.ConstructorError(
                None,
                None,
                f"bad value {_show(node.value, 30)}: {str(exc).split(';')[0]}",
                node.start_mark,
            ) from None


def _parse_yaml(text: str, source: str) -> tuple[yaml.Node | None, Any]:
    """The node tree (for line numbers) and the values of one YAML document, or a MissionError."""
    loader: _MissionLoader | None = None
    try:
        loader = _MissionLoader(text)
        root = loader.get_single_node()
        data = loader.construct_document(root) if root is not None else None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else 1
        problem = " ".join((exc.problem or exc.context or "invalid YAML").split())
        syntax = isinstance(exc, yaml.scanner.ScannerError | yaml.parser.ParserError)
        kind = "YAML syntax error" if syntax else "YAML error"
        raise MissionError(f"{source}:{line}", f"{kind}: {problem}") from None
    except yaml.reader.ReaderError as exc:  # a control character: no mark, a position
        line = text.count("\n", 0, exc.position) + 1
        raise MissionError(
            f"{source}:{line}",
            f"YAML error: control character U+{exc.character:04X} is not allowed",
        ) from None
    except yaml.YAMLError as exc:
        raise MissionError(source, f"YAML error: {' '.join(str(exc).split())}") from None
    finally:
        if loader is not None:
            loader.dispose()
    return root, data


# --- entry points -------------------------------------------------------------------------


def mission_from_text(text: str, source: str, base_dir: Path) -> Mission:
    """Parse and validate a mission; relative paths are resolved against ``base_dir``.

    Raises:
        MissionError: ``source:line: key.path: problem`` for any mistake, YAML syntax included,
            and for documents over the YAML limits (``_MissionLoader``).
    """
    root, data = _parse_yaml(text, source)
    doc = _Doc(source, root)
    _reject_duplicate_keys(doc, root, ())
    top = _mapping(doc, data, (), _TOP_KEYS, required=("world", "fleet"))
    world_d = _mapping(doc, top["world"], ("world",), _WORLD_KEYS, required=("victims",))

    cell_size_m = _number(
        doc, world_d.get("cell_size_m", 2.0), ("world", "cell_size_m"), positive=True
    )
    walls = _load_walls(doc, world_d, base_dir)
    fleet = _fleet(doc, top["fleet"], walls)
    victims, drawn = _victims(doc, world_d["victims"], walls)
    hazards = [
        _hazard(doc, h, ("world", "hazards", i), walls)
        for i, h in enumerate(_list(doc, world_d.get("hazards"), ("world", "hazards")))
    ]
    world = World(walls, victims, hazards, cell_size_m=cell_size_m)
    reach = world.reachable([e.start for e in fleet], 0.0)
    seen: dict[Cell, int] = {}
    for i, v in enumerate(victims):
        if v in seen:
            doc.fail(
                ("world", "victims", i), f"duplicate victim {list(v)} (also victims[{seen[v]}])"
            )
        seen[v] = i
        if not reach[v]:
            doc.fail(("world", "victims", i), f"victim {list(v)} is unreachable from every start")

    network = top.get("network")
    if network is not None:
        network = _endpoint(doc, network, ("network",))
    fleet_min = top.get("fleet_min")
    if fleet_min is not None:
        fleet_min = _integer(doc, fleet_min, ("fleet_min",), lo=1, hi=len(fleet))
    name = top.get("name", Path(source).stem)
    description = top.get("description", "") or ""
    if not isinstance(description, str):
        doc.fail(("description",), f"expected text, got {_type_name(description)}")
    mission = Mission(
        name=_string(doc, str(name) if isinstance(name, int) else name, ("name",)),
        path=None,
        description=description.strip(),
        world=world,
        cell_size_m=cell_size_m,
        fleet=fleet,
        network=network,
        sensor=_sensor(doc, top.get("sensor"), cell_size_m),
        flight=_flight(doc, top.get("flight"), cell_size_m),
        battery=_battery(doc, top.get("battery")),
        planner=_planner(doc, top.get("planner"), base_dir),
        limits=_limits(doc, top.get("limits")),
        origin=_origin(doc, world_d.get("origin")),
        gps_denied=_boolean(doc, world_d.get("gps_denied", True), ("world", "gps_denied")),
        signing=_signing(doc, top.get("signing"), base_dir),
        victims_random=drawn,
        fleet_min=fleet_min,
    )
    try:
        return mission._drawn()
    except ValueError as exc:
        doc.fail(("world", "victims", "random"), str(exc))


def load_mission(path: str | Path) -> Mission:
    """Read and validate a mission file.

    Raises:
        MissionError: the file is missing or unreadable, or any validation error (see
            :func:`mission_from_text`).
    """
    path = Path(path)
    if not path.is_file():
        problem = "not a regular file" if path.exists() else "mission file not found"
        raise MissionError(str(path), problem)
    try:
        with path.open("rb") as fh:
            raw = fh.read(MAX_MISSION_BYTES + 1)
    except OSError as exc:
        raise MissionError(str(path), f"cannot read mission file ({exc.strerror or exc})") from None
    if len(raw) > MAX_MISSION_BYTES:
        raise MissionError(str(path), f"mission file larger than {MAX_MISSION_BYTES} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise MissionError(
            f"{path}:{line}", f"not UTF-8 text (byte 0x{raw[exc.start]:02x})"
        ) from None
    mission = mission_from_text(text, str(path), path.parent)
    return dataclasses.replace(mission, path=path)

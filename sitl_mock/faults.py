"""Fault injection for the mock fleet, scheduled in simulated time.

A fault file (YAML) or the Python API describes link faults (packet loss, latency, link cut),
vehicle faults (motor failure, battery critical, GPS loss) and sensor dropouts::

    seed: 0                      # packet loss and jitter draws (numpy Generator), default 0
    faults:
      - {kind: packet_loss, vehicle: 1, direction: both, percent: 20, from_s: 0, to_s: 60}
      - {kind: latency, vehicle: all, ms: 150, jitter_ms: 50, from_s: 10}
      - {kind: link_cut, vehicle: 2, from_s: 30, to_s: 45}
      - {kind: motor_failure, vehicle: 3, at_s: 50}
      - {kind: battery_critical, vehicle: 1, at_s: 40}
      - {kind: sensor_dropout, vehicle: 2, from_s: 20, to_s: 30}
      - {kind: gps_loss, vehicle: 1, at_s: 10}
      - {kind: takeoff_refused, vehicle: 4, result: denied, from_s: 0}

``FaultSchedule.attach(fleet)`` installs a link shaper on every vehicle a link fault names and a
tick handler that starts and ends faults at their simulated times. Each start and end is told
by the vehicle as a STATUSTEXT (``fault start: <kind>`` / ``fault end: <kind>``) and written to
the mock's own log (``fault_start`` / ``fault_end``). Latency is simulated time, like every other
duration of the mock: the wall delay is the latency divided by the speedup.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.errors import UserError

if TYPE_CHECKING:
    from sitl_mock.fleet import MockFleet
    from sitl_mock.vehicle import Vehicle

LINK_KINDS = ("packet_loss", "latency", "link_cut")
#: kind -> the keys it accepts besides ``kind`` and ``vehicle``
KIND_KEYS: dict[str, tuple[str, ...]] = {
    "packet_loss": ("direction", "percent", "from_s", "at_s", "to_s"),
    "latency": ("direction", "ms", "jitter_ms", "from_s", "at_s", "to_s"),
    "link_cut": ("from_s", "at_s", "to_s"),
    "motor_failure": ("at_s",),
    "battery_critical": ("at_s",),
    "sensor_dropout": ("from_s", "at_s", "to_s"),
    "gps_loss": ("from_s", "at_s", "to_s"),
    "takeoff_refused": ("result", "from_s", "at_s", "to_s"),
}
#: what a refused NAV_TAKEOFF is answered with. PX4 answers TEMPORARILY_REJECTED when the
#: commander cannot switch to AUTO_TAKEOFF (``Commander::handle_command``,
#: ``VEHICLE_CMD_NAV_TAKEOFF``: ``printRejectMode``); ArduCopter FAILED when
#: ``Mode::do_user_takeoff`` says no (``GCS_MAVLINK_Copter::handle_MAV_CMD_NAV_TAKEOFF``);
#: DENIED is what both answer for a command they will not run in this state
TAKEOFF_RESULTS = {
    "temporarily_rejected": mavlink.MAV_RESULT_TEMPORARILY_REJECTED,
    "denied": mavlink.MAV_RESULT_DENIED,
    "failed": mavlink.MAV_RESULT_FAILED,
}
_REQUIRED: dict[str, tuple[str, ...]] = {"packet_loss": ("percent",), "latency": ("ms",)}
DIRECTIONS = ("out", "in", "both")
_LINK_DIRS = ("out", "in")
#: MAV_SEVERITY_WARNING
_SEVERITY_WARNING = 4


class FaultError(UserError):
    """A fault file or fault list is malformed; the message names ``path:line`` and the key."""


@dataclass(frozen=True)
class Fault:
    """One scheduled fault.

    Attributes:
        kind: one of ``KIND_KEYS``.
        vehicle: system id it applies to; None = every vehicle of the fleet.
        start_s: simulated time it starts.
        end_s: simulated time it ends (None = never; instant faults have none).
        direction: ``out`` (from the vehicle), ``in`` (to it) or ``both``: packet loss, latency.
        percent: packet loss probability, percent.
        latency_ms: added one-way delay, simulated milliseconds.
        jitter_ms: latency varies uniformly within +- this, simulated milliseconds.
        result: takeoff_refused: the COMMAND_ACK result name (``TAKEOFF_RESULTS``).
        where: ``path:line`` of its definition, for messages.
    """

    kind: str
    vehicle: int | None
    start_s: float = 0.0
    end_s: float | None = None
    direction: str = "both"
    percent: float = 0.0
    latency_ms: float = 0.0
    jitter_ms: float = 0.0
    result: str = "denied"
    where: str = "faults"

    def __post_init__(self) -> None:
        def bad(problem: str) -> FaultError:
            return FaultError(f"{self.where}: {problem}")

        if self.kind not in KIND_KEYS:
            raise bad(f"kind: unknown fault kind {self.kind!r} (one of {', '.join(KIND_KEYS)})")
        if self.direction not in DIRECTIONS:
            raise bad(f"direction: must be one of {', '.join(DIRECTIONS)}, got {self.direction!r}")
        if not 0.0 <= self.percent <= 100.0:
            raise bad(f"percent: must be 0..100, got {self.percent:g}")
        if self.result not in TAKEOFF_RESULTS:
            raise bad(f"result: must be one of {', '.join(TAKEOFF_RESULTS)}, got {self.result!r}")
        if self.latency_ms < 0 or self.jitter_ms < 0:
            raise bad("ms/jitter_ms: must not be negative")
        if self.start_s < 0:
            raise bad(f"start time must not be negative, got {self.start_s:g}")
        if self.end_s is not None and self.end_s <= self.start_s:
            raise bad(f"to_s: must be after the start ({self.start_s:g} s), got {self.end_s:g}")

    @property
    def instant(self) -> bool:
        """Happens once (motor failure, battery critical) rather than over a window."""
        return "to_s" not in KIND_KEYS[self.kind]

    def affects(self, direction: str) -> bool:
        return self.direction in ("both", direction)


class LinkShaper:
    """Drops and delays one vehicle's datagrams while link faults are active.

    Implements the vehicle link's shaper hook: ``outgoing``/``incoming(data, t_sim)`` return
    ``[(delay_wall_s, data)]``, or ``[]`` to drop. Draws come from one seeded Generator per
    direction, so the same traffic under the same seed loses the same packets.
    """

    def __init__(self, sysid: int, seed: int, speedup: float) -> None:
        self.speedup = float(speedup)
        self.active: list[Fault] = []
        self._rng = {d: np.random.default_rng([seed, sysid, i]) for i, d in enumerate(_LINK_DIRS)}

    def outgoing(self, data: bytes, t_sim: float) -> list[tuple[float, bytes]]:
        return self._shape("out", data)

    def incoming(self, data: bytes, t_sim: float) -> list[tuple[float, bytes]]:
        return self._shape("in", data)

    def _shape(self, direction: str, data: bytes) -> list[tuple[float, bytes]]:
        delay_ms = 0.0
        rng = self._rng[direction]
        for fault in self.active:
            if fault.kind == "link_cut":
                return []
            if not fault.affects(direction):
                continue
            if fault.kind == "packet_loss" and rng.random() * 100.0 < fault.percent:
                return []
            if fault.kind == "latency":
                jitter = rng.uniform(-fault.jitter_ms, fault.jitter_ms) if fault.jitter_ms else 0.0
                delay_ms += max(0.0, fault.latency_ms + jitter)
        return [(delay_ms / 1000.0 / self.speedup, data)]


class TakeoffRefusal:
    """Answers the vehicle's NAV_TAKEOFF with a refusal while a ``takeoff_refused`` fault is
    active; every other frame goes on to the vehicle's own receiver. It sits in front of the
    receiver (the vehicle's command code is not touched) and decodes only to find the command;
    the refusal is the vehicle's own COMMAND_ACK, sent as the autopilot answers commands."""

    def __init__(self, vehicle: Any, result: int) -> None:
        self.vehicle = vehicle
        self.result = result
        self.refused = 0
        self._receiver = vehicle.link.receiver
        self._parser = mavlink.MAVLink(None)
        self._parser.robust_parsing = True

    def install(self) -> None:
        self.vehicle.link.receiver = self.receive

    def remove(self) -> None:
        self.vehicle.link.receiver = self._receiver

    def receive(self, frame: bytes, msg: Any, channel: int) -> None:
        if msg is None:
            try:
                msg = self._parser.decode(bytearray(frame))
            except mavlink.MAVError:
                msg = None
        if (
            msg is not None
            and msg.get_type() in ("COMMAND_LONG", "COMMAND_INT")
            and msg.command == mavlink.MAV_CMD_NAV_TAKEOFF
            and msg.target_system in (0, self.vehicle.sysid)
        ):
            self.refused += 1
            ack = mavlink.MAVLink_command_ack_message(
                msg.command, self.result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
            )
            self.vehicle.send(ack, channel)
            return
        self._receiver(frame, msg, channel)


@dataclass
class _Run:
    """One fault applied to one vehicle, and where it is in its life."""

    fault: Fault
    vehicle: Vehicle
    started: bool = False
    ended: bool = False
    refusal: TakeoffRefusal | None = None


@dataclass
class FaultSchedule:
    """A list of faults and the seed of their random draws; ``attach`` makes them happen."""

    faults: Sequence[Fault]
    seed: int = 0
    source: str = "faults"
    _runs: list[_Run] = field(default_factory=list, init=False, repr=False)
    _fleet: MockFleet | None = field(default=None, init=False, repr=False)
    _shapers: dict[int, LinkShaper] = field(default_factory=dict, init=False, repr=False)

    def attach(self, fleet: MockFleet) -> None:
        """Install the faults on ``fleet``: link shapers now, the rest from ``fleet.on_tick``.

        Raises:
            FaultError: a fault names a system id the fleet does not have, or needs
                perception (sensor_dropout) on a fleet that publishes none.
        """
        by_sysid = {v.sysid: v for v in fleet.vehicles}
        for fault in self.faults:
            if fault.vehicle is not None and fault.vehicle not in by_sysid:
                raise FaultError(
                    f"{fault.where}: vehicle: no vehicle with system id {fault.vehicle} "
                    f"(fleet has {', '.join(str(s) for s in sorted(by_sysid))})"
                )
            if fault.kind == "sensor_dropout" and getattr(fleet, "perception", None) is None:
                raise FaultError(
                    f"{fault.where}: kind: sensor_dropout needs world perception "
                    "(start the mock with a mission)"
                )
            targets = by_sysid.values() if fault.vehicle is None else [by_sysid[fault.vehicle]]
            for vehicle in targets:
                self._runs.append(_Run(fault, vehicle))
                if fault.kind in LINK_KINDS and vehicle.sysid not in self._shapers:
                    shaper = LinkShaper(vehicle.sysid, self.seed, fleet.speedup)
                    self._shapers[vehicle.sysid] = shaper
                    vehicle.link.shaper = shaper
        self._fleet = fleet
        fleet.on_tick.append(self.tick)

    def tick(self, t_sim: float) -> None:
        """Start and end the faults due at fleet time ``t_sim``."""
        for run in self._runs:
            fault = run.fault
            if not run.started and t_sim >= fault.start_s:
                run.started = True
                self._start(run, t_sim)
                run.ended = fault.instant
            if run.started and not run.ended and fault.end_s is not None and t_sim >= fault.end_s:
                run.ended = True
                self._end(run, t_sim)

    def _start(self, run: _Run, t_sim: float) -> None:
        fault, vehicle = run.fault, run.vehicle
        # told before a link cut takes effect, so a client sees why the link goes quiet
        vehicle.statustext(_SEVERITY_WARNING, f"fault start: {fault.kind}")
        self._log("fault_start", run, t_sim)
        if fault.kind in LINK_KINDS:
            self._shapers[vehicle.sysid].active.append(fault)
        elif fault.kind == "motor_failure":
            vehicle.fail_motor("motor failure (injected fault)")
        elif fault.kind == "battery_critical":
            vehicle.set_battery_fraction(_just_above_critical(vehicle))
        elif fault.kind == "sensor_dropout":
            self._fleet.perception.suppressed.add(vehicle.sysid)
        elif fault.kind == "gps_loss":
            vehicle.set_gps_available(False)
        elif fault.kind == "takeoff_refused":
            run.refusal = TakeoffRefusal(vehicle, TAKEOFF_RESULTS[fault.result])
            run.refusal.install()

    def _end(self, run: _Run, t_sim: float) -> None:
        fault, vehicle = run.fault, run.vehicle
        if fault.kind in LINK_KINDS:
            self._shapers[vehicle.sysid].active.remove(fault)
        elif fault.kind == "sensor_dropout":
            self._fleet.perception.suppressed.discard(vehicle.sysid)
        elif fault.kind == "gps_loss":
            vehicle.set_gps_available(True)
        elif fault.kind == "takeoff_refused" and run.refusal is not None:
            run.refusal.remove()
        vehicle.statustext(_SEVERITY_WARNING, f"fault end: {fault.kind}")
        self._log("fault_end", run, t_sim)

    def _log(self, event: str, run: _Run, t_sim: float) -> None:
        fault = run.fault
        self._fleet.log(
            event, kind=fault.kind, sysid=run.vehicle.sysid, t_s=round(t_sim, 3), where=fault.where
        )


def _just_above_critical(vehicle: Vehicle) -> float:
    """A charge the vehicle's own drain takes below its critical threshold on its next tick.

    Setting the charge does not fire a battery failsafe on the mock (only crossing a level
    does), so the fault puts the battery a hair above the level and lets the vehicle cross it:
    the flavour's critical-battery action then happens exactly as in flight.
    """
    levels = [b for b in vehicle.flavour.battery if b.level == "critical"]
    threshold = vehicle.params[levels[0].threshold_param] if levels else 0.0
    return min(1.0, threshold + 1e-9)


def as_schedule(faults: str | Path | FaultSchedule) -> FaultSchedule:
    """A schedule from a fault file path or an existing schedule (``MockConfig.faults``)."""
    return faults if isinstance(faults, FaultSchedule) else load_faults(faults)


def load_faults(path: str | Path) -> FaultSchedule:
    """Read a fault file.

    Raises:
        FaultError: unreadable file, YAML syntax, unknown or missing keys, bad values; one line
            naming ``path:line`` and the key.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise FaultError(f"{path}: cannot read fault file: {exc.strerror}") from None
    return faults_from_text(text, str(path))


def faults_from_text(text: str, source: str) -> FaultSchedule:
    """Parse fault YAML ``text``; ``source`` names it in errors (a path or ``<string>``)."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f":{mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise FaultError(f"{source}{line}: YAML syntax error: {problem}") from None
    if root is None:
        raise FaultError(f"{source}: empty fault file (expected a 'faults:' list)")
    top = _mapping(root, source, "top level")
    unknown = sorted(set(top) - {"faults", "seed"})
    if unknown:
        key_node, _ = top[unknown[0]]
        raise FaultError(f"{_where(source, key_node)}: {unknown[0]}: unknown key (faults, seed)")
    seed = 0
    if "seed" in top:
        seed = _scalar(top["seed"][1], source, "seed", int)
        if seed < 0:
            raise FaultError(f"{_where(source, top['seed'][1])}: seed: must not be negative")
    if "faults" not in top:
        raise FaultError(f"{_where(source, root)}: faults: missing (a list of faults)")
    items = top["faults"][1]
    if not isinstance(items, yaml.SequenceNode):
        raise FaultError(f"{_where(source, items)}: faults: must be a list")
    faults = [_fault(node, source, f"faults[{i}]") for i, node in enumerate(items.value)]
    return FaultSchedule(faults, seed=seed, source=source)


def _fault(node: yaml.Node, source: str, key: str) -> Fault:
    fields_ = _mapping(node, source, key)
    where = _where(source, node)
    if "kind" not in fields_:
        raise FaultError(f"{where}: {key}.kind: missing")
    kind = _scalar(fields_["kind"][1], source, f"{key}.kind", str)
    if kind not in KIND_KEYS:
        raise FaultError(
            f"{_where(source, fields_['kind'][1])}: {key}.kind: unknown fault kind {kind!r} "
            f"(one of {', '.join(KIND_KEYS)})"
        )
    allowed = ("kind", "vehicle", *KIND_KEYS[kind])
    for name, (key_node, _) in fields_.items():
        if name not in allowed:
            raise FaultError(
                f"{_where(source, key_node)}: {key}.{name}: not a key of {kind} "
                f"({', '.join(allowed)})"
            )
    for name in ("vehicle", *_REQUIRED.get(kind, ())):
        if name not in fields_:
            raise FaultError(f"{where}: {key}.{name}: missing for {kind}")
    if "from_s" in fields_ and "at_s" in fields_:
        raise FaultError(f"{where}: {key}: give from_s or at_s, not both")

    def value(name: str, kind_: type, default: Any = None) -> Any:
        if name not in fields_:
            return default
        return _scalar(fields_[name][1], source, f"{key}.{name}", kind_)

    vehicle_node = fields_["vehicle"][1]
    raw_vehicle = _scalar(vehicle_node, source, f"{key}.vehicle", object)
    if raw_vehicle == "all":
        vehicle = None
    elif type(raw_vehicle) is int and 1 <= raw_vehicle <= 255:
        vehicle = raw_vehicle
    else:
        raise FaultError(
            f"{_where(source, vehicle_node)}: {key}.vehicle: a system id 1..255 or 'all', "
            f"got {raw_vehicle!r}"
        )
    start = value("from_s", float, None)
    start = value("at_s", float, 0.0) if start is None else start
    fault_where = f"{where}: {key}"
    return Fault(
        kind=kind,
        vehicle=vehicle,
        start_s=start,
        end_s=value("to_s", float),
        direction=value("direction", str, "both"),
        percent=value("percent", float, 0.0),
        latency_ms=value("ms", float, 0.0),
        jitter_ms=value("jitter_ms", float, 0.0),
        result=value("result", str, "denied"),
        where=fault_where,
    )


def _where(source: str, node: yaml.Node) -> str:
    return f"{source}:{node.start_mark.line + 1}"


def _mapping(node: yaml.Node, source: str, key: str) -> dict[str, tuple[yaml.Node, yaml.Node]]:
    if not isinstance(node, yaml.MappingNode):
        raise FaultError(f"{_where(source, node)}: {key}: must be a mapping")
    out: dict[str, tuple[yaml.Node, yaml.Node]] = {}
    for key_node, value_node in node.value:
        name = str(key_node.value)
        if name in out:
            raise FaultError(f"{_where(source, key_node)}: {key}.{name}: duplicate key")
        out[name] = (key_node, value_node)
    return out


def _scalar(node: yaml.Node, source: str, key: str, kind: type) -> Any:
    """The Python value of a scalar node, checked against ``kind`` (int accepted for float)."""
    if not isinstance(node, yaml.ScalarNode):
        raise FaultError(f"{_where(source, node)}: {key}: must be a single value")
    value = yaml.SafeLoader("").construct_object(node)
    if kind is object:
        return value
    ok = isinstance(value, kind) and not isinstance(value, bool)
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value, ok = float(value), True
    if not ok:
        raise FaultError(f"{_where(source, node)}: {key}: expected {kind.__name__}, got {value!r}")
    return value

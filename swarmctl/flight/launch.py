"""Starting a flight: the records, the embedded mock or the external vehicles, the fleet."""

from __future__ import annotations

import dataclasses
import gc
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

from swarmctl.errors import UserError
from swarmctl.flight.loop import MissionLoop
from swarmctl.flight.options import (
    EXTERNAL_CONNECT_TIMEOUT_S,
    EXTERNAL_READY_TIMEOUT_S,
    MOCK_CONNECT_TIMEOUT_S,
    MOCK_READY_TIMEOUT_S,
    FlyOptions,
    LoopTiming,
)
from swarmctl.flight.resume import EVENTS_NAME, close_cut_line
from swarmctl.flight.telemetry import guard_telemetry
from swarmctl.records import EventLog, TlogWriter

if TYPE_CHECKING:
    from swarmctl.fleet import Fleet, SigningConfig
    from swarmctl.mission import Mission

#: simulated seconds per tick of the embedded mock, and its highest wall tick rate
MOCK_TICK_S = 0.05
MOCK_TICK_MAX_HZ = 250.0


@dataclass(frozen=True)
class FlightRun:
    """What one ``fly`` left: its exit code, its record folder, and how many events and tlog
    packets it wrote there (what a reader of the record should find again)."""

    code: int
    records: Path
    events_written: int
    packets_written: int


async def fly(options: FlyOptions) -> int:
    """Load the mission, start or connect the fleet, fly, land, report. Returns the exit code."""
    return (await fly_run(options)).code


async def fly_run(options: FlyOptions) -> FlightRun:
    """``fly``, telling what it recorded and where."""
    from swarmctl.mission import load_mission

    mission = _with_qtables(load_mission(options.mission_path), options.qtables)
    external = mission_is_external(mission)
    speedup = options.speedup or (1.0 if external else options.default_mock_speedup)
    signing = _signing(mission)
    if options.resume is not None:
        if not external or options.sitl is not None:
            raise UserError(
                "--resume: the mission names no vehicles to connect to (the embedded mock, "
                "like --sitl instances, stopped with the controller that was killed)"
            )
        records = options.resume
        close_cut_line(records / EVENTS_NAME)
    else:
        records = _records_dir(options.logs_dir, mission.name)
    tlog = TlogWriter(records / "flight.tlog")
    events = EventLog(records / EVENTS_NAME)
    try:
        code = await _fly_recorded(options, mission, speedup, signing, records, events, tlog)
    finally:
        events.close()
        tlog.close()
    return FlightRun(code, records, events.count, tlog.packets)


async def _fly_recorded(
    options: FlyOptions,
    mission: Mission,
    speedup: float,
    signing: SigningConfig | None,
    records: Path,
    events: EventLog,
    tlog: TlogWriter,
) -> int:
    external = mission_is_external(mission)
    if options.sitl is not None:
        from swarmctl.flight.sitl import SitlFleet

        speedup = options.speedup or 1.0
        async with SitlFleet(options.sitl, mission, records, speedup, options.mock_faults) as sitl:
            flown = sitl.with_endpoints()
            fleet = _fleet(flown, None, None, speedup, options, tlog, signing)
            return await _fly_fleet(flown, options, speedup, records, events, fleet)
    if external:
        fleet = _fleet(mission, None, mission.network, speedup, options, tlog, signing)
        return await _fly_fleet(mission, options, speedup, records, events, fleet)
    from sitl_mock import MockConfig, MockFleet

    config = MockConfig(
        count=len(mission.fleet),
        autopilot=options.autopilot,
        mission=mission,
        speedup=speedup,
        base_port=0,
        faults=options.mock_faults,
        signing_key=signing.key if signing is not None else None,
        tick_hz=mock_tick_hz(speedup),
    )
    async with MockFleet(config) as mock:
        endpoints = list(mock.endpoints)
        network = endpoints[0] if len(endpoints) == 1 and len(mission.fleet) > 1 else None
        per_vehicle = None if network else endpoints
        fleet = _fleet(mission, per_vehicle, network, speedup, options, tlog, signing)
        return await _fly_fleet(mission, options, speedup, records, events, fleet)


def _with_qtables(mission: Mission, qtables: Path | None) -> Mission:
    """``--qtables``: the learners start from these tables (as ``bench --qtables``)."""
    if qtables is None:
        return mission
    path = qtables / f"{mission.name}.npz" if qtables.is_dir() else qtables
    if not path.is_file():
        raise UserError(f"--qtables: no {path.name} in {qtables} for mission {mission.name}")
    return dataclasses.replace(
        mission, planner=dataclasses.replace(mission.planner, qtable_in=path)
    )


def mission_is_external(mission: Mission) -> bool:
    """The mission names its vehicles' endpoints (else the embedded mock flies it)."""
    return mission.network is not None or any(e.connect for e in mission.fleet)


def _connect_timeout(options: FlyOptions, external: bool) -> float:
    if options.connect_timeout_s is not None:
        return options.connect_timeout_s
    return EXTERNAL_CONNECT_TIMEOUT_S if external else MOCK_CONNECT_TIMEOUT_S


def _timing(mission: Mission, speedup: float, options: FlyOptions, external: bool) -> LoopTiming:
    ready = options.ready_timeout_s
    if ready is None:
        ready = EXTERNAL_READY_TIMEOUT_S if external else MOCK_READY_TIMEOUT_S
    return LoopTiming.for_mission(mission, speedup, ready, external)


def mock_tick_hz(speedup: float) -> float:
    """Wall tick rate of the embedded mock. Setpoints take effect and telemetry leaves once per
    tick; at the mock's 50 Hz default and speedup 10 that is every 0.2 simulated seconds, far
    coarser than an autopilot's loop. Ticks keep it at ``MOCK_TICK_S`` simulated seconds, at most
    ``MOCK_TICK_MAX_HZ`` wall."""
    return min(max(50.0, speedup / MOCK_TICK_S), MOCK_TICK_MAX_HZ)


def _signing(mission: Mission) -> SigningConfig | None:
    from swarmctl.fleet import SigningConfig, load_key

    spec = mission.signing
    if spec is None:
        return None
    return SigningConfig(load_key(spec.key_file), require=spec.require)


def _fleet(
    mission: Mission,
    endpoints: list[str] | None,
    network: str | None,
    speedup: float,
    options: FlyOptions,
    tlog: TlogWriter,
    signing: SigningConfig | None,
) -> Fleet:
    """The controller's fleet for the mission (``endpoints``: one per entry, overriding the
    mission's ``connect:``)."""
    from swarmctl.fleet import Fleet, FleetConfig, VehicleConfig, VehicleSpec

    timing = _timing(mission, speedup, options, external=mission_is_external(mission))
    specs = [
        VehicleSpec(
            e.id,
            e.start,
            connect=endpoints[i] if endpoints is not None else e.connect,
            sysid=e.sysid,
        )
        for i, e in enumerate(mission.fleet)
    ]
    config = FleetConfig(
        discover_timeout_s=_connect_timeout(options, mission_is_external(mission)),
        vehicle=VehicleConfig(
            link_timeout_s=timing.link_timeout_s,
            setpoint_rate_hz=timing.setpoint_rate_hz,
            stream_stale_s=timing.stream_stale_s,
            stream_check_s=max(0.05, 0.5 / speedup),
            time_scale=speedup,
        ),
    )
    return Fleet(specs, mission.cell_size_m, network, tlog, signing, config)


async def _fly_fleet(
    mission: Mission,
    options: FlyOptions,
    speedup: float,
    records: Path,
    events: EventLog,
    fleet: Fleet,
) -> int:
    timing = _timing(mission, speedup, options, external=mission_is_external(mission))
    async with fleet:
        loop = MissionLoop(mission, options, speedup, timing, records, events, fleet.vehicles)
        loop.state.tasks.watch(fleet.check)  # a crashed fleet task aborts the flight too
        guard_telemetry(loop.state, loop.recorder)
        # what exists now (the imports, the fleet, the loop) lives as long as the flight: kept
        # out of the cyclic collector, whose full passes over it stopped the event loop for
        # longer than a setpoint period at 250 vehicles, every UAV's stream with it
        gc.freeze()
        try:
            return await loop.run()
        finally:
            gc.unfreeze()


def _records_dir(logs_dir: Path, mission_name: str) -> Path:
    """A new folder for this flight's records, made before anything flies: a ``--logs`` that
    cannot hold it (under a file, read-only) is a user error, not a flight without records."""
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    base = logs_dir / f"{mission_name}-{stamp}"
    path, n = base, 1
    while path.exists():
        n += 1
        path = base.with_name(f"{base.name}-{n}")
    try:
        path.mkdir(parents=True)
    except OSError as exc:
        raise UserError(
            f"--logs {logs_dir}: cannot create the records folder {path.name} "
            f"({exc.strerror or exc})"
        ) from None
    return path

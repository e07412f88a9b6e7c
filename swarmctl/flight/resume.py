"""``swarmctl fly --resume DIR``: go on with a mission whose controller was killed (docs/fly.md).

The record is the only memory of the flight. ``read_record`` takes from its events what the
search needs again: the mission file, the belief (every scan the engine integrated, from the
``arrived`` events, in order), the victims found, the joint step reached, and where each UAV
stood in the flight (its last ``state``). ``Resume.run`` then stands in for preflight: it takes
the vehicles over as the autopilots kept them meanwhile (airborne in their offboard-loss hold:
no arming, no takeoff, only offboard/guided again; on the ground: preflight again where they
are), takes a fresh scan at each UAV's cell, and starts the engine on the rebuilt state. The
flight then goes on as any other and writes into the same record folder, after a ``resumed``
event.

The planner itself starts afresh on the rebuilt belief (its routes and learning state are not
recorded): decisions after a resume are the planner's on that belief, not those the killed
controller would have made.
"""

from __future__ import annotations

import asyncio
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from swarmctl import events as ev
from swarmctl.errors import UserError
from swarmctl.fleet.commands import CommandError
from swarmctl.fleet.vehicle import VehicleTimeoutError
from swarmctl.flight.preflight import Preflight
from swarmctl.flight.state import FlightState
from swarmctl.flight.uav import MissionAborted, Uav, UavState
from swarmctl.records import read_events
from swarmctl.wire.grid import Cell
from swarmctl.wire.sensor import Observation, Scan

EVENTS_NAME = "events.jsonl"
#: last states after which a UAV had left the search for good (failed, or landing for a fault)
OUT_OF_SEARCH = frozenset({UavState.FAILED, UavState.LANDING, UavState.LANDED})


@dataclass(frozen=True)
class CutRecord:
    """What a record cut off mid-mission says about its flight."""

    folder: Path
    mission_file: Path
    speedup: float
    events: list[dict[str, Any]]
    #: every scan the engine integrated, in the order it did
    scans: list[Observation]
    #: each UAV's last integrated scan (where it last stood for the engine)
    last_scan: dict[str, Observation]
    found_victims: dict[Cell, tuple[str, int]]
    step: int
    #: each UAV's last recorded state, and why those that failed did
    states: dict[str, UavState]
    failed: dict[str, str]

    @property
    def last(self) -> dict[str, Any]:
        return self.events[-1]


def read_record(folder: Path) -> CutRecord:
    """The resumable state of ``folder``'s record; anything that makes it not resumable is a
    one-line :class:`UserError`."""
    path = folder / EVENTS_NAME
    if not path.is_file():
        raise UserError(f"--resume {folder}: no {EVENTS_NAME} in that folder")
    events = read_events(path).events
    start = next((e for e in events if e["type"] == ev.MissionStart.TYPE), None)
    if start is None or not isinstance(start.get("mission_file"), str):
        raise UserError(f"--resume {folder}: the record has no mission_start naming its mission")
    if any(e["type"] == ev.MissionEnd.TYPE for e in events):
        raise UserError(f"--resume {folder}: the mission ended (mission_end): nothing to resume")
    scans: list[Observation] = []
    last_scan: dict[str, Observation] = {}
    found: dict[Cell, tuple[str, int]] = {}
    states: dict[str, UavState] = {}
    failed: dict[str, str] = {}
    step = 0
    for n, e in enumerate(events, start=1):
        try:
            step = max(step, _take(e, scans, last_scan, found, states, failed))
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise UserError(
                f"--resume {folder}: event {n} ({e['type']}) lacks what a resume needs "
                f"({type(exc).__name__}: {exc}); records written before --resume existed "
                "cannot be resumed"
            ) from None
    return CutRecord(
        folder,
        Path(start["mission_file"]),
        float(start["speedup"]),
        events,
        scans,
        last_scan,
        found,
        step,
        states,
        failed,
    )


def _take(
    e: dict[str, Any],
    scans: list[Observation],
    last_scan: dict[str, Observation],
    found: dict[Cell, tuple[str, int]],
    states: dict[str, UavState],
    failed: dict[str, str],
) -> int:
    """Take what a resume needs from one event; returns the joint step it shows (0: none)."""
    kind = e["type"]
    step = 0
    if kind == ev.Arrived.TYPE:
        obs = Observation(
            _cell(e["cell"]), Scan(tuple(int(d) for d in e["scan_cm"]), int(e["max_cm"]))
        )
        scans.append(obs)
        last_scan[str(e["uav"])] = obs
        step = int(e["step"])
    elif kind == ev.VictimFound.TYPE:
        found.setdefault(_cell(e["cell"]), (str(e["uav"]), int(e["step"])))
    elif kind == ev.StateChange.TYPE:
        states[str(e["uav"])] = UavState(e["to"])
    elif kind == ev.Failed.TYPE:
        failed[str(e["uav"])] = str(e["reason"])
    return step


def close_cut_line(path: Path) -> None:
    """A kill mid-write leaves a last line without its newline: end it, so the first event
    appended is a line of its own (the cut one is then a broken line, skipped and counted)."""
    if not path.is_file() or path.stat().st_size == 0:
        return
    with open(path, "rb") as fh:
        fh.seek(-1, 2)
        if fh.read(1) == b"\n":
            return
    with open(path, "ab") as fh:
        fh.write(b"\n")


class Resume:
    """Takes a cut-off flight's vehicles over and starts its engine on the rebuilt state;
    ``run()`` stands in for :meth:`Preflight.run`."""

    def __init__(self, record: CutRecord, state: FlightState, preflight: Preflight) -> None:
        self.record = record
        self.state = state
        self.preflight = preflight

    async def run(self) -> None:
        s, rec = self.state, self.record
        s.history.extend(rec.events)  # the report covers the whole mission
        s.victims_seen.update(rec.found_victims)
        passed = {float(e["percent"]) for e in rec.events if e["type"] == ev.Coverage.TYPE}
        s.milestones = [m for m in s.milestones if not any(p >= m for p in passed)]
        out = {uid for uid in s.uavs if rec.states.get(uid) in OUT_OF_SEARCH}
        for uid in out:
            u = s.uavs[uid]
            u.state = rec.states[uid]
            u.failed = rec.failed.get(uid)
        ready = await self.preflight.reactions.ticking(
            asyncio.gather(*(self._connected(u) for u in s.uavs.values() if u.id not in out))
        )
        self._continue_clock()  # before the first event of the resumed flight
        for u in s.uavs.values():
            self.preflight.attach(u)
        airborne = [u.id for u, up in ready if up]
        landed = [u.id for u, up in ready if not up]
        self.preflight.recorder.emit(
            ev.Resumed(
                after_t=float(rec.last.get("t", 0.0)),
                after_event=str(rec.last["type"]),
                step=rec.step,
                airborne=airborne,
                landed=landed,
            )
        )
        s.view.note(
            f"resumed at step {rec.step}: {len(airborne)} UAVs airborne, {len(landed)} on "
            f"the ground, {len(rec.found_victims)} victims already found"
        )
        await self.preflight.reactions.ticking(
            asyncio.gather(*(self._take_over(u, up) for u, up in ready))
        )
        flying = {u.id: self._here(u) for u, _ in ready}
        observations = await self.preflight.steps.fly_to(flying, True)
        scans = {uid: obs for uid, obs in observations.items() if obs is not None}
        missing = [uid for uid in flying if uid not in scans]
        if missing:
            raise MissionAborted(f"no perception (OBSTACLE_DISTANCE) from {', '.join(missing)}")
        self._start_engine(scans, out)

    async def _connected(self, u: Uav) -> tuple[Uav, bool]:
        """Wait for the vehicle's telemetry; True when it is still in the air."""
        v = u.vehicle
        try:
            await v.wait_ready(self.state.timing.setup_timeout_s)
        except VehicleTimeoutError as exc:
            raise MissionAborted(f"{u.id}: {exc}") from exc
        return u, v.in_air

    def _continue_clock(self) -> None:
        """Mission time goes on from the record's last event, plus the vehicle time that
        passed while no controller ran (its wall time at the record's speedup)."""
        s, rec = self.state, self.record
        last = rec.last
        gap_s = max(0.0, time.time() - float(last.get("wall", time.time()))) * rec.speedup
        t_then = float(last.get("t", 0.0)) + gap_s
        for u in s.uavs.values():
            boot = u.vehicle.time_boot_s
            if boot is not None:
                s.boot0[u.id] = boot - t_then

    async def _take_over(self, u: Uav, airborne: bool) -> None:
        """Airborne: hold its cell and enter offboard/guided again. On the ground: the
        preflight of a new flight, at the cell where it stands."""
        v = u.vehicle
        if not airborne:
            await self.preflight.prepare_at(u, self._here(u))
            return
        cell = self._here(u)
        u.target = cell
        v.set_target(cell, self.state.mission.flight.altitude_m)
        try:
            await v.start_offboard()
        except (CommandError, TimeoutError) as exc:
            raise MissionAborted(f"{u.id} (system {v.sysid}): {exc}") from exc

    def _here(self, u: Uav) -> Cell:
        """The cell the vehicle reports, else where the record last had it."""
        cell = u.vehicle.cell
        if cell is not None:
            return cell
        last = self.record.last_scan.get(u.id)
        return last.cell if last is not None else u.start

    def _start_engine(self, scans: dict[str, Observation], out: set[str]) -> None:
        """The engine on the rebuilt belief, positions, victims and step; the UAVs that had
        left the search stand at their last recorded cell and leave it again at once."""
        rec = self.record
        engine = self.preflight.make_engine()
        for obs in rec.scans:
            engine.belief.integrate(obs)
            engine.belief.blacklist_unobservable(obs.cell)
        first: dict[str, Observation] = dict(scans)
        for uid in out:
            last = rec.last_scan.get(uid)
            if last is None:  # it left before the search began: the record cannot place it
                raise MissionAborted(f"{uid} left the flight before its first scan was recorded")
            first[uid] = last
        for uid, obs in first.items():
            engine.positions[uid] = obs.cell
        engine.step = rec.step
        engine.found_victims.update(rec.found_victims)
        self.preflight.begin_search(engine, first, scans)
        for uid in out:
            engine.fail(uid, rec.failed.get(uid, f"{rec.states[uid].value} before the resume"))


def _cell(value: Any) -> Cell:
    return (int(value[0]), int(value[1]))

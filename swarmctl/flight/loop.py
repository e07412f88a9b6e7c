"""The asyncio mission of ``swarmctl fly``: mission.yaml -> MAVLink setpoints (docs/fly.md).

Lock-step joint steps, like ``bench`` and the paper: every live UAV gets its next cell from
``MissionEngine.decide()``, flies there, and the first scan it publishes after arriving becomes
its Observation for ``engine.advance()``. With no faults and the same seed, fly therefore makes
exactly the decisions of ``simulate.run_mission`` (a test compares them).

One coroutine runs the mission and owns every wait: it polls the fleet at a fixed wall tick and
feeds each vehicle's setpoint watchdog on every iteration, so when it stalls, streaming stops and
the autopilots' own offboard-loss failsafes act. Faults (link loss, failures, battery) are read
from the vehicles' state on every tick and applied to the engine between steps. What runs beside
it (re-engage, land after critical) belongs to the flight's ``FlightTasks``."""

from __future__ import annotations

import asyncio
import contextlib
import logging
from pathlib import Path

from swarmctl.errors import UserError
from swarmctl.fleet.vehicle import Vehicle
from swarmctl.flight.feedforward import FeedForward
from swarmctl.flight.joint_step import JointSteps
from swarmctl.flight.liveview import LiveView
from swarmctl.flight.options import FlyOptions, LoopTiming
from swarmctl.flight.perception import PerceptionDecoder
from swarmctl.flight.preflight import Preflight
from swarmctl.flight.reactions import Reactions
from swarmctl.flight.recorder import Recorder, stdout
from swarmctl.flight.resume import Resume, read_record
from swarmctl.flight.state import FlightState
from swarmctl.flight.uav import MissionAborted, Uav
from swarmctl.mission import Mission
from swarmctl.records import EventLog

log = logging.getLogger(__name__)


class MissionLoop:
    """Flies one mission with a connected fleet; ``run()`` returns the exit code.

    The parts share one :class:`FlightState`: ``recorder`` (events, view, report),
    ``reactions`` (every tick, faults, perception), ``steps`` (search, homecoming, landing)
    and ``preflight``, each given the parts it calls."""

    def __init__(
        self,
        mission: Mission,
        options: FlyOptions,
        speedup: float,
        timing: LoopTiming,
        records: Path,
        events: EventLog,
        vehicles: dict[str, Vehicle],
    ) -> None:
        view = LiveView(options.out or stdout(), tty=(options.tty if options.live else False))

        def bad_packet(reason: str, detail: str) -> None:
            view.note(f"bad perception packet ({reason}): {detail}")

        shape = mission.world.shape
        uavs: dict[str, Uav] = {}
        for entry in mission.fleet:
            start = (entry.start[0], entry.start[1])
            decoder = PerceptionDecoder(entry.id, start, mission.sensor, shape, on_bad=bad_packet)
            uavs[entry.id] = Uav(entry.id, start, vehicles[entry.id], decoder)
        reachable = mission.world.observable_cells(list(mission.starts.values()), mission.sensor)
        self.state = FlightState(
            mission=mission,
            options=options,
            speedup=speedup,
            timing=timing,
            records=records,
            events=events,
            uavs=uavs,
            view=view,
            reachable_cells=int(reachable.sum()),
            feed_forward=FeedForward(mission.flight.speed_mps, options.feed_forward_taper_m),
        )
        self.recorder = Recorder(self.state)
        self.reactions = Reactions(self.state, self.recorder)
        self.steps = JointSteps(self.state, self.recorder, self.reactions)
        self.preflight = Preflight(self.state, self.recorder, self.reactions, self.steps)

    async def run(self) -> int:
        """Preflight, search, homecoming and landing; records closed on every path, and on
        every path (done, fleet lost, abort, Ctrl-C, a fatal error) no UAV is left armed in
        the air without a confirmed land command or a ``land_unconfirmed`` failsafe."""
        s = self.state
        code = 0
        try:
            async with s.tasks:  # cancels and awaits the side tasks on every path
                try:
                    if s.options.resume is not None:
                        await Resume(read_record(s.options.resume), s, self.preflight).run()
                    else:
                        await self.preflight.run()
                    await self.steps.search()
                    await self.steps.come_home()
                except (asyncio.CancelledError, KeyboardInterrupt):
                    s.end_reason = "interrupted"
                    code = 130
                    await self._land_the_rest()
                    raise
                except MissionAborted as exc:
                    s.end_reason = s.end_reason or "aborted"
                    s.view.note(f"mission aborted: {exc}")
                    code = 1
                except UserError:
                    s.end_reason = "aborted"
                    code = 2
                    await self._land_the_rest()
                    raise
                except Exception as exc:  # a bug: land first, then say where it was
                    log.error("the mission loop failed", exc_info=exc)
                    s.end_reason = "error"
                    s.view.note(f"mission failed: {exc!r}")
                    code = 1
                await self._land_the_rest()
        finally:
            self.recorder.finish(code)
        return code

    async def _land_the_rest(self) -> None:
        """The emergency landing, shielded from a second cancellation (a second Ctrl-C) and
        never raising: it is the last thing the flight does before the report."""
        with contextlib.suppress(Exception, asyncio.CancelledError):
            await asyncio.shield(self.steps.emergency_land())

"""Preflight of ``swarmctl fly``: every UAV ready, armed, airborne and in offboard, then the first
scan of each at its start cell starts the planning engine (docs/fly.md, the loop, 1-2)."""

from __future__ import annotations

import asyncio

from swarmctl.fleet.commands import CommandError
from swarmctl.fleet.vehicle import VehicleTimeoutError
from swarmctl.flight.uav import MissionAborted, Uav, UavState
from swarmctl.planning.engine import EngineConfig, MissionEngine
from swarmctl.planning.registry import make_planner

#: takeoff is done when the altitude has stayed this close to the mission's for this many
#: vehicle seconds (passing through the band on the way to another altitude does not count)
TAKEOFF_TOLERANCE_M = 0.3
TAKEOFF_SETTLE_S = 1.0


class Preflight:
    """Ready, arm, take off, offboard, first perception; builds the engine.

    State lives in :class:`swarmctl.flight.loop.MissionLoop`, which combines the parts."""

    async def _preflight(self) -> None:
        self._emit(
            "mission_start",
            mission=self.mission.name,
            algorithm=self.mission.planner.algorithm,
            seed=self.mission.planner.seed,
            agents=list(self.uavs),
            victims_total=len(self.mission.world.victims),
            rows=self.mission.world.shape[0],
            cols=self.mission.world.shape[1],
            cell_size_m=self.mission.cell_size_m,
            starts={u.id: list(u.start) for u in self.uavs.values()},
            speedup=self.speedup,
        )
        for u in self.uavs.values():
            v = u.vehicle
            self._emit(
                "vehicle",
                uav=u.id,
                sysid=v.sysid,
                autopilot=v.flavour.name if v.flavour else None,
                endpoint=v.link.endpoint.text,
            )
            v.on_link_change = lambda ok, u=u: self._link_change(u, ok)
            v.on_watchdog = lambda u=u: self._failsafe(u, "watchdog", "setpoint stream stopped")
            v.on_refused = lambda cell, reason, u=u: self._emit(
                "setpoint_refused", uav=u.id, cell=list(cell), reason=reason
            )
            v.on_stream_request = lambda s, u=u: self._emit(
                "stream_request",
                uav=u.id,
                message=s.request.name,
                rate_hz=s.request.rate_hz,
                method=s.method,
                result=s.result,
            )
            v.add_listener("OBSTACLE_DISTANCE", lambda m, u=u: self._perceive(u, m))
            v.add_listener("LANDING_TARGET", lambda m, u=u: self._perceive(u, m))
            v.add_listener("STATUSTEXT", lambda m, u=u: self._statustext(u, m))
        await self._fed(asyncio.gather(*(self._prepare(u) for u in self.uavs.values())))
        for u in self.uavs.values():
            self._boot0[u.id] = u.vehicle.time_boot_s or 0.0
        observations = await self._fly_to({u.id: u.start for u in self.uavs.values()}, True)
        missing = [uid for uid, obs in observations.items() if obs is None]
        if missing:
            raise MissionAborted(f"no perception (OBSTACLE_DISTANCE) from {', '.join(missing)}")
        self.engine = self._make_engine()
        self.engine.start(observations)
        for u in self.uavs.values():
            u.vehicle.target_guard = lambda cell, u=u: self._guard(u, cell)
            self._set_state(u, UavState.SEARCHING)
        self._after_advance(observations)

    def _make_engine(self) -> MissionEngine:
        m = self.mission
        config = EngineConfig(
            shape=m.world.shape,
            agents=tuple(self.uavs),
            starts=dict(m.starts),
            sensor=m.sensor,
            n_victims=len(m.world.victims),
            max_steps=m.limits.max_steps,
            stop_when="victims",
        )
        planner = make_planner(m.planner.algorithm, m.planner.params, m.planner.seed)
        if m.planner.qtable_in is not None:
            planner.load(m.planner.qtable_in)
        return MissionEngine(config, planner)

    async def _prepare(self, u: Uav) -> None:
        """Ready, arm, take off, enter offboard: waits on what the autopilot says."""
        v, alt = u.vehicle, self.mission.flight.altitude_m
        try:
            self._set_state(u, UavState.PREFLIGHT)
            await v.wait_ready(self.timing.setup_timeout_s)
            await v.arm()
            self._set_state(u, UavState.ARMED)
            await v.takeoff(alt)
            self._set_state(u, UavState.TAKEOFF)
            if not await v.wait_altitude(
                alt, TAKEOFF_TOLERANCE_M, self.timing.setup_timeout_s, TAKEOFF_SETTLE_S
            ):
                raise MissionAborted(
                    f"{u.id}: did not settle at {alt:g} m after takeoff "
                    f"(at {v.altitude_m if v.altitude_m is not None else float('nan'):.2f} m)"
                )
            u.target = u.start
            v.set_target(u.start, alt)
            await v.start_offboard()
        except VehicleTimeoutError as exc:  # its message names the system
            raise MissionAborted(f"{u.id}: {exc}") from exc
        except (CommandError, TimeoutError) as exc:
            raise MissionAborted(f"{u.id} (system {v.sysid}): {exc}") from exc
        self._emit("takeoff", uav=u.id, cell=list(u.start))

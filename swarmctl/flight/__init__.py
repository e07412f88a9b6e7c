"""``swarmctl fly``'s mission: mission.yaml -> MAVLink setpoints, in lock-step joint steps.

``launch.fly`` starts the records and the fleet (embedded mock or external vehicles) and runs a
``loop.MissionLoop``, which builds one part per job over one ``state.FlightState``:
``preflight``, ``joint_step`` (search, homecoming, landing), ``reactions`` (every tick, faults,
perception) and ``recorder`` (events, live view, report); ``tasks`` owns what runs beside the
loop. ``options`` and ``uav`` hold what they share. docs/fly.md and docs/architecture.md
describe it.
"""

from __future__ import annotations

from swarmctl.flight.launch import fly
from swarmctl.flight.loop import MissionLoop
from swarmctl.flight.options import FlyOptions, LoopTiming

__all__ = ["FlyOptions", "LoopTiming", "MissionLoop", "fly"]

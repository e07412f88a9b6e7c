"""``swarmctl fly``'s mission: mission.yaml -> MAVLink setpoints, in lock-step joint steps.

``launch.fly`` starts the records and the fleet (embedded mock or external vehicles) and runs a
``loop.MissionLoop``, which combines one part per job: ``preflight``, ``joint_step`` (search,
homecoming, landing), ``reactions`` (every tick, faults, perception) and ``recording`` (events,
live view, report). ``options`` and ``uav`` hold what they share. docs/fly.md describes it.
"""

from __future__ import annotations

from swarmctl.flight.launch import fly
from swarmctl.flight.loop import MissionLoop
from swarmctl.flight.options import FlyOptions, LoopTiming

__all__ = ["FlyOptions", "LoopTiming", "MissionLoop", "fly"]

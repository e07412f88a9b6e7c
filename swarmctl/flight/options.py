"""What a flight is asked to do: the user's options and the loop's wall-clock pacing."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from swarmctl.feedforward import DEFAULT_TAPER_M


@dataclass(frozen=True)
class FlyOptions:
    """What the user asked for on the command line."""

    mission_path: Path
    speedup: float | None = None
    default_mock_speedup: float = 10.0
    autopilot: str = "px4"
    logs_dir: Path = Path("logs")
    live: bool = True
    max_wall_s: float | None = None
    connect_timeout_s: float = 10.0
    mock_faults: Path | None = None
    feed_forward_taper_m: float = DEFAULT_TAPER_M
    out: TextIO | None = None
    tty: bool | None = None


@dataclass(frozen=True)
class LoopTiming:
    """Wall-clock pacing of the loop, derived from the mission's flight spec and the speedup.

    Attributes:
        tick_s: one loop iteration (poll the fleet, feed the watchdogs).
        watchdog_s: setpoint stream deadline each feed grants.
        step_timeout_s: longest a joint step may take before a UAV counts as stuck.
        perception_timeout_s: longest wait for the first scan after arrival.
        setpoint_rate_hz: wall rate of the setpoint streams (mission rate x speedup).
        heartbeat_timeout_s: link-loss threshold (3 s of vehicle time).
        setup_timeout_s: longest any preflight stage (ready, arm, takeoff) may take.
    """

    tick_s: float
    watchdog_s: float
    step_timeout_s: float
    perception_timeout_s: float
    setpoint_rate_hz: float
    heartbeat_timeout_s: float
    setup_timeout_s: float

    @classmethod
    def for_mission(cls, mission: Any, speedup: float, setup_timeout_s: float) -> LoopTiming:
        step_sim_s = mission.cell_size_m / mission.flight.speed_mps
        return cls(
            tick_s=0.005,
            watchdog_s=0.5,
            step_timeout_s=max(1.0, 8.0 * step_sim_s / speedup),
            perception_timeout_s=max(0.5, 20.0 / mission.flight.setpoint_rate_hz / speedup),
            setpoint_rate_hz=mission.flight.setpoint_rate_hz * speedup,
            heartbeat_timeout_s=max(0.5, 3.0 / speedup),
            setup_timeout_s=setup_timeout_s,
        )

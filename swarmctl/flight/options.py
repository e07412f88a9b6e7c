"""What a flight is asked to do: the user's options and the loop's wall-clock pacing."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from swarmctl.flight.feedforward import DEFAULT_TAPER_M

if TYPE_CHECKING:
    from swarmctl.flight.sitl import SitlSpec
    from swarmctl.mission import Mission

#: the slowest final descent of the autopilots flown (ArduCopter LAND_SPEED 50 cm/s; PX4
#: MPC_LAND_SPEED 0.7 m/s), for the landing wait
LAND_SPEED_MPS = 0.5
#: vehicle seconds added to the landing wait: touchdown detection and the autopilot's own
#: disarm after landing (ArduCopter about 2 s after touchdown, PX4 COM_DISARM_LAND 2 s)
LAND_MARGIN_S = 20.0
#: waits for vehicles the controller connects to (SITL or airframes), wall seconds: a cold
#: ArduPilot EKF needs about 40 s at speedup 1 before it has a position (docs/sitl.md)
EXTERNAL_CONNECT_TIMEOUT_S = 30.0
EXTERNAL_READY_TIMEOUT_S = 120.0
#: the same for the embedded mock, which is up as soon as its sockets are
MOCK_CONNECT_TIMEOUT_S = 10.0
MOCK_READY_TIMEOUT_S = 30.0
#: the least wall time an external vehicle's heartbeat or stream may pause before it counts
EXTERNAL_FLOOR_S = 1.5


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
    #: heartbeat discovery and readiness waits; None: the defaults for the vehicles flown
    connect_timeout_s: float | None = None
    ready_timeout_s: float | None = None
    mock_faults: Path | None = None
    feed_forward_taper_m: float = DEFAULT_TAPER_M
    #: start one real SITL instance per fleet entry (swarmctl.flight.sitl)
    sitl: SitlSpec | None = None
    #: Q-tables the learners start from (file, or a directory of <mission name>.npz)
    qtables: Path | None = None
    out: TextIO | None = None
    tty: bool | None = None
    #: a cut-off record folder whose mission this flight continues (swarmctl.flight.resume)
    resume: Path | None = None


@dataclass(frozen=True)
class LoopTiming:
    """Wall-clock pacing of the loop, derived from the mission's flight spec and the speedup.

    Attributes:
        tick_s: one loop iteration (poll the fleet, feed the watchdogs): one setpoint period
            of the stream (at most 5 ms): each tick walks every UAV, and more often than
            setpoints leave and positions arrive only costs CPU (250 UAVs at speedup 1).
        watchdog_s: setpoint stream deadline each feed grants.
        step_timeout_s: longest a joint step may take before a UAV counts as stuck.
        perception_timeout_s: longest wait for the first scan after arrival. These two are
            read on each vehicle's own clock, as this many seconds x the speedup
            (``flight/joint_step.py`` ``_StepClock``).
        setpoint_rate_hz: wall rate of the setpoint streams (mission rate x speedup).
        link_timeout_s: link-loss threshold: nothing heard for 3 s of vehicle time.
        setup_timeout_s: longest any preflight stage (ready, arm, takeoff) may take.
        land_timeout_s: longest a landing may take to touch down, and then to disarm.
        takeoff_timeout_s: longest a takeoff may take to settle at the mission's altitude.
        rejoin_grace_s: with every UAV lost, how long to wait for one to be heard again
            before the mission ends as fleet_lost (10 s of vehicle time).
        stream_stale_s: a requested telemetry message unheard this long is asked for again.
    """

    tick_s: float
    watchdog_s: float
    step_timeout_s: float
    perception_timeout_s: float
    setpoint_rate_hz: float
    link_timeout_s: float
    setup_timeout_s: float
    land_timeout_s: float
    takeoff_timeout_s: float
    rejoin_grace_s: float
    stream_stale_s: float

    @classmethod
    def for_mission(
        cls, mission: Mission, speedup: float, setup_timeout_s: float, external: bool = False
    ) -> LoopTiming:
        """``external``: vehicles the controller does not run (SITL, airframes). A SITL run
        faster than real time falls behind its speedup on a loaded machine, so wall-clock
        thresholds on its heartbeat and streams keep a floor of ``EXTERNAL_FLOOR_S``."""
        floor = EXTERNAL_FLOOR_S if external else 0.5
        step_sim_s = mission.cell_size_m / mission.flight.speed_mps
        descent_sim_s = mission.flight.altitude_m / LAND_SPEED_MPS
        return cls(
            tick_s=max(0.005, 1.0 / (mission.flight.setpoint_rate_hz * speedup)),
            watchdog_s=0.5,
            step_timeout_s=max(1.0, 8.0 * step_sim_s / speedup),
            perception_timeout_s=max(0.5, 20.0 / mission.flight.setpoint_rate_hz / speedup),
            setpoint_rate_hz=mission.flight.setpoint_rate_hz * speedup,
            link_timeout_s=max(floor, 3.0 / speedup),
            setup_timeout_s=setup_timeout_s,
            land_timeout_s=max(2.0, (3.0 * descent_sim_s + LAND_MARGIN_S) / speedup),
            takeoff_timeout_s=max(floor, (3.0 * descent_sim_s + LAND_MARGIN_S) / speedup),
            rejoin_grace_s=max(floor, 10.0 / speedup),
            stream_stale_s=max(floor, 3.0 / speedup),
        )

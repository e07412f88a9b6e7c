"""Configuration of a mock fleet: everything a test or the CLI can choose."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from sitl_mock.faults import FaultSchedule
    from swarmctl.mission import Mission

AUTOPILOTS = ("px4", "ardupilot")
#: simulated seconds a cold ArduCopter SITL needs before its EKF has a position (measured,
#: on the ArduCopter SITL binary, issue 8)
EKF_COLD_START_S = 40.0


@dataclass
class MockConfig:
    """How many vehicles, which flavour, where they talk and how fast simulated time runs.

    Attributes:
        count: number of vehicles (ignored when ``mission`` has a fleet: one per fleet entry).
        autopilot: ``"px4"`` or ``"ardupilot"``.
        mission: a loaded ``swarmctl.mission.Mission`` (walls, starts, origin, battery) or None
            for open space.
        speedup: simulated seconds per wall second; every rate and timeout is simulated time.
        base_port: vehicle i sends to udp 127.0.0.1:(base_port + i); 0 picks free ports.
        network: ``"udp:HOST:PORT"`` puts all vehicles on one socket talking to one endpoint.
        faults: a faults description for ``sitl_mock.faults`` (owned by the faults engineer).
        signing_key: 32-byte MAVLink 2 signing key; vehicles then sign all they send and refuse
            anything not correctly signed.
        log_path: JSON-lines file for the mock's own log (refusals, faults, events) or None.
        tick_hz: physics ticks per wall second; telemetry rates are capped at this rate.
        ekf_align_s: ArduPilot flavour: simulated seconds after boot before the EKF has a position
            (EKF_STATUS_REPORT without POS_HORIZ_ABS, CONST_POS_MODE set, NAV_TAKEOFF refused).
            The real ArduCopter SITL takes about 40 s from a cold start (``EKF_COLD_START_S``,
            the ``sitl-mock`` default); in-process fleets default to 5 s to keep flights short.
        heartbeat_hz: HEARTBEAT rate in simulated Hz (1.0 = the real autopilots); lower it so
            heartbeats are as slow in wall time as the real 1 Hz at a high speedup.
        gcs_base_port: when set, vehicle i also listens on udp HOST:(gcs_base_port + i) (0 =
            free ports) as its second MAVLink link, with its own stream rates: PX4 SITL's
            ground-station port (18570+i, normal mode) or ArduPilot's second serial port.
        cell_size_m: grid cell edge used without a mission (open space).
        host: address vehicles send to in per-vehicle mode.
    """

    count: int = 1
    autopilot: str = "px4"
    mission: Mission | None = None
    speedup: float = 1.0
    base_port: int = 14540
    network: str | None = None
    faults: str | Path | FaultSchedule | None = None
    signing_key: bytes | None = None
    log_path: str | Path | None = None
    tick_hz: float = 50.0
    ekf_align_s: float = 5.0
    cell_size_m: float = 2.0
    host: str = "127.0.0.1"
    heartbeat_hz: float = 1.0
    gcs_base_port: int | None = None

    def __post_init__(self) -> None:
        if self.autopilot not in AUTOPILOTS:
            raise ValueError(f"autopilot must be one of {AUTOPILOTS}, got {self.autopilot!r}")
        if self.count < 1 and self.mission is None:
            raise ValueError(f"count must be at least 1, got {self.count}")
        if self.speedup <= 0:
            raise ValueError(f"speedup must be positive, got {self.speedup}")
        if self.tick_hz <= 0:
            raise ValueError(f"tick_hz must be positive, got {self.tick_hz}")
        if not self.heartbeat_hz > 0:
            raise ValueError(f"heartbeat_hz must be positive, got {self.heartbeat_hz}")
        if not self.ekf_align_s >= 0:
            raise ValueError(f"ekf_align_s must be 0 or more, got {self.ekf_align_s}")
        if self.signing_key is not None and len(self.signing_key) != 32:
            raise ValueError("signing key must be 32 bytes")

"""The typed state the behaviour modules of a mock vehicle share: what it flies now
(``Guidance``), the last offboard setpoint (``OffboardSetpoint``) and the auto-disarm timer
(``GroundTimer``).

They are plain records owned by ``Vehicle`` and changed by ``commands``, ``failsafes``,
``mission_exec`` and ``motion``, so those modules need nothing private of the vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from sitl_mock.kinematics import Target

RtlPhase = Literal["climb", "return", "land"]


@dataclass
class Guidance:
    """What the vehicle flies now and where it is in its current behaviour.

    ``target`` None: nothing to fly (disarmed, out, just rebooted). ``taking_off`` is set while
    a takeoff climb is unfinished (LANDED_STATE_TAKEOFF); ``touchdown`` once a descent has met
    the ground (a mission LAND item is then complete); ``wp_hold_until`` is the simulated time
    a mission waypoint's hold (param1) ends.
    """

    target: Target | None = None
    taking_off: bool = False
    rtl_phase: RtlPhase | None = None
    touchdown: bool = False
    wp_hold_until: float | None = None

    def reset_phase(self) -> None:
        """A new behaviour starts: no takeoff, RTL leg or touchdown carried over."""
        self.taking_off = False
        self.rtl_phase = None
        self.touchdown = False


@dataclass
class OffboardSetpoint:
    """The last SET_POSITION_TARGET_LOCAL_NED a client streamed, and when (simulated s), for
    the offboard-loss failsafe and PX4's "setpoint before OFFBOARD" rule."""

    target: Target | None = None
    t_s: float = -math.inf
    velocity_zeroed: bool = False  # ArduPilot's guided timeout already acted on it

    def take(self, target: Target, t_s: float) -> None:
        self.target = target
        self.t_s = t_s
        self.velocity_zeroed = False

    def silent_s(self, t_s: float) -> float:
        """Simulated seconds since the last setpoint (infinite before the first)."""
        return t_s - self.t_s

    def clear(self) -> None:
        self.target = None
        self.t_s = -math.inf
        self.velocity_zeroed = False


@dataclass
class GroundTimer:
    """Armed time on the ground, for auto-disarm: after landing (``flown``) or without a
    takeoff the autopilots disarm after their own delays (``failsafes``)."""

    flown: bool = False
    ground_s: float = 0.0

    def reset(self) -> None:
        self.flown = False
        self.ground_s = 0.0

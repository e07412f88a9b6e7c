"""Velocity feed-forward along a move between cell centres, tapered to zero at the target.

The autopilot (PX4, ArduPilot, the mock) adds a setpoint's velocity to the output of its position
loop. A constant feed-forward therefore settles past the target (about 1 m at 2 m/s on the mock,
where the first quickstart flight crashed). Tapering it linearly with the distance still to go
along the move, ``speed_mps * clamp(remaining_m / taper_m, 0, 1)``, makes it zero at the centre
and past it, so the position loop alone holds the cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Default taper distance. The mock's position loop already flies the fastest profile that can
#: stop in time, so any feed-forward near the target adds overshoot: on the quickstart mission
#: (2 m cells) a 12-16 m taper overshoots by up to 0.34 m, 24 m by up to 0.23 m, position only
#: by 0.08 m (``benchmarks/bench_feedforward.py``, docs/fly.md "Feed-forward"). 32 m keeps a
#: margin inside the 0.3 m arrival tolerance (tests/fly/test_fly_embedded.py checks it on a
#: flown mission, both flavours).
DEFAULT_TAPER_M = 32.0


@dataclass(frozen=True)
class FeedForward:
    """How the feed-forward of one move is shaped.

    Attributes:
        speed_mps: magnitude while at least ``taper_m`` remains (the mission's flight speed).
        taper_m: remaining distance along the move over which it falls linearly to zero (m).
    """

    speed_mps: float
    taper_m: float = DEFAULT_TAPER_M

    def __post_init__(self) -> None:
        if self.taper_m <= 0:
            raise ValueError(f"feed-forward taper must be positive, got {self.taper_m} m")

    def velocity(
        self,
        start_ne: tuple[float, float],
        target_ne: tuple[float, float],
        position_ne: tuple[float, float],
    ) -> tuple[float, float, float]:
        """NED velocity (m/s) along ``start -> target`` for a vehicle at ``position``.

        Zero for a move of zero length, at the target centre and anywhere past it.
        """
        dn, de = target_ne[0] - start_ne[0], target_ne[1] - start_ne[1]
        length = math.hypot(dn, de)
        if length < 1e-9:
            return (0.0, 0.0, 0.0)
        un, ue = dn / length, de / length
        remaining = (target_ne[0] - position_ne[0]) * un + (target_ne[1] - position_ne[1]) * ue
        magnitude = self.speed_mps * min(max(remaining / self.taper_m, 0.0), 1.0)
        return (magnitude * un, magnitude * ue, 0.0)

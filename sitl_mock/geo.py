"""Flat-earth conversion between a local NED offset and latitude/longitude around an origin.

Good to centimetres over the few hundred metres of a tunnel mission; the mock's GPS and the
mission items in global frames both use it.
"""

from __future__ import annotations

import math

EARTH_RADIUS_M = 6378137.0
_M_PER_DEG = math.pi / 180.0 * EARTH_RADIUS_M
#: used when a mission has no origin (PX4 SITL's default home)
DEFAULT_ORIGIN = (47.397742, 8.545594, 488.0)


def offset_to_global(
    origin: tuple[float, float, float], north_m: float, east_m: float, up_m: float
) -> tuple[float, float, float]:
    """(lat_deg, lon_deg, alt_m) of a point north/east/up of ``origin``."""
    lat0, lon0, alt0 = origin
    return (
        lat0 + north_m / _M_PER_DEG,
        lon0 + east_m / (_M_PER_DEG * math.cos(math.radians(lat0))),
        alt0 + up_m,
    )


def global_to_offset(
    origin: tuple[float, float, float], lat_deg: float, lon_deg: float
) -> tuple[float, float]:
    """(north_m, east_m) of a latitude/longitude relative to ``origin``."""
    lat0, lon0, _ = origin
    return (
        (lat_deg - lat0) * _M_PER_DEG,
        (lon_deg - lon0) * _M_PER_DEG * math.cos(math.radians(lat0)),
    )

"""The PARAM protocol's store: typed values, index order, and the flavour's wire encoding.

PX4 sends integer parameters bytewise (the int32's bits in the float field); ArduPilot casts
them to float. MAVSDK picks the encoding from AUTOPILOT_VERSION capabilities, so both are real.
"""

from __future__ import annotations

import struct

from pymavlink.dialects.v20 import ardupilotmega as mavlink

INT32 = mavlink.MAV_PARAM_TYPE_INT32
REAL32 = mavlink.MAV_PARAM_TYPE_REAL32
_I = struct.Struct("<i")
_F = struct.Struct("<f")
_INT32_MIN, _INT32_MAX = -(2**31), 2**31 - 1


class ParamStore:
    """Named parameters in a fixed order; integers stay integers."""

    def __init__(self, values: dict[str, float], int_names: frozenset[str], c_cast: bool) -> None:
        self._names = list(values)
        self._index = {n: i for i, n in enumerate(self._names)}
        self._int = int_names
        self._c_cast = c_cast
        self._values: dict[str, float] = {
            n: (int(v) if n in int_names else float(v)) for n, v in values.items()
        }

    def __len__(self) -> int:
        return len(self._names)

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def __contains__(self, name: str) -> bool:
        return name in self._values

    def set(self, name: str, value: float) -> None:
        """Set a known parameter to a finite value; integers are rounded and kept within
        int32, as ArduPilot's ``AP_Param::set_float`` constrains to the type's range (PX4's
        bytewise integers are always within it)."""
        if name in self._int:
            self._values[name] = min(max(int(round(value)), _INT32_MIN), _INT32_MAX)
        else:
            self._values[name] = float(value)

    def name_at(self, index: int) -> str | None:
        return self._names[index] if 0 <= index < len(self._names) else None

    def index_of(self, name: str) -> int:
        return self._index[name]

    def param_type(self, name: str) -> int:
        return INT32 if name in self._int else REAL32

    def wire_value(self, name: str) -> float:
        """The float that goes into PARAM_VALUE.param_value for this parameter."""
        v = self._values[name]
        if name in self._int and not self._c_cast:
            return _F.unpack(_I.pack(int(v)))[0]
        return float(v)

    def from_wire(self, name: str, value: float, param_type: int) -> float | None:
        """Decode a PARAM_SET value sent with ``param_type`` in this flavour's encoding; None
        when the flavour ignores the set.

        ArduPilot takes the float and converts it to the parameter's own type, whatever
        ``param_type`` says (``GCS_MAVLINK::handle_param_set``). PX4 ignores a set whose type
        is not the parameter's ("param types mismatch") and copies the 4 bytes otherwise
        (``MavlinkParametersManager::handle_message``, ``param_set(param, &set.param_value)``).
        """
        if self._c_cast:
            return float(value)
        is_int = name in self._int
        if param_type != (INT32 if is_int else REAL32):
            return None
        if is_int:
            return float(_I.unpack(_F.pack(value))[0])
        return float(value)

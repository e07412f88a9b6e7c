"""MAVLink 2 signing for the vehicles: frame splitting and the incoming guard.

Key files are read by ``swarmctl.wire.signing.load_key`` and the signing clock is its
``signing_timestamp``: the mock and the controller accept the same key files.

The guard checks each frame before it is decoded: MAVLink 1 frames, unsigned frames, frames
whose signature does not match the key and frames whose timestamp is not newer than the last
one of the same (link id, system, component) stream are refused, with the reason. MAVLink 1 is
refused because it cannot carry a signature (the downgrade attack of CVE-2020-10283).
"""

from __future__ import annotations

import hashlib
import struct

from swarmctl.wire.signing import signing_timestamp

_V1, _V2 = 0xFE, 0xFD
_SIGNED = 0x01
_SIG_LEN = 13
#: a new stream may start at most this far (10 µs units) behind our clock: pymavlink's rule
_NEW_STREAM_WINDOW = 6000 * 1000
_TS = struct.Struct("<IH")

MAVLINK1, UNSIGNED, BAD_SIGNATURE, REPLAY = "mavlink1", "unsigned", "bad_signature", "replay"


def split_frames(data: bytes) -> list[bytes]:
    """Cut a datagram into whole MAVLink 1/2 frames, skipping bytes that start no frame."""
    out: list[bytes] = []
    i, n = 0, len(data)
    while i < n:
        magic = data[i]
        if magic == _V2 and i + 10 <= n:
            end = i + 12 + data[i + 1] + (_SIG_LEN if data[i + 2] & _SIGNED else 0)
        elif magic == _V1 and i + 6 <= n:
            end = i + 8 + data[i + 1]
        else:
            i += 1
            continue
        if end > n:
            break
        out.append(data[i:end])
        i = end
    return out


def is_signed_v2(frame: bytes) -> bool:
    return frame[0] == _V2 and bool(frame[2] & _SIGNED)


class SigningGuard:
    """Refuses incoming frames that are not correctly signed with ``key`` (see module doc)."""

    def __init__(self, key: bytes) -> None:
        self._key = key
        self._streams: dict[tuple[int, int, int], int] = {}

    def check(self, frame: bytes) -> str | None:
        """None when the frame is acceptable, else the refusal reason."""
        if frame[0] != _V2:
            return MAVLINK1
        if not frame[2] & _SIGNED:
            return UNSIGNED
        link_id = frame[-13]
        lo, hi = _TS.unpack_from(frame, len(frame) - 12)
        stamp = lo | (hi << 32)
        if hashlib.sha256(self._key + frame[:-6]).digest()[:6] != frame[-6:]:
            return BAD_SIGNATURE
        key = (link_id, frame[5], frame[6])
        last = self._streams.get(key)
        if last is None:
            if stamp + _NEW_STREAM_WINDOW < signing_timestamp():
                return REPLAY
        elif stamp <= last:
            return REPLAY
        self._streams[key] = stamp
        return None

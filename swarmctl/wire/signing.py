"""MAVLink 2 message signing, the one implementation the controller and the mock share: load
the key, configure a pymavlink encoder/parser, and check raw frames with a reason.

We sign everything we send. With ``require`` set, incoming packets that are unsigned (MAVLink 1
included: the downgrade of CVE-2020-10283) or badly signed are refused; pymavlink reports them as
"Invalid signature" and the link counts them. ``SigningGuard`` checks a raw frame before it is
decoded and says why it is refused (the mock's vehicles count refusals by reason).
"""

from __future__ import annotations

import hashlib
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.errors import UserError

KEY_BYTES = 32
#: signing timestamps count 10 µs units since 2015-01-01 00:00 UTC (MAVLink 2 spec)
_EPOCH_2015_S = 1420070400
_V2 = 0xFD
_INCOMPAT_SIGNED = 0x01
#: a new stream may start at most this far (10 µs units) behind our clock: pymavlink's rule
_NEW_STREAM_WINDOW = 6000 * 1000
_TIMESTAMP = struct.Struct("<IH")  # the 48-bit timestamp after the link id

MAVLINK1, UNSIGNED, BAD_SIGNATURE, REPLAY = "mavlink1", "unsigned", "bad_signature", "replay"


@dataclass(frozen=True)
class SigningConfig:
    """A 32-byte secret key; ``require`` refuses unsigned or badly signed incoming packets."""

    key: bytes
    require: bool = False
    link_id: int = 0

    def __post_init__(self) -> None:
        if len(self.key) != KEY_BYTES:
            raise ValueError(f"signing key must be {KEY_BYTES} bytes, got {len(self.key)}")


def load_key(path: str | Path) -> bytes:
    """Read a key file: 32 raw bytes, or 64 hex characters (surrounding whitespace ignored).

    Raises:
        UserError: missing file or wrong content, naming the file.
    """
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise UserError(f"{path}: cannot read signing key: {exc.strerror or exc}") from None
    if len(data) == KEY_BYTES:
        return data
    text = data.strip()
    if len(text) == 2 * KEY_BYTES:
        try:
            return bytes.fromhex(text.decode("ascii"))
        except (UnicodeDecodeError, ValueError):
            pass
    raise UserError(
        f"{path}: signing key must be {KEY_BYTES} raw bytes or {2 * KEY_BYTES} hex characters "
        f"(file has {len(data)} bytes)"
    )


def signing_timestamp(t_unix_s: float | None = None) -> int:
    """The MAVLink signing timestamp for a Unix time (now if None)."""
    now = time.time() if t_unix_s is None else t_unix_s
    return int((now - _EPOCH_2015_S) * 100_000)


def configure(mav: mavlink.MAVLink, config: SigningConfig) -> None:
    """Make ``mav`` sign what it packs and check what it parses, per ``config``."""
    mav.signing.secret_key = config.key
    mav.signing.link_id = config.link_id
    mav.signing.sign_outgoing = True
    mav.signing.timestamp = signing_timestamp()
    mav.signing.allow_unsigned_callback = _refuse if config.require else _accept
    mav.check_signature = _signature_first(mav, config.key)  # type: ignore[method-assign]


def _signature_first(mav: mavlink.MAVLink, key: bytes) -> Callable[[bytearray, int, int], bool]:
    """pymavlink's ``check_signature`` stores a frame's timestamp as its stream's newest before
    it compares the signature, so one forged frame with a far-future timestamp would make every
    genuine frame of that stream "old" (a denial of service). Compare the signature first and
    let only correctly signed frames reach pymavlink's timestamp rules."""
    timestamp_rules = mav.check_signature

    def check(msgbuf: bytearray, src_system: int, src_component: int) -> bool:
        if len(msgbuf) < 13 or _signature(key, msgbuf) != msgbuf[-6:]:
            return False
        return timestamp_rules(msgbuf, src_system, src_component)

    return check


def _signature(key: bytes, frame: bytes | bytearray) -> bytes:
    """The MAVLink 2 signature: SHA-256 of key + frame up to the timestamp's end, 6 bytes."""
    return hashlib.sha256(key + bytes(frame[:-6])).digest()[:6]


def _refuse(_mav: mavlink.MAVLink, _msg_id: int) -> bool:
    return False


def _accept(_mav: mavlink.MAVLink, _msg_id: int) -> bool:
    return True


class SigningGuard:
    """Refuses raw incoming frames that are not correctly signed with ``key``, with the reason:
    MAVLink 1 (cannot be signed), unsigned, a signature that does not match the key
    (SHA-256 of key + frame up to the timestamp, first 6 bytes: MAVLink 2 signing spec), or a
    timestamp not newer than the last one of its (link id, system, component) stream, or a
    new stream more than 60 s behind our clock (replay).

    The signature is checked before the stream's timestamp is stored, so a forged frame cannot
    move a stream's clock ahead (pymavlink stores a new stream's timestamp first).
    """

    def __init__(self, key: bytes) -> None:
        if len(key) != KEY_BYTES:
            raise ValueError(f"signing key must be {KEY_BYTES} bytes, got {len(key)}")
        self._key = key
        self._streams: dict[tuple[int, int, int], int] = {}

    def check(self, frame: bytes) -> str | None:
        """None when the frame is acceptable, else the refusal reason."""
        if not frame or frame[0] != _V2:
            return MAVLINK1
        if len(frame) < 3 or not frame[2] & _INCOMPAT_SIGNED:
            return UNSIGNED
        if len(frame) < 12 + 13:
            return BAD_SIGNATURE
        link_id = frame[-13]
        lo, hi = _TIMESTAMP.unpack_from(frame, len(frame) - 12)
        stamp = lo | (hi << 32)
        if _signature(self._key, frame) != frame[-6:]:
            return BAD_SIGNATURE
        stream = (link_id, frame[5], frame[6])
        last = self._streams.get(stream)
        if last is None:
            if stamp + _NEW_STREAM_WINDOW < signing_timestamp():
                return REPLAY
        elif stamp <= last:
            return REPLAY
        self._streams[stream] = stamp
        return None

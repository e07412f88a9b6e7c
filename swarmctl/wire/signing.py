"""MAVLink 2 message signing with pymavlink: load the key, configure encoder and parsers.

We sign everything we send. With ``require`` set, incoming packets that are unsigned (MAVLink 1
included: the downgrade of CVE-2020-10283) or badly signed are refused; pymavlink reports them as
"Invalid signature" and the link counts them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.errors import UserError

KEY_BYTES = 32
#: signing timestamps count 10 µs units since 2015-01-01 00:00 UTC (MAVLink 2 spec)
_EPOCH_2015_S = 1420070400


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


def _refuse(_mav: mavlink.MAVLink, _msg_id: int) -> bool:
    return False


def _accept(_mav: mavlink.MAVLink, _msg_id: int) -> bool:
    return True

"""MAVLink connection strings, pymavlink style: one syntax for every transport.

``udpin:HOST:PORT`` listens and replies to whoever sent (``udp:`` is the same), ``udpout:HOST:PORT``
sends first, ``tcp:HOST:PORT`` is a client that reconnects, ``tcpin:HOST:PORT`` listens for
clients, and ``/dev/ttyUSB0[:BAUD]`` or ``serial:/dev/ttyACM0[:BAUD]`` is a serial port. A
``scheme://`` spelling (MAVSDK style) is accepted too. Port 0 on a listening endpoint picks a free
port (tests use it).
"""

from __future__ import annotations

from dataclasses import dataclass

from swarmctl.errors import UserError

DEFAULT_BAUD = 57600
_NETWORK_SCHEMES = {
    "udpin": "udpin",
    "udp": "udpin",
    "udpout": "udpout",
    "tcp": "tcp",
    "tcpin": "tcpin",
}
_HELP = (
    "expected udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT "
    "or serial:DEVICE[:BAUD]"
)


@dataclass(frozen=True)
class Endpoint:
    """A parsed connection string; ``text`` is what the user wrote (for messages)."""

    scheme: str  # udpin, udpout, tcp, tcpin, serial
    text: str
    host: str = ""
    port: int = 0
    device: str = ""
    baud: int = DEFAULT_BAUD

    @property
    def listens(self) -> bool:
        """True when the peer must send first (we learn its address from what it sends)."""
        return self.scheme in ("udpin", "tcpin")


def parse_endpoint(text: str) -> Endpoint:
    """Parse a connection string.

    Raises:
        UserError: the string is not a connection string; the message names it.
    """
    raw = text.strip()
    if raw.startswith("/dev/") or raw.lower().startswith("com"):
        return _serial(raw, raw)
    scheme, sep, rest = raw.partition(":")
    scheme = scheme.lower()
    if not sep:
        raise UserError(f"bad MAVLink endpoint '{text}': {_HELP}")
    rest = rest.removeprefix("//")
    if scheme == "serial":
        return _serial(rest, text)
    if scheme not in _NETWORK_SCHEMES:
        raise UserError(f"bad MAVLink endpoint '{text}': unknown scheme '{scheme}'; {_HELP}")
    host, sep, port_text = rest.rpartition(":")
    if not sep or not port_text.isdigit() or not 0 <= int(port_text) <= 65535:
        raise UserError(f"bad MAVLink endpoint '{text}': needs HOST:PORT with a port 0-65535")
    host = host.strip("[]") or "0.0.0.0"
    kind = _NETWORK_SCHEMES[scheme]
    if int(port_text) == 0 and kind in ("udpout", "tcp"):
        raise UserError(f"bad MAVLink endpoint '{text}': port 0 only makes sense for a listener")
    return Endpoint(kind, text, host=host, port=int(port_text))


def _serial(rest: str, text: str) -> Endpoint:
    device, sep, baud_text = rest.rpartition(":")
    if not sep:
        device, baud_text = rest, str(DEFAULT_BAUD)
    if not device or not baud_text.isdigit() or int(baud_text) <= 0:
        raise UserError(
            f"bad MAVLink endpoint '{text}': serial needs DEVICE[:BAUD] with a positive baud"
        )
    return Endpoint("serial", text, device=device, baud=int(baud_text))

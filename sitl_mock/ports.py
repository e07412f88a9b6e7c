"""Choosing free UDP ports on this machine, for mock vehicles started without fixed ports."""

from __future__ import annotations

import socket


def free_udp_ports(host: str, count: int) -> list[int]:
    """``count`` distinct UDP ports free on ``host`` right now (held open while choosing)."""
    socks = []
    try:
        for _ in range(count):
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.bind((host, 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def free_udp_port_block(count: int, host: str = "127.0.0.1", attempts: int = 100) -> int:
    """A base port with ``count`` consecutive UDP ports free on ``host`` (for ``--base-port``,
    which numbers vehicles ``base + i`` like PX4 SITL instances)."""
    for _ in range(attempts):
        (base,) = free_udp_ports(host, 1)
        if base + count > 65535:
            continue
        socks = []
        try:
            for i in range(count):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                socks.append(s)
                s.bind((host, base + i))
            return base
        except OSError:
            continue
        finally:
            for s in socks:
                s.close()
    raise RuntimeError(f"no block of {count} free UDP ports on {host}")

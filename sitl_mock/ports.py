"""Choosing free ports on this machine, for mock vehicles started without fixed ports.

A chosen port is free when chosen, not when used: another process choosing at the same moment
can be handed the same number. Where several runs share the machine (parallel test workers),
each sets ``SITL_MOCK_PORT_RANGE`` (``LO-HI``) to a range of its own below the kernel's
ephemeral ports: what one chooses there no other run chooses, and no socket bound to port 0
can take it (nor can a TCP client connect to itself through it).
"""

from __future__ import annotations

import os
import random
import socket

PORT_RANGE_ENV = "SITL_MOCK_PORT_RANGE"
#: not the module-level generator: code that seeds ``random`` (for its own determinism) would
#: make every run choose the same ports in the same order
_RNG = random.SystemRandom()


def _port_range() -> tuple[int, int] | None:
    text = os.environ.get(PORT_RANGE_ENV)
    if not text:
        return None
    lo, _, hi = text.partition("-")
    return int(lo), int(hi)


def _bind_free(kind: int, host: str, count: int) -> list[socket.socket]:
    """``count`` sockets bound to distinct free ports (the caller closes them)."""
    socks: list[socket.socket] = []
    span = _port_range()
    try:
        if span is None:
            for _ in range(count):
                s = socket.socket(socket.AF_INET, kind)
                s.bind((host, 0))
                socks.append(s)
            return socks
        for port in _RNG.sample(range(*span), span[1] - span[0]):
            s = socket.socket(socket.AF_INET, kind)
            try:
                s.bind((host, port))
            except OSError:
                s.close()
                continue
            socks.append(s)
            if len(socks) == count:
                return socks
        raise RuntimeError(f"no {count} free ports in {PORT_RANGE_ENV}={span[0]}-{span[1]}")
    except BaseException:
        for s in socks:
            s.close()
        raise


def free_udp_ports(host: str, count: int) -> list[int]:
    """``count`` distinct UDP ports free on ``host`` right now (held open while choosing)."""
    socks = _bind_free(socket.SOCK_DGRAM, host, count)
    try:
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def free_udp_port(host: str = "127.0.0.1") -> int:
    """One UDP port free on ``host`` right now."""
    return free_udp_ports(host, 1)[0]


def free_tcp_port(host: str = "127.0.0.1") -> int:
    """A TCP port nobody listens on right now."""
    (s,) = _bind_free(socket.SOCK_STREAM, host, 1)
    with s:
        return s.getsockname()[1]


def free_udp_port_block(count: int, host: str = "127.0.0.1", attempts: int = 100) -> int:
    """A base port with ``count`` consecutive UDP ports free on ``host`` (for ``--base-port``,
    which numbers vehicles ``base + i`` like PX4 SITL instances)."""
    for _ in range(attempts):
        (base,) = free_udp_ports(host, 1)
        span = _port_range()
        if base + count > (span[1] if span else 65536):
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

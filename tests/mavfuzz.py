"""The byte-level mutations of a MAVLink frame that both fuzz tests send (the mock's,
tests/sitl_mock/test_fuzz.py, and the controller's ports, tests/fleet/test_fuzz_ports.py)."""

from __future__ import annotations

import random

BIT_FLIPS, BAD_CRC, WRONG_LENGTH, TRUNCATED, UNKNOWN_ID, GARBAGE = 1, 2, 3, 4, 6, 7


def mutated(rng: random.Random, buf: bytearray, mutation: int) -> bytearray:
    """``buf`` with ``mutation`` applied; any other number leaves it whole."""
    if mutation == BIT_FLIPS:
        for _ in range(rng.randrange(1, 5)):
            buf[rng.randrange(len(buf))] ^= 1 << rng.randrange(8)
    elif mutation == BAD_CRC:
        buf[-1] ^= 0xFF
    elif mutation == WRONG_LENGTH:
        buf[1] = rng.randrange(256)
    elif mutation == TRUNCATED:
        del buf[rng.randrange(1, len(buf)) :]
    elif mutation == UNKNOWN_ID:
        buf[7:10] = rng.randrange(2**24).to_bytes(3, "little")
    elif mutation == GARBAGE:
        buf = bytearray(rng.randrange(256) for _ in range(rng.randrange(1, 300)))
    return buf

"""Grid maps in the Moving AI Lab ``.map`` format (Sturtevant 2012), the benchmark standard.

A file is four header lines (``type octile``, ``height H``, ``width W``, ``map``) and then H rows
of W characters. Row 0 of the file is grid row 0 (the southmost row in swarmctl's frame; see
``swarmctl.grid``). Free characters: ``.`` ``G`` ``S``; blocked: ``@`` ``O`` ``T`` ``W`` (a UAV
cannot stop in a tree or over water in a tunnel, so both are walls here).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from swarmctl.errors import MapError

FREE_CHARS = frozenset(".GS")
BLOCKED_CHARS = frozenset("@OTW")


def _header_value(path: Path, lineno: int, line: str, key: str) -> str:
    """The value of a ``key value`` header line, or a MapError naming the line."""
    parts = line.split()
    if len(parts) != 2 or parts[0].lower() != key:
        raise MapError(f"{path}:{lineno}: expected '{key} <value>', got {line.strip()!r}")
    return parts[1]


def _positive_int(path: Path, lineno: int, text: str, key: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise MapError(f"{path}:{lineno}: {key} must be an integer, got {text!r}") from None
    if value <= 0:
        raise MapError(f"{path}:{lineno}: {key} must be positive, got {value}")
    return value


def load_movingai(path: str | Path) -> np.ndarray:
    """Read a ``.map`` file into a ``bool`` array (True = blocked).

    Raises:
        MapError: the file is missing or unreadable, or has a bad header, a row of the wrong
            length, an unknown character, too few or too many rows (message names ``path:line``).
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="ascii").splitlines()
    except FileNotFoundError:
        raise MapError(f"{path}: map file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MapError(f"{path}: cannot read map file ({exc})") from None
    if len(lines) < 4:
        raise MapError(
            f"{path}:{len(lines) + 1}: header incomplete (need type, height, width, map)"
        )
    map_type = _header_value(path, 1, lines[0], "type")
    if map_type != "octile":
        raise MapError(f"{path}:1: unsupported map type {map_type!r} (expected 'octile')")
    height = _positive_int(path, 2, _header_value(path, 2, lines[1], "height"), "height")
    width = _positive_int(path, 3, _header_value(path, 3, lines[2], "width"), "width")
    if lines[3].strip() != "map":
        raise MapError(f"{path}:4: expected 'map', got {lines[3].strip()!r}")
    rows = lines[4:]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) < height:
        raise MapError(f"{path}:{4 + len(rows) + 1}: too few rows: {len(rows)} of height {height}")
    if len(rows) > height:
        raise MapError(f"{path}:{4 + height + 1}: too many rows: {len(rows)} for height {height}")
    blocked = np.zeros((height, width), dtype=bool)
    for r, text in enumerate(rows):
        lineno = 5 + r
        text = text.rstrip("\r")
        if len(text) != width:
            raise MapError(f"{path}:{lineno}: row has {len(text)} characters, width is {width}")
        for c, ch in enumerate(text):
            if ch in BLOCKED_CHARS:
                blocked[r, c] = True
            elif ch not in FREE_CHARS:
                raise MapError(f"{path}:{lineno}: unknown map character {ch!r} at column {c + 1}")
    return blocked


def save_movingai(path: str | Path, blocked: np.ndarray) -> None:
    """Write ``blocked`` as a ``.map`` file (``@`` walls, ``.`` free); load gives it back."""
    blocked = np.asarray(blocked, dtype=bool)
    if blocked.ndim != 2 or 0 in blocked.shape:
        raise ValueError(f"a map must be a non-empty 2-D array, got shape {blocked.shape}")
    height, width = blocked.shape
    rows = ["".join("@" if b else "." for b in row) for row in blocked]
    text = f"type octile\nheight {height}\nwidth {width}\nmap\n" + "\n".join(rows) + "\n"
    Path(path).write_text(text, encoding="ascii")

"""Grid maps in the Moving AI Lab ``.map`` format (Sturtevant 2012), the benchmark standard.

A file is four header lines (``type octile``, ``height H``, ``width W``, ``map``) and then H rows
of W characters. Row 0 of the file is grid row 0 (the southmost row in swarmctl's frame; see
``swarmctl.wire.grid``). Free characters: ``.`` ``G`` ``S``; blocked: ``@`` ``O`` ``T`` ``W`` (a UAV
cannot stop in a tree or over water in a tunnel, so both are walls here).

Maps, loaded or generated, are at most ``MAX_SIDE_CELLS`` a side and ``MAX_CELLS`` in all
(``check_map_size``): a bad header or parameter must be refused before anything is allocated.
The loader reads the file a line at a time and never reads more of a row than its width allows,
so a file with endless rows is refused after a few bytes, not after filling the memory.
"""

from __future__ import annotations

from pathlib import Path
from typing import BinaryIO

import numpy as np

from swarmctl.errors import MapError

FREE_CHARS = frozenset(".GS")
BLOCKED_CHARS = frozenset("@OTW")

#: longest side of a map in cells: a 20 km road tunnel at 2 m cells
MAX_SIDE_CELLS = 10_000
#: most cells of a map: 1 MB as a bool grid, tens of MB for the planner's per-cell arrays
MAX_CELLS = 1_000_000
#: longest header line accepted (``height 10000`` needs 12 characters)
_HEADER_LINE_MAX = 256
#: bytes read at a time while checking that only blank lines follow the last row
_TAIL_CHUNK = 1 << 16

_BLOCKED_BYTES = np.frombuffer("".join(sorted(BLOCKED_CHARS)).encode("ascii"), dtype=np.uint8)
_FREE_BYTES = np.frombuffer("".join(sorted(FREE_CHARS)).encode("ascii"), dtype=np.uint8)


def check_map_size(rows: int, cols: int) -> str | None:
    """Why a ``rows`` x ``cols`` map is too large, or None when it is within the limits."""
    if max(rows, cols) > MAX_SIDE_CELLS:
        return f"{rows}x{cols} cells exceeds the limit of {MAX_SIDE_CELLS} cells a side"
    if rows * cols > MAX_CELLS:
        return f"{rows}x{cols} = {rows * cols} cells exceeds the limit of {MAX_CELLS} cells"
    return None


def _header_value(path: Path, lineno: int, line: str, key: str) -> str:
    """The value of a ``key value`` header line, or a MapError naming the line."""
    parts = line.split()
    if len(parts) != 2 or parts[0].lower() != key:
        raise MapError(f"{path}:{lineno}: expected '{key} <value>', got {_show(line.strip())}")
    return parts[1]


def _positive_int(path: Path, lineno: int, text: str, key: str) -> int:
    if not text.isdigit() and not (text[:1] == "-" and text[1:].isdigit()):
        raise MapError(f"{path}:{lineno}: {key} must be an integer, got {_show(text)}")
    if len(text) > 12:  # int() of thousands of digits is slow, and such a map is refused anyway
        raise MapError(f"{path}:{lineno}: {key} {text[:12]}... exceeds {MAX_SIDE_CELLS}")
    value = int(text)
    if value <= 0:
        raise MapError(f"{path}:{lineno}: {key} must be positive, got {value}")
    return value


def _show(text: str, limit: int = 40) -> str:
    """``repr`` of a piece of the file, shortened: an error stays one readable line."""
    return repr(text if len(text) <= limit else text[:limit] + "...")


def _header_line(path: Path, fh: BinaryIO, lineno: int) -> str | None:
    raw = fh.readline(_HEADER_LINE_MAX + 1)
    if not raw:
        return None
    if len(raw) > _HEADER_LINE_MAX:
        raise MapError(f"{path}:{lineno}: header line longer than {_HEADER_LINE_MAX} characters")
    return raw.decode("ascii", errors="replace")


def _row(path: Path, lineno: int, raw: bytes, width: int) -> np.ndarray:
    """One map row as blocked flags; a wrong length or an unknown character names its column."""
    text = raw.rstrip(b"\r\n")
    if len(text) != width:
        raise MapError(f"{path}:{lineno}: row has {len(text)} characters, width is {width}")
    codes = np.frombuffer(text, dtype=np.uint8)
    blocked = np.isin(codes, _BLOCKED_BYTES)
    unknown = ~(blocked | np.isin(codes, _FREE_BYTES))
    if unknown.any():
        c = int(np.argmax(unknown))
        ch = text[c : c + 1].decode("latin-1")
        raise MapError(f"{path}:{lineno}: unknown map character {ch!r} at column {c + 1}")
    return blocked


def _only_blank_lines_left(fh: BinaryIO) -> bool:
    """Whether the rest of the file is whitespace (read in chunks: memory stays bounded)."""
    while chunk := fh.read(_TAIL_CHUNK):
        if chunk.strip():
            return False
    return True


def load_movingai(path: str | Path) -> np.ndarray:
    """Read a ``.map`` file into a ``bool`` array (True = blocked).

    Raises:
        MapError: the file is missing or unreadable, or has a bad header, a size over the limits
            (``check_map_size``), a row of the wrong length, an unknown character, too few or
            too many rows (message names ``path:line``).
    """
    path = Path(path)
    if not path.is_file():
        problem = "not a regular file" if path.exists() else "map file not found"
        raise MapError(f"{path}: {problem}")
    try:
        with path.open("rb") as fh:
            return _read(path, fh)
    except OSError as exc:
        raise MapError(f"{path}: cannot read map file ({exc.strerror or exc})") from None


def _read(path: Path, fh: BinaryIO) -> np.ndarray:
    header: list[str] = []
    for lineno in range(1, 5):
        line = _header_line(path, fh, lineno)
        if line is None:
            raise MapError(f"{path}:{lineno}: header incomplete (need type, height, width, map)")
        header.append(line)
    map_type = _header_value(path, 1, header[0], "type")
    if map_type != "octile":
        raise MapError(f"{path}:1: unsupported map type {_show(map_type)} (expected 'octile')")
    height = _positive_int(path, 2, _header_value(path, 2, header[1], "height"), "height")
    width = _positive_int(path, 3, _header_value(path, 3, header[2], "width"), "width")
    too_large = check_map_size(height, width)
    if too_large:
        lineno = 3 if width > MAX_SIDE_CELLS and height <= MAX_SIDE_CELLS else 2
        raise MapError(f"{path}:{lineno}: map of {too_large}")
    if header[3].strip() != "map":
        raise MapError(f"{path}:4: expected 'map', got {_show(header[3].strip())}")
    blocked = np.zeros((height, width), dtype=bool)
    for r in range(height):
        lineno = 5 + r
        raw = fh.readline(width + 3)  # the row, "\r\n" and one byte more to see it is too long
        if not raw.rstrip(b"\r\n") and _only_blank_lines_left(fh):
            raise MapError(f"{path}:{lineno}: too few rows: {r} of height {height}")
        if len(raw) == width + 3 and not raw.endswith(b"\n"):
            raise MapError(
                f"{path}:{lineno}: row has more than {width + 2} characters, width is {width}"
            )
        blocked[r] = _row(path, lineno, raw, width)
    if not _only_blank_lines_left(fh):
        raise MapError(f"{path}:{4 + height + 1}: too many rows for height {height}")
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

from __future__ import annotations

import numpy as np
import pytest

from swarmctl.errors import MapError, UserError
from swarmctl.world import generate, load_movingai, save_movingai

HEADER = "type octile\nheight 3\nwidth 4\nmap\n"


def write(tmp_path, text: str):
    path = tmp_path / "m.map"
    path.write_text(text)
    return path


def test_round_trip_of_a_generated_map(tmp_path):
    blocked = generate("roadmap", 5, rows=30, cols=40)
    save_movingai(tmp_path / "r.map", blocked)
    loaded = load_movingai(tmp_path / "r.map")
    assert loaded.dtype == bool and loaded.shape == (30, 40)
    assert np.array_equal(loaded, blocked)


def test_file_row_zero_is_grid_row_zero_and_all_char_classes(tmp_path):
    path = write(tmp_path, HEADER + "@.GS\nOTW.\n....\n")
    b = load_movingai(path)
    assert b[0].tolist() == [True, False, False, False]
    assert b[1].tolist() == [True, True, True, False]
    assert not b[2].any()


def test_trailing_blank_lines_and_crlf_are_accepted(tmp_path):
    path = tmp_path / "m.map"
    path.write_bytes((HEADER + "....\n....\n....\n\n\n").replace("\n", "\r\n").encode())
    assert load_movingai(path).shape == (3, 4)


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("type grid\nheight 3\nwidth 4\nmap\n....\n....\n....\n", 1, "unsupported map type"),
        ("tipe octile\nheight 3\nwidth 4\nmap\n....\n....\n....\n", 1, "expected 'type"),
        ("type octile\nheight x\nwidth 4\nmap\n....\n....\n....\n", 2, "height must be an integer"),
        ("type octile\nheight 3\nwidth 0\nmap\n....\n....\n....\n", 3, "width must be positive"),
        ("type octile\nheight 3\nwidth 4\nmaps\n....\n....\n....\n", 4, "expected 'map'"),
        ("type octile\nheight 3\n", 3, "header incomplete"),
        (HEADER + "....\n...\n....\n", 6, "row has 3 characters, width is 4"),
        (HEADER + "....\n..x.\n....\n", 6, "unknown map character 'x' at column 3"),
        (HEADER + "....\n....\n", 7, "too few rows: 2 of height 3"),
        (HEADER + "....\n....\n....\n....\n", 8, "too many rows"),
    ],
)
def test_map_errors_name_file_line_and_problem(tmp_path, text, line, words):
    path = write(tmp_path, text)
    with pytest.raises(MapError) as info:
        load_movingai(path)
    assert isinstance(info.value, UserError)
    message = str(info.value)
    assert message.startswith(f"{path}:{line}: ")
    assert words in message


def test_missing_map_file_is_a_user_error(tmp_path):
    with pytest.raises(MapError, match="map file not found"):
        load_movingai(tmp_path / "nope.map")


def test_size_limits_are_checked_at_their_edges():
    from swarmctl.world.maps import MAX_CELLS, MAX_SIDE_CELLS, check_map_size

    assert check_map_size(MAX_SIDE_CELLS, MAX_CELLS // MAX_SIDE_CELLS) is None
    assert check_map_size(1000, 1000) is None
    assert "a side" in check_map_size(3, MAX_SIDE_CELLS + 1)
    assert f"exceeds the limit of {MAX_CELLS} cells" in check_map_size(1000, 1001)


def test_a_50_mb_row_is_refused_after_reading_a_few_bytes(tmp_path):
    import tracemalloc

    path = tmp_path / "wide.map"
    with path.open("wb") as fh:
        fh.write(HEADER.encode())
        for _ in range(50):
            fh.write(b"." * (1 << 20))
    tracemalloc.start()
    try:
        with pytest.raises(MapError, match=r"wide.map:5: row has more than 6 characters"):
            load_movingai(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1 << 20

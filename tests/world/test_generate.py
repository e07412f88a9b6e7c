from __future__ import annotations

import numpy as np
import pytest

from swarmctl.planning.paths import UNREACHABLE, distance_field
from swarmctl.world import generate
from swarmctl.world.generate import KINDS, TunnelParams

CASES = [
    ("maze", {}),
    ("maze", dict(rows=41, cols=45, corridor_cells=2, narrow_fraction=0.5, loop_fraction=0.2)),
    ("roadmap", {}),
    ("roadmap", dict(rows=50, cols=70, street_cells=1, closed_fraction=0.5)),
    ("tunnel", {}),
    ("tunnel", dict(length_cells=60, bore_cells=2, pillar_cells=3, vehicles=6)),
]


def one_component(blocked: np.ndarray) -> bool:
    free = ~blocked
    seed = tuple(int(x) for x in np.argwhere(free)[0])
    reach = distance_field(free, [seed]) != UNREACHABLE
    return bool(np.array_equal(reach, free))


@pytest.mark.parametrize(("kind", "params"), CASES)
def test_generated_maps_are_deterministic_walled_and_connected(kind, params):
    a = generate(kind, 7, **params)
    b = generate(kind, 7, **params)
    assert a.dtype == bool and np.array_equal(a, b)
    assert a[0].all() and a[-1].all() and a[:, 0].all() and a[:, -1].all()
    assert one_component(a)
    assert (~a).sum() > 0.2 * a.size


@pytest.mark.parametrize("kind", KINDS)
def test_different_seeds_give_different_maps(kind):
    maps = [generate(kind, seed) for seed in range(4)]
    assert len({m.tobytes() for m in maps}) == 4


def test_maze_parameters_change_the_structure():
    def dead_ends(b: np.ndarray) -> int:
        free = ~b
        n = free[:-2, 1:-1].astype(int) + free[2:, 1:-1] + free[1:-1, :-2] + free[1:-1, 2:]
        return int((free[1:-1, 1:-1] & (n == 1)).sum())

    winding = generate("maze", 1, rows=41, cols=41, dead_end_bias=0.0)
    bushy = generate("maze", 1, rows=41, cols=41, dead_end_bias=1.0)
    looped = generate("maze", 1, rows=41, cols=41, dead_end_bias=1.0, loop_fraction=0.5)
    assert dead_ends(bushy) > 2 * dead_ends(winding)
    assert dead_ends(looped) < dead_ends(bushy)
    perfect = (~bushy).sum()
    assert (~looped).sum() > perfect  # loops open extra wall cells


def _passage_widths(blocked: np.ndarray, corridor: int, wall: int) -> list[int]:
    """Open width (cells) of every wall strip between two neighbouring rooms, 0 if closed."""
    pitch = corridor + wall
    n_r, n_c = (blocked.shape[0] - wall) // pitch, (blocked.shape[1] - wall) // pitch
    out = []
    for i in range(n_r):
        for j in range(n_c):
            r, c = wall + i * pitch, wall + j * pitch
            if j + 1 < n_c:
                out.append(int((~blocked[r : r + corridor, c + corridor : c + pitch]).all(1).sum()))
            if i + 1 < n_r:
                out.append(int((~blocked[r + corridor : r + pitch, c : c + corridor]).all(0).sum()))
    return out


def test_narrow_passages_are_one_cell_wide():
    wide = generate("maze", 3, rows=41, cols=41, corridor_cells=2, narrow_fraction=0.0)
    narrow = generate("maze", 3, rows=41, cols=41, corridor_cells=2, narrow_fraction=1.0)
    assert (~narrow).sum() < (~wide).sum()
    rooms = 13 * 13  # (41 - 1) // 3 rooms a side; a perfect maze opens rooms - 1 passages
    wide_widths = _passage_widths(wide, 2, 1)
    narrow_widths = _passage_widths(narrow, 2, 1)
    assert set(wide_widths) == {0, 2} and wide_widths.count(2) == rooms - 1
    assert set(narrow_widths) == {0, 1} and narrow_widths.count(1) == rooms - 1


def test_tunnel_has_two_bores_cross_passages_and_vehicles():
    p = TunnelParams(
        length_cells=80, bore_cells=3, pillar_cells=4, cross_every_cells=20, vehicles=0
    )
    empty = generate("tunnel", 1, length_cells=80, vehicles=0)
    assert empty.shape == (p.rows, 80)
    pillar_rows = empty[1 + p.bore_cells : p.rows - 1 - p.bore_cells]
    open_columns = np.nonzero(~pillar_rows.any(axis=0))[0]
    inner = open_columns[(open_columns > p.portal_cells) & (open_columns < 80 - 1 - p.portal_cells)]
    assert len(inner) == 3 * p.cross_cells  # cross-passages at 3 places, 2 cells wide
    with_vehicles = generate("tunnel", 1, length_cells=80, vehicles=4)
    added = with_vehicles & ~empty
    assert 4 * 2 * 2 <= added.sum() <= 4 * 4 * 2  # 4 vehicles, 2..4 long, 2 high


def test_bad_kind_and_parameters_raise_value_errors():
    with pytest.raises(ValueError, match="unknown map kind 'cave'"):
        generate("cave", 1)
    with pytest.raises(ValueError, match="unknown maze parameter 'width'"):
        generate("maze", 1, width=10)
    with pytest.raises(ValueError, match="loop_fraction must be in"):
        generate("maze", 1, loop_fraction=2.0)
    with pytest.raises(ValueError, match="rows must be an integer"):
        generate("roadmap", 1, rows=40.5)


@pytest.mark.parametrize(
    ("kind", "params", "words"),
    [
        ("maze", dict(rows=100001, cols=100001), "100001x100001 cells exceeds the limit"),
        ("roadmap", dict(rows=2000, cols=2000), "4000000 cells exceeds the limit"),
        ("tunnel", dict(length_cells=10001), "12x10001 cells exceeds the limit"),
        ("tunnel", dict(vehicles=10**9), "vehicles and vehicle_length_cells must be <="),
    ],
)
def test_oversized_maps_are_refused_before_allocating(kind, params, words):
    with pytest.raises(ValueError, match=words):
        generate(kind, 1, **params)

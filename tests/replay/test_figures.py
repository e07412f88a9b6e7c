"""Figures are real images: PNG/GIF magic, not tiny, not one flat colour; endpoints match."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib import image as mpimg
from PIL import Image

from swarmctl.debrief import figures, flightlog
from swarmctl.debrief import summary as debrief
from tests.replay.flightgen import build_flight

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def brief(shared_flight):
    return debrief.build_debrief(flightlog.load_flight(shared_flight.folder))


def _assert_real_png(path, min_kb: int = 8):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert len(data) > min_kb * 1024
    pixels = mpimg.imread(path)
    assert pixels.reshape(-1, pixels.shape[-1]).std(axis=0).max() > 0.05  # not one colour


def test_map_and_coverage_pngs(tmp_path, brief):
    _assert_real_png(figures.map_png(brief, tmp_path / "map.png"))
    _assert_real_png(figures.coverage_png(brief, tmp_path / "coverage.png"))


def test_map_uses_the_paper_colours(tmp_path, brief):
    path = figures.map_png(brief, tmp_path / "map.png")
    rgb = (mpimg.imread(path)[..., :3] * 255).round().astype(int).reshape(-1, 3)
    colours = np.unique(rgb, axis=0)
    for name, want in (
        ("blocked", figures.BLOCKED_RGB),
        ("free", figures.FREE_RGB),
        ("frontier", figures.FRONTIER_RGB),
        ("unknown", figures.UNKNOWN_RGB),
        ("victim", (1.0, 0.0, 0.0)),
    ):
        want_8bit = np.array([round(v * 255) for v in want])
        assert (np.abs(colours - want_8bit).max(axis=1) <= 1).any(), name


def test_animation_gif_has_frames(tmp_path, brief):
    path = figures.animation_gif(
        brief, tmp_path / "flight.gif", figures.FigureParams(gif_frames=5, gif_dpi=50)
    )
    assert path.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    with Image.open(path) as im:
        assert im.n_frames == 5


def test_trajectory_endpoints_match_the_reports_final_cells(shared_flight, brief):
    assert brief.uavs and all(u.report_final_cell is not None for u in brief.uavs)
    for u in brief.uavs:
        row, col = brief.tracks[u.uav].grid_rc(brief.grid)[-1]
        assert (round(row), round(col)) == u.report_final_cell == shared_flight.final_cells[u.uav]


def test_cli_writes_figures_beside_the_records(tmp_path, replay_cli):
    flight = build_flight(tmp_path / "f")
    code, out, err = replay_cli(str(flight.folder))
    assert code == 0, err
    for name in ("debrief.md", "map.png", "coverage.png"):
        assert (flight.folder / name).is_file(), name
    _assert_real_png(flight.folder / "map.png")
    assert not (flight.folder / "flight.gif").exists()  # only with --animate

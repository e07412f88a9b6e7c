from __future__ import annotations

from swarmctl.bench.runs import suite_dir, suite_missions
from swarmctl.mission import load_mission


def test_paper_suite_is_bundled_with_the_package_and_loads():
    files = suite_missions("paper")
    assert [p.stem for p in files] == ["maze-1", "maze-2", "maze-3", "road-1", "road-2", "road-3"]
    assert all(p.is_relative_to(suite_dir()) for p in files)
    agents = [len(load_mission(p).fleet) for p in files]
    assert agents[:3] == [1, 1, 1] and all(n > 1 for n in agents[3:])

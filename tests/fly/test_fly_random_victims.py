"""A mission whose victims are drawn (``world.victims: {random: N}``) flies against the victims
of its seed: fly's truth and the embedded mock's world both come from ``load_mission``, and
bench's run with the same seed meets the same victims and makes the same decisions."""

from __future__ import annotations

from swarmctl.bench.simulate import run_mission
from swarmctl.cli import main
from swarmctl.mission import load_mission
from swarmctl.records import iter_events, read_events


def test_fly_finds_the_victims_drawn_from_the_mission_seed(quickstart_copy, tmp_path):
    path = quickstart_copy(name="drawn")
    path.write_text(
        path.read_text()
        .replace("victims: [[9, 33], [2, 20]]", "victims: {random: 2}")
        .replace("seed: 0}", "seed: 3}")
    )
    mission = load_mission(path)
    bench = run_mission(mission, stop_when="victims", keep_trace=True)
    assert bench.victim_cells == mission.world.victims
    assert bench.victim_cells != load_mission(path).with_planner(seed=4).world.victims
    logs = tmp_path / "logs"
    assert main(["fly", str(path), "--logs", str(logs), "--no-live"]) == 0
    (flight,) = list(logs.iterdir())
    events = read_events(flight / "events.jsonl")
    found = {tuple(e["cell"]) for e in iter_events(events, "victim_found")}
    assert found == set(mission.world.victims)
    decisions = [
        (e["step"], e["uav"], tuple(e["from"]), tuple(e["to"]))
        for e in iter_events(events, "decision")
    ]
    assert decisions == [(s, a, tuple(f), tuple(t)) for s, a, f, t in bench.trace]

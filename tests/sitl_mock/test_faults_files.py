"""Fault files: bundled examples load; every mistake is one line naming path:line and key."""

from __future__ import annotations

from pathlib import Path

import pytest

from sitl_mock.faults import Fault, FaultError, LinkShaper, faults_from_text, load_faults

FAULT_DIR = Path(__file__).resolve().parents[2] / "missions" / "faults"


@pytest.mark.parametrize("path", sorted(FAULT_DIR.glob("*.yaml")), ids=lambda p: p.name)
def test_bundled_fault_files_load(path):
    schedule = load_faults(path)
    assert schedule.faults
    assert all(f.where.startswith(f"{path}:") for f in schedule.faults)


def test_drill_covers_every_kind_with_its_times():
    schedule = load_faults(FAULT_DIR / "drill.yaml")
    by_kind = {f.kind: f for f in schedule.faults}
    assert set(by_kind) == {
        "packet_loss", "latency", "link_cut", "motor_failure", "battery_critical",
        "sensor_dropout", "gps_loss",
    }  # fmt: skip
    assert (by_kind["link_cut"].start_s, by_kind["link_cut"].end_s) == (30.0, 45.0)
    assert by_kind["latency"].vehicle is None and by_kind["latency"].latency_ms == 150.0
    assert by_kind["motor_failure"].instant and not by_kind["gps_loss"].instant
    assert by_kind["packet_loss"].where.endswith(":5: faults[0]")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("faults: [", "f.yaml:1: YAML syntax error"),
        ("", "f.yaml: empty fault file"),
        ("fault: []", "f.yaml:1: fault: unknown key"),
        ("seed: -1\nfaults: []", "f.yaml:1: seed: must not be negative"),
        ("seed: x\nfaults: []", "f.yaml:1: seed: expected int"),
        ("faults: {kind: link_cut}", "f.yaml:1: faults: must be a list"),
        ("faults:\n  - {vehicle: 1}", "f.yaml:2: faults[0].kind: missing"),
        ("faults:\n  - {kind: fire, vehicle: 1}", "f.yaml:2: faults[0].kind: unknown fault kind"),
        ("faults:\n  - {kind: link_cut}", "f.yaml:2: faults[0].vehicle: missing"),
        ("faults:\n  - {kind: latency, vehicle: 1}", "f.yaml:2: faults[0].ms: missing"),
        (
            "faults:\n  - kind: link_cut\n    vehicle: 1\n    percent: 5",
            "f.yaml:4: faults[0].percent: not a key of link_cut",
        ),
        (
            "faults:\n  - {kind: motor_failure, vehicle: 1, to_s: 5}",
            "f.yaml:2: faults[0].to_s: not a key of motor_failure",
        ),
        (
            "faults:\n  - {kind: link_cut, vehicle: 0}",
            "f.yaml:2: faults[0].vehicle: a system id 1..255 or 'all'",
        ),
        (
            "faults:\n  - {kind: link_cut, vehicle: 1, from_s: ten}",
            "f.yaml:2: faults[0].from_s: expected float",
        ),
        (
            "faults:\n  - {kind: link_cut, vehicle: 1, from_s: 9, to_s: 3}",
            "f.yaml:2: faults[0]: to_s: must be after the start",
        ),
        (
            "faults:\n  - {kind: packet_loss, vehicle: 1, percent: 120}",
            "f.yaml:2: faults[0]: percent: must be 0..100",
        ),
        (
            "faults:\n  - {kind: packet_loss, vehicle: 1, percent: 5, direction: up}",
            "f.yaml:2: faults[0]: direction: must be one of out, in, both",
        ),
        (
            "faults:\n  - {kind: gps_loss, vehicle: 1, at_s: 1, from_s: 2}",
            "f.yaml:2: faults[0]: give from_s or at_s, not both",
        ),
        (
            "faults:\n  - {kind: gps_loss, vehicle: 1, vehicle: 2}",
            "f.yaml:2: faults[0].vehicle: duplicate key",
        ),
    ],
)
def test_fault_file_errors_name_line_and_key(text, message):
    with pytest.raises(FaultError) as info:
        faults_from_text(text, "f.yaml")
    assert str(info.value).startswith(message)
    assert "\n" not in str(info.value)


def test_missing_fault_file_is_a_user_error(tmp_path):
    with pytest.raises(FaultError, match="nope.yaml: cannot read fault file"):
        load_faults(tmp_path / "nope.yaml")


def test_packet_loss_draws_are_seeded_and_near_the_percent():
    loss = Fault("packet_loss", vehicle=1, percent=20.0, direction="out")

    def drops(seed: int) -> list[bool]:
        shaper = LinkShaper(sysid=1, seed=seed, speedup=1.0)
        shaper.active.append(loss)
        return [not shaper.outgoing(b"x", 0.0) for _ in range(2000)]

    first = drops(0)
    assert first == drops(0)
    assert first != drops(1)
    assert 0.17 < sum(first) / len(first) < 0.23
    shaper = LinkShaper(sysid=1, seed=0, speedup=1.0)
    shaper.active.append(loss)
    assert all(shaper.incoming(b"x", 0.0) == [(0.0, b"x")] for _ in range(200))  # out only


def test_latency_is_simulated_time_divided_by_speedup():
    shaper = LinkShaper(sysid=1, seed=0, speedup=4.0)
    shaper.active.append(Fault("latency", vehicle=None, latency_ms=200.0, jitter_ms=40.0))
    delays = [shaper.outgoing(b"x", 0.0)[0][0] for _ in range(500)]
    assert all(0.040 <= d <= 0.060 for d in delays)
    assert 0.048 < sum(delays) / len(delays) < 0.052

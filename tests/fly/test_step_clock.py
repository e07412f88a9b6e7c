"""A joint step's limits are read on the vehicle's own clock (``flight/joint_step.py``): a SITL
that falls behind its speedup on a loaded machine is slow, not stuck."""

from __future__ import annotations

from types import SimpleNamespace

from swarmctl.flight import joint_step
from swarmctl.flight.joint_step import _StepClock

SPEEDUP = 5.0
LIMIT_S = 2.0  # wall seconds at the nominal speedup: 10 vehicle seconds


def _clock(monkeypatch, boot_s: float | None):
    """A step clock over a vehicle whose clock the test sets, and the wall time it reads."""
    wall = [100.0]
    monkeypatch.setattr(joint_step, "time", SimpleNamespace(monotonic=lambda: wall[0]))
    vehicle = SimpleNamespace(time_boot_s=boot_s)
    return _StepClock(SimpleNamespace(vehicle=vehicle), SPEEDUP), vehicle, wall


def test_a_vehicle_behind_its_speedup_is_not_past_the_limit(monkeypatch):
    clock, vehicle, wall = _clock(monkeypatch, boot_s=40.0)
    wall[0] += 3 * LIMIT_S  # three limits of wall time ...
    vehicle.time_boot_s += 9.0  # ... but only 9 of its 10 vehicle seconds (0.3 of 5x)
    assert not clock.past(LIMIT_S)
    vehicle.time_boot_s += 1.5
    assert clock.past(LIMIT_S)


def test_a_vehicle_whose_clock_stopped_is_past_the_limit_at_the_wall_backstop(monkeypatch):
    clock, _, wall = _clock(monkeypatch, boot_s=40.0)
    wall[0] += 4.9 * LIMIT_S
    assert not clock.past(LIMIT_S)
    wall[0] += 0.2 * LIMIT_S
    assert clock.past(LIMIT_S)


def test_without_a_vehicle_clock_the_limit_is_wall_time(monkeypatch):
    clock, vehicle, wall = _clock(monkeypatch, boot_s=None)
    wall[0] += 0.9 * LIMIT_S
    assert not clock.past(LIMIT_S)
    wall[0] += 0.2 * LIMIT_S
    assert clock.past(LIMIT_S)


def test_a_clock_that_went_back_is_a_reboot_and_wall_time_counts(monkeypatch):
    clock, vehicle, wall = _clock(monkeypatch, boot_s=40.0)
    vehicle.time_boot_s = 1.0  # rebooted
    wall[0] += 1.1 * LIMIT_S
    assert clock.past(LIMIT_S)

"""The tapered feed-forward: full speed far from the target, linear to zero at the centre."""

from __future__ import annotations

import math

import pytest

from swarmctl.flight.feedforward import FeedForward


def test_full_speed_beyond_the_taper_along_the_move():
    ff = FeedForward(speed_mps=2.0, taper_m=1.0)
    assert ff.velocity((0.0, 0.0), (0.0, 4.0), (0.0, 0.5)) == pytest.approx((0.0, 2.0, 0.0))
    vn, ve, vd = ff.velocity((0.0, 0.0), (2.0, 2.0), (0.0, 0.0))
    assert vn == pytest.approx(ve) and math.hypot(vn, ve) == pytest.approx(2.0) and vd == 0.0


def test_tapers_linearly_to_zero_at_the_centre_and_past_it():
    ff = FeedForward(speed_mps=2.0, taper_m=4.0)
    assert ff.velocity((0.0, 0.0), (0.0, 2.0), (0.0, 1.0)) == pytest.approx((0.0, 0.5, 0.0))
    assert ff.velocity((0.0, 0.0), (0.0, 2.0), (0.0, 2.0)) == (0.0, 0.0, 0.0)
    assert ff.velocity((0.0, 0.0), (0.0, 2.0), (0.3, 2.4)) == (0.0, 0.0, 0.0)
    # remaining distance is measured along the move, not to the point
    assert ff.velocity((0.0, 0.0), (0.0, 2.0), (0.5, 1.0)) == pytest.approx((0.0, 0.5, 0.0))


def test_a_hold_has_no_feed_forward_and_the_taper_must_be_positive():
    assert FeedForward(2.0, 4.0).velocity((1.0, 1.0), (1.0, 1.0), (0.0, 0.0)) == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="taper"):
        FeedForward(2.0, 0.0)

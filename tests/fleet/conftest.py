from __future__ import annotations

import pytest

from swarmctl.fleet import Link


@pytest.fixture
async def link():
    """A controller link listening on a free UDP port of 127.0.0.1."""
    async with Link("udpin:127.0.0.1:0") as lk:
        yield lk

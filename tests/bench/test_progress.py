from __future__ import annotations

import io

from swarmctl.bench.command import Progress


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_without_tty_prints_a_line_per_tenth():
    out = io.StringIO()
    progress = Progress(out)
    for done in range(1, 201):
        progress(done, 200)
    lines = out.getvalue().splitlines()
    assert len(lines) == 11
    assert lines[-1].startswith("bench: 100% (200/200 runs")
    assert "\r" not in out.getvalue()


def test_progress_on_tty_redraws_one_bar_and_ends_the_line():
    out = _Tty()
    progress = Progress(out, width=10)
    for done in range(1, 5):
        progress(done, 4)
    text = out.getvalue()
    assert text.count("\r") == 4 and text.endswith("\n") and text.count("\n") == 1
    assert "[##########] 100% 4/4 runs" in text

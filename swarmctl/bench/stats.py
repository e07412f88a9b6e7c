"""Mean and 95 % confidence interval of a metric over repeated runs.

A run that did not reach a metric (``None``) is excluded from the mean and not counted in
``runs``; it is never averaged in as the step limit. The interval is the two-sided Student-t
interval of the mean, so it stays honest for the paper's 20 runs.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy import stats as _scipy_stats


@dataclass(frozen=True)
class Summary:
    """A metric over runs.

    Attributes:
        mean: mean over the runs that reached the metric (None when none did).
        ci95: half-width of the 95 % t-interval of the mean (None with fewer than two values;
            0.0 when all values are equal).
        runs: how many runs reached the metric (contributed a value).
    """

    mean: float | None
    ci95: float | None
    runs: int

    def as_dict(self) -> dict[str, float | int | None]:
        return {"mean": self.mean, "ci95": self.ci95, "runs": self.runs}


def mean_ci95(samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Column-wise mean and 95 % t-interval half-width of ``samples`` (runs along axis 0);
    the half-width is 0 with a single run."""
    samples = np.asarray(samples, dtype=float)
    n = samples.shape[0]
    mean = samples.mean(axis=0)
    if n < 2:
        return mean, np.zeros_like(mean)
    half = _scipy_stats.t.ppf(0.975, n - 1) * samples.std(axis=0, ddof=1) / math.sqrt(n)
    return mean, half


def summarize(values: Iterable[float | int | bool | None]) -> Summary:
    """Mean and 95 % t-interval half-width of the values that are not None."""
    data = np.array([float(v) for v in values if v is not None], dtype=float)
    if data.size == 0:
        return Summary(None, None, 0)
    mean, half = mean_ci95(data)
    return Summary(float(mean), float(half) if data.size > 1 else None, int(data.size))

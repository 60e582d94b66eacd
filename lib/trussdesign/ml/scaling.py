"""Learning curves: nested training subsets, optimizer-step budgets and power-law fits of the
test error against the training-set size or the optimizer steps.

The error of a metric that is 1 at perfection (an R^2, an accuracy, a validity fraction) is
``1 - metric``; :func:`fit_power_law` fits ``error = a x^-b`` by least squares in log-log
space, the standard empirical form of a learning curve. A two-parameter power law has no
irreducible floor, so what it predicts beyond the measured range is an optimistic bound: the
error cannot fall faster than the fitted slope unless the method changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["nested_subset", "epochs_for_steps", "PowerLaw", "fit_power_law"]


def nested_subset(index, n: int, seed) -> np.ndarray:
    """``n`` records of ``index`` (sorted), the first ``n`` of one seeded permutation, so that
    for one ``seed`` the subsets of growing ``n`` are nested (each contains the smaller ones).

    Parameters
    ----------
    index : (N,) int array
        The pool (e.g. a training split).
    n : int
        How many to take, ``1 <= n <= N``.
    seed : int or sequence of int
        Entropy of the permutation.
    """
    index = np.asarray(index)
    if not 1 <= n <= len(index):
        raise ValueError(f"cannot take {n} records from a pool of {len(index)}")
    return np.sort(np.random.default_rng(seed).permutation(index)[:n])


def epochs_for_steps(steps: int, n: int, batch_size: int) -> int:
    """The fewest epochs over ``n`` records in batches of ``batch_size`` that make at least
    ``steps`` optimizer steps (the last batch of an epoch may be short)."""
    if steps < 1 or n < 1 or batch_size < 1:
        raise ValueError(f"steps, n and batch size must be positive: {steps}, {n}, {batch_size}")
    return math.ceil(steps / math.ceil(n / batch_size))


@dataclass(frozen=True)
class PowerLaw:
    """``error(x) = a x^-b`` fitted on ``x`` in ``[x_min, x_max]``; ``r2_log`` is the fit's
    R^2 in log-log space (1 for two points)."""

    a: float
    b: float
    x_min: float
    x_max: float
    r2_log: float

    def __call__(self, x) -> np.ndarray:
        return self.a * np.asarray(x, float) ** (-self.b)

    def metric(self, x) -> np.ndarray:
        """The metric ``1 - error`` the fit predicts at ``x``."""
        return 1.0 - self(x)

    def extrapolation(self, x) -> float:
        """How far ``x`` lies beyond the fitted range, in decades (0 inside it)."""
        x = float(x)
        if x > self.x_max:
            return math.log10(x / self.x_max)
        if x < self.x_min:
            return math.log10(self.x_min / x)
        return 0.0

    def to_dict(self) -> dict:
        return {"a": self.a, "b": self.b, "x_min": self.x_min, "x_max": self.x_max,
                "r2_log": self.r2_log}  # fmt: skip


def fit_power_law(x, error) -> PowerLaw:
    """Least-squares fit of ``log error = log a - b log x``.

    Parameters
    ----------
    x : (K,) array of positive numbers (training-set sizes, optimizer steps)
    error : (K,) array, ``1 - metric``; must be positive (a metric at or above 1 has no error
        to fit, a clear sign of a mislabelled metric) and finite

    Raises
    ------
    ValueError
        fewer than two distinct ``x``, or an error that is not positive and finite.
    """
    x, error = np.asarray(x, float), np.asarray(error, float)
    if x.shape != error.shape or x.ndim != 1:
        raise ValueError(f"x and error must be 1-D of one length, got {x.shape}, {error.shape}")
    if len(np.unique(x)) < 2 or (x <= 0).any():
        raise ValueError(f"need at least two distinct positive x, got {x.tolist()}")
    if not np.isfinite(error).all() or (error <= 0).any():
        raise ValueError(f"errors must be positive and finite, got {error.tolist()}")
    lx, le = np.log(x), np.log(error)
    slope, intercept = np.polyfit(lx, le, 1)
    fit = intercept + slope * lx
    ss = float(((le - le.mean()) ** 2).sum())
    r2 = 1.0 - float(((le - fit) ** 2).sum()) / ss if ss > 0 else 1.0
    return PowerLaw(float(np.exp(intercept)), float(-slope), float(x.min()), float(x.max()), r2)

"""Evaluation metrics of every model, on scikit-learn's implementations.

``r2`` per output column is :func:`sklearn.metrics.r2_score` (``multioutput="raw_values"``),
the overall R^2 its variance-weighted average ``1 - sum SS_res / sum SS_tot``; the F1 score of
bit vectors is :func:`sklearn.metrics.f1_score` over all bits.

"Overall R^2" has several readings when a paper does not define it (Deep-DRAM's does not);
:func:`regression_metrics` reports three, so each paper number can be compared with the one
it most likely is (the ledger says which):

``r2_overall``
    variance-weighted over the columns, in raw units (a column of large spread dominates);
``r2_uniform``
    the plain mean of the per-column values (every property counts alike);
``r2_flattened``
    R^2 of all entries flattened into one vector around one global mean, after scaling each
    column by ``scale`` (mean, std) when given (the "scaled targets" a training loop sees):
    the spread between the columns' means then counts as explained, so it is the largest.

Which reading a paper used can be tested where it states an overall R^2 together with an
overall MSE of the same predictions: under each reading of R^2 (:data:`R2_READINGS`) and of
the MSE's units (:data:`MSE_UNITS`) both are linear in the columns' mean squared errors
(:func:`reading_coefficients`), so :func:`reading_admits` asks whether any split of the error
among the columns gives the stated pair (and per-column R^2 the paper states beside it), and
:func:`mse_r2_ratio_bounds` the range MSE / (1 - R^2) can take. A stated pair no split gives
cannot come from that reading.
"""

from __future__ import annotations

import numpy as np
from sklearn.metrics import f1_score, mean_absolute_error, mean_squared_error, r2_score

__all__ = [
    "r2_columns",
    "regression_metrics",
    "mean_baseline_r2",
    "bit_f1",
    "R2_READINGS",
    "MSE_UNITS",
    "reading_coefficients",
    "mse_r2_ratio_bounds",
    "reading_admits",
]


def r2_columns(y, yhat) -> np.ndarray:
    """Coefficient of determination ``1 - SS_res / SS_tot`` per column: (n, k) -> (k,).

    A 1-D ``y`` gives one value (shape (1,)). A constant column scores 1 when predicted
    exactly and 0 otherwise (scikit-learn's convention).
    """
    y, yhat = np.asarray(y, float), np.asarray(yhat, float)
    return np.atleast_1d(r2_score(y, yhat, multioutput="raw_values"))


def regression_metrics(y, yhat, scale=None) -> dict:
    """Per-column ``r2``, ``mae`` and ``mse`` (lists) and the overall readings ``r2_overall``
    (variance-weighted), ``r2_uniform`` and ``r2_flattened`` (module docstring; ``scale``: the
    (mean, std) of each column, (k,) each, applied before flattening)."""
    y, yhat = np.asarray(y, float), np.asarray(yhat, float)
    ys, yhs = (y, yhat) if scale is None else ((a - scale[0]) / scale[1] for a in (y, yhat))
    return {
        "r2": r2_columns(y, yhat).tolist(),
        "r2_overall": float(r2_score(y, yhat, multioutput="variance_weighted")),
        "r2_uniform": float(r2_score(y, yhat, multioutput="uniform_average")),
        "r2_flattened": float(r2_score(np.ravel(ys), np.ravel(yhs))),
        "mae": np.atleast_1d(mean_absolute_error(y, yhat, multioutput="raw_values")).tolist(),
        "mse": np.atleast_1d(mean_squared_error(y, yhat, multioutput="raw_values")).tolist(),
    }


def mean_baseline_r2(y_train, y_test) -> list[float]:
    """Per-column R^2 on ``y_test`` of the trivial model that predicts the mean of
    ``y_train`` (:class:`sklearn.dummy.DummyRegressor`): the floor any trained model must
    beat. At most 0, and 0 only when the training and test means agree."""
    from sklearn.dummy import DummyRegressor

    y_train, y_test = np.asarray(y_train, float), np.asarray(y_test, float)
    dummy = DummyRegressor(strategy="mean").fit(np.zeros((len(y_train), 1)), y_train)
    pred = dummy.predict(np.zeros((len(y_test), 1))).reshape(y_test.shape)
    return r2_columns(y_test, pred).tolist()


def bit_f1(bits, bits_hat) -> float:
    """F1 score of predicted bits against true bits, over all bits of all rows."""
    bits = np.asarray(bits, bool).ravel()
    bits_hat = np.asarray(bits_hat, bool).ravel()
    return float(f1_score(bits, bits_hat, zero_division=0.0))


#: readings of an overall R^2 over k columns (:func:`reading_coefficients`): ``"uniform"`` (the
#: mean of the per-column R^2, scikit-learn's default), ``"variance-weighted"`` in raw or
#: MinMax-scaled units, ``"flattened"`` (all entries around one mean) in raw or scaled units
R2_READINGS = (
    "uniform",
    "variance-weighted",
    "variance-weighted, scaled",
    "flattened",
    "flattened, scaled",
)

#: units of an overall MSE, the mean over the k columns: raw, or MinMax-scaled by each
#: column's range (the units a model trained on MinMax-scaled targets reports)
MSE_UNITS = ("raw", "scaled")


def reading_coefficients(y, scale, r2_reading: str, mse_units: str):
    """The overall R^2 and MSE of any predictions of targets ``y`` as linear functions of the
    columns' raw mean squared errors m (k,): 1 - R^2 = a . m and MSE = b . m.

    For a uniform R^2 a_j = 1 / (k var_j); variance-weighted a_j = 1 / sum_i var_i, scaled
    1 / (r_j^2 sum_i var_i / r_i^2); flattened a_j = 1 / (k V), V the variance of all entries
    flattened (raw, or MinMax-scaled: (y_j - min_j) / r_j); b_j = 1 / k (raw) or
    1 / (k r_j^2) (scaled). Both depend on the targets alone, not on any model.

    Parameters
    ----------
    y : (n, k) targets in raw units
    scale : (data_min, data_range), (k,) each: the MinMax scaler's ``data_min_`` and
        ``data_range_`` (r_j)
    r2_reading : one of :data:`R2_READINGS`
    mse_units : one of :data:`MSE_UNITS`

    Returns
    -------
    a, b : (k,) each
    """
    y = np.asarray(y, float)
    lo, r = (np.asarray(v, float) for v in scale)
    if y.ndim != 2 or r.shape != (y.shape[1],) or lo.shape != r.shape:
        raise ValueError(f"y must be (n, k) with a minimum and a range per column, got {y.shape}"
                         f", {lo.shape} and {r.shape}")  # fmt: skip
    if np.any(r <= 0):
        raise ValueError("every column's range must be positive")
    if r2_reading not in R2_READINGS:
        raise ValueError(f"r2_reading must be one of {R2_READINGS}, got {r2_reading!r}")
    if mse_units not in MSE_UNITS:
        raise ValueError(f"mse_units must be one of {MSE_UNITS}, got {mse_units!r}")
    k = y.shape[1]
    var = y.var(axis=0)
    if np.any(var <= 0):
        raise ValueError("a target column does not vary: its R^2 is undefined")
    a = {
        "uniform": 1.0 / (k * var),
        "variance-weighted": np.full(k, 1.0 / var.sum()),
        "variance-weighted, scaled": 1.0 / (r**2 * (var / r**2).sum()),
        "flattened": np.full(k, 1.0 / (k * y.ravel().var())),
        "flattened, scaled": 1.0 / (r**2 * k * ((y - lo) / r).ravel().var()),
    }[r2_reading]
    b = np.full(k, 1.0 / k) if mse_units == "raw" else 1.0 / (k * r**2)
    return a, b


def mse_r2_ratio_bounds(y, scale, r2_reading: str, mse_units: str) -> tuple[float, float]:
    """The range of MSE / (1 - R^2) on targets ``y`` over every split of the squared error
    among the columns: (min_j b_j / a_j, max_j b_j / a_j) of :func:`reading_coefficients`, in
    the MSE's units."""
    a, b = reading_coefficients(y, scale, r2_reading, mse_units)
    return float((b / a).min()), float((b / a).max())


def reading_admits(y, scale, r2_reading: str, mse_units: str, r2: tuple, mse: tuple,
                   column_r2_min=None) -> bool:  # fmt: skip
    """Whether some predictions of ``y`` give an overall R^2 in ``r2`` = (low, high) and an MSE
    in ``mse`` = (low, high) under the reading, each column's R^2 at least ``column_r2_min``
    (k,) where given (None entries: no bound): a linear feasibility problem in the columns'
    mean squared errors m >= 0 (:func:`reading_coefficients`), solved by
    :func:`scipy.optimize.linprog`."""
    from scipy.optimize import linprog

    a, b = reading_coefficients(y, scale, r2_reading, mse_units)
    var = np.asarray(y, float).var(axis=0)
    mins = [None] * len(a) if column_r2_min is None else list(column_r2_min)
    bounds = [(0.0, None if m is None else (1.0 - m) * v) for m, v in zip(mins, var, strict=True)]
    A = np.vstack([a, -a, b, -b])
    rhs = [1.0 - r2[0], -(1.0 - r2[1]), mse[1], -mse[0]]
    res = linprog(np.zeros(len(a)), A_ub=A, b_ub=rhs, bounds=bounds, method="highs")
    return bool(res.status == 0)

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
"""

from __future__ import annotations

import numpy as np
from sklearn.metrics import f1_score, mean_absolute_error, mean_squared_error, r2_score

__all__ = ["r2_columns", "regression_metrics", "mean_baseline_r2", "bit_f1"]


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

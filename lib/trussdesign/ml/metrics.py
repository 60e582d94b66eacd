"""Evaluation metrics of every model, on scikit-learn's implementations.

``r2`` per output column is :func:`sklearn.metrics.r2_score` (``multioutput="raw_values"``),
the overall R^2 its variance-weighted average ``1 - sum SS_res / sum SS_tot``; the F1 score of
bit vectors is :func:`sklearn.metrics.f1_score` over all bits.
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


def regression_metrics(y, yhat) -> dict:
    """Per-column ``r2``, ``mae`` and ``mse`` (lists) and the variance-weighted
    ``r2_overall``."""
    y, yhat = np.asarray(y, float), np.asarray(yhat, float)
    return {
        "r2": r2_columns(y, yhat).tolist(),
        "r2_overall": float(r2_score(y, yhat, multioutput="variance_weighted")),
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

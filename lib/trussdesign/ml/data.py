"""Data plumbing shared by every model: the seeded train/validation/test split and the
property scalers (scikit-learn's, with a torch inverse for losses and gradients).

Why not :func:`sklearn.model_selection.train_test_split`: scikit-learn's splitters draw from a
legacy ``RandomState``, while every stream of this package comes from a
``numpy.random.SeedSequence`` (explicit and independent per purpose); :func:`seeded_split`
is the one split of the package, a seeded permutation cut into test, validation and train.
"""

from __future__ import annotations

import numpy as np
from sklearn.preprocessing import MinMaxScaler, StandardScaler

__all__ = [
    "seeded_split",
    "fit_standard_scaler",
    "scaler_inverse",
    "scaler_to_dict",
    "scaler_from_dict",
]


def seeded_split(n: int, n_test: int, n_val: int, seed) -> dict[str, np.ndarray]:
    """Disjoint, sorted ``test``, ``val`` and ``train`` indices of ``range(n)``.

    Parameters
    ----------
    n : int
        Records.
    n_test, n_val : int
        Sizes of the test and validation sets; the rest is the training set.
    seed : int, sequence of int or numpy.random.SeedSequence
        Entropy of the permutation (e.g. ``[seed, 7]``).
    """
    if n_test < 0 or n_val < 0 or n_test + n_val > n:
        raise ValueError(f"cannot split {n} records into {n_test} test and {n_val} validation")
    perm = np.random.default_rng(seed).permutation(n)
    return {
        "test": np.sort(perm[:n_test]),
        "val": np.sort(perm[n_test : n_test + n_val]),
        "train": np.sort(perm[n_test + n_val :]),
    }


def fit_standard_scaler(S) -> StandardScaler:
    """Per-column standardization fitted on ``S`` (N, k): zero mean and unit variance; a
    constant column keeps scale 1."""
    return StandardScaler().fit(np.asarray(S, float))


def scaler_inverse(scaler, Z) -> np.ndarray:
    """``scaler.inverse_transform`` for numpy arrays and, differentiably, for torch tensors
    (:class:`~sklearn.preprocessing.StandardScaler` or
    :class:`~sklearn.preprocessing.MinMaxScaler`)."""
    if not type(Z).__module__.startswith("torch"):
        return scaler.inverse_transform(np.asarray(Z))
    import torch

    def t(a):
        return torch.as_tensor(a, dtype=Z.dtype, device=Z.device)

    if isinstance(scaler, StandardScaler):
        return Z * t(scaler.scale_) + t(scaler.mean_)
    if isinstance(scaler, MinMaxScaler):
        return (Z - t(scaler.min_)) / t(scaler.scale_)
    raise TypeError(f"no torch inverse for {type(scaler).__name__}")


def scaler_to_dict(scaler: StandardScaler) -> dict:
    """JSON form of a fitted standard scaler: ``{"mean": [...], "std": [...]}``."""
    return {"mean": scaler.mean_.tolist(), "std": scaler.scale_.tolist()}


def scaler_from_dict(d: dict) -> StandardScaler:
    """The standard scaler of :func:`scaler_to_dict` (``std`` 0 becomes 1, as in fitting)."""
    sc = StandardScaler()
    sc.mean_ = np.asarray(d["mean"], float)
    std = np.asarray(d["std"], float)
    sc.scale_ = np.where(std > 0, std, 1.0)
    sc.var_ = sc.scale_**2
    sc.n_features_in_ = len(sc.mean_)
    sc.n_samples_seen_ = 0
    return sc

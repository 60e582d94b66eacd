"""Batched dense solves shared by the FE codes.

:func:`cholesky_solve` factors a batch of symmetric positive definite matrices and solves
with them. It uses torch's batched LAPACK kernels when torch is installed (the package's ML
extra) and numpy's batched routines otherwise, so the FE core runs on numpy and scipy alone;
the two agree to 1e-12 (tested; 1e-15 relative on random octant trusses). Neither backend is
imported before the first solve. ``TRUSSDESIGN_LINALG=numpy`` (or ``torch``) fixes the
backend for a whole run; the default ``auto`` keeps the results of earlier releases bitwise
where torch is installed.
"""

from __future__ import annotations

import os

import numpy as np

__all__ = ["cholesky_solve", "BACKENDS"]

BACKENDS = ("auto", "torch", "numpy")


def _torch_available() -> bool:
    try:
        import torch  # noqa: F401
    except ImportError:
        return False
    return True


def cholesky_solve(K, B, backend: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``K[b] X[b] = B[b]`` for a batch of SPD matrices.

    Parameters
    ----------
    K : (n, m, m) float array
    B : (n, m, k) float array
    backend : {"auto", "torch", "numpy"}, optional
        Default: ``$TRUSSDESIGN_LINALG`` or ``"auto"`` (torch when it can be imported, else
        numpy).

    Returns
    -------
    X : (n, m, k) array, zero where the factorization failed
    ok : (n,) bool, False where ``K[b]`` is not positive definite
    """
    backend = backend or os.environ.get("TRUSSDESIGN_LINALG", "auto")
    if backend not in BACKENDS:
        raise ValueError(f"linear-algebra backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "torch" or (backend == "auto" and _torch_available()):
        import torch

        Kt, Bt = torch.from_numpy(np.asarray(K)), torch.from_numpy(np.asarray(B))
        L, info = torch.linalg.cholesky_ex(Kt)
        ok = (info == 0).numpy()
        X = np.zeros_like(np.asarray(B, dtype=float))
        if ok.any():
            X[ok] = torch.cholesky_solve(Bt[ok], L[ok]).numpy()
        return X, ok
    K, B = np.asarray(K, float), np.asarray(B, float)
    X = np.zeros_like(B)
    ok = np.ones(len(K), bool)
    try:
        L = np.linalg.cholesky(K)
    except np.linalg.LinAlgError:  # some matrix is not SPD: find which, one by one
        L = np.zeros_like(K)
        for b in range(len(K)):
            try:
                L[b] = np.linalg.cholesky(K[b])
            except np.linalg.LinAlgError:
                ok[b] = False
    if ok.any():
        y = np.linalg.solve(L[ok], B[ok])
        X[ok] = np.linalg.solve(np.swapaxes(L[ok], -1, -2), y)
    return X, ok

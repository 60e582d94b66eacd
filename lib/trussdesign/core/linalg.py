"""Batched dense solves shared by the FE codes, and the FE's thread policy.

:func:`cholesky_solve` factors a batch of symmetric positive definite matrices and solves
with them. Backends (``backend=`` or ``$TRUSSDESIGN_LINALG``):

``"lapack"`` (the default, ``"auto"``)
    scipy's LAPACK ``potrf``/``potrs``, one call each per matrix: no torch import (2-4 s of
    a command-line start-up) and the fastest here for both FE codes (measured on 2,000
    octant trusses, 60-160 free DOFs: 1,265 trusses/s against torch's 1,025 and numpy's
    872; on 20,000 Deep-DRAM cells, 24 free DOFs: 14,750 cells/s against 10,960 and 9,370).
``"numpy"``
    numpy's batched (gufunc) Cholesky, then a batched LU solve.
``"torch"``
    torch's batched ``cholesky_ex``/``cholesky_solve`` (the earlier default;
    only when torch is installed).

All agree to 1e-12 (tested; 1e-16 relative on random octant trusses).

Thread policy. The FE's dense kernels factor many small matrices; a BLAS or OpenMP team
inside each small factorization gains little on a quiet machine (torch: 1,215 against
1,100 trusses/s with 2 threads against 1) and collapses when another process holds a core
(spinning threads wait for the busy one; measured 22x slower). So :func:`fe_threads` runs the
kernels with ``$TRUSSDESIGN_FE_THREADS`` threads (default 1) and parallelism comes from
processes (:func:`trussdesign.io.parallel.run_shards`), which scale with the cores that are
actually free. ``TRUSSDESIGN_FE_THREADS=0`` leaves the libraries' own settings alone.
"""

from __future__ import annotations

import contextlib
import os

import numpy as np

from ..threads import limit_threads

__all__ = ["cholesky_solve", "fe_threads", "BACKENDS"]

BACKENDS = ("auto", "lapack", "numpy", "torch")


def _resolve(backend: str | None) -> str:
    backend = backend or os.environ.get("TRUSSDESIGN_LINALG", "auto")
    if backend not in BACKENDS:
        raise ValueError(f"linear-algebra backend must be one of {BACKENDS}, got {backend!r}")
    return "lapack" if backend == "auto" else backend


@contextlib.contextmanager
def fe_threads(threads: int | None = None):
    """Run the enclosed FE kernels with ``threads`` BLAS/OpenMP threads (and torch threads,
    where torch is already imported); default ``$TRUSSDESIGN_FE_THREADS`` or 1; 0: leave
    the libraries' settings alone. Restores the previous settings on exit; nested uses
    inside an active one cost nothing (:func:`trussdesign.threads.limit_threads`)."""
    if threads is None:
        threads = int(os.environ.get("TRUSSDESIGN_FE_THREADS", "1"))
    with limit_threads(threads):
        yield


def cholesky_solve(K, B, backend: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``K[b] X[b] = B[b]`` for a batch of SPD matrices.

    Parameters
    ----------
    K : (n, m, m) float array
    B : (n, m, k) float array
    backend : {"auto", "lapack", "numpy", "torch"}, optional
        Default: ``$TRUSSDESIGN_LINALG`` or ``"auto"`` (module docstring).

    Returns
    -------
    X : (n, m, k) array, zero where the factorization failed
    ok : (n,) bool, False where ``K[b]`` is not positive definite
    """
    K, B = np.asarray(K, float), np.asarray(B, float)
    backend = _resolve(backend)
    X = np.zeros_like(B)
    ok = np.ones(len(K), bool)
    if K.shape[-1] == 0 or B.shape[-1] == 0:  # nothing to solve (e.g. every DOF fixed)
        return X, ok
    if backend == "lapack":
        from scipy.linalg.lapack import dpotrf, dpotrs

        for b in range(len(K)):
            c, info = dpotrf(K[b], lower=1, clean=0)
            if info != 0:
                ok[b] = False
                continue
            X[b], _ = dpotrs(c, B[b], lower=1)
        return X, ok
    if backend == "torch":
        import torch

        L, info = torch.linalg.cholesky_ex(torch.from_numpy(K))
        ok = (info == 0).numpy()
        if ok.any():
            X[ok] = torch.cholesky_solve(torch.from_numpy(B)[ok], L[ok]).numpy()
        return X, ok
    try:
        np.linalg.cholesky(K)
    except np.linalg.LinAlgError:  # some matrix is not SPD: find which, one by one
        for b in range(len(K)):
            try:
                np.linalg.cholesky(K[b])
            except np.linalg.LinAlgError:
                ok[b] = False
    if ok.any():
        X[ok] = np.linalg.solve(K[ok], B[ok])
    return X, ok

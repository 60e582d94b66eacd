"""Tools for the VAE's latent space: interpolation, axis traversals, neighbourhoods.

Shapes: latent points are (d,) or (n, d) float arrays.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "lerp",
    "slerp",
    "traverse",
    "axis_groups",
    "path_roughness",
    "neighbourhood",
]


def lerp(z0, z1, n: int) -> np.ndarray:
    """``n`` points on the straight line from ``z0`` to ``z1`` (both included): (n, d)."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    return (1 - t) * np.asarray(z0, float)[None] + t * np.asarray(z1, float)[None]


def slerp(z0, z1, n: int, eps: float = 1e-7) -> np.ndarray:
    """Spherical interpolation (main-text eq. 6), ``n`` points from ``z0`` to ``z1``: (n, d).

    ``z(t) = sin((1-t) W)/sin W * z0 + sin(t W)/sin W * z1`` with ``W`` the angle between them.
    Nearly parallel endpoints fall back to :func:`lerp` (the limit of the formula); exactly
    antiparallel ones, where the great circle is not unique, go through a direction orthogonal
    to ``z0`` chosen deterministically, so the result is never NaN.
    """
    z0, z1 = np.asarray(z0, float), np.asarray(z1, float)
    n0, n1 = np.linalg.norm(z0), np.linalg.norm(z1)
    if n0 < eps or n1 < eps:
        return lerp(z0, z1, n)
    cos = np.clip(z0 @ z1 / (n0 * n1), -1.0, 1.0)
    omega = np.arccos(cos)
    t = np.linspace(0.0, 1.0, n)[:, None]
    if np.sin(omega) < eps:
        if cos > 0:
            return lerp(z0, z1, n)
        # antiparallel: rotate through a fixed orthogonal direction, scaling the norm linearly
        e = np.zeros_like(z0)
        e[np.argmin(np.abs(z0))] = 1.0
        ortho = e - (e @ z0) / n0**2 * z0
        ortho /= np.linalg.norm(ortho)
        u0 = z0 / n0
        ang = t * np.pi
        r = (1 - t) * n0 + t * n1
        return r * (np.cos(ang) * u0[None] + np.sin(ang) * ortho[None])
    return (np.sin((1 - t) * omega) * z0[None] + np.sin(t * omega) * z1[None]) / np.sin(omega)


def traverse(z, axis: int, step: float, n_steps: int) -> np.ndarray:
    """Points ``z + k * step * e_axis`` for ``k = -n_steps..n_steps``: (2 n_steps + 1, d)."""
    z = np.asarray(z, float)
    k = np.arange(-n_steps, n_steps + 1)[:, None]
    out = np.repeat(z[None], len(k), axis=0)
    out[:, axis] += (k * step)[:, 0]
    return out


def axis_groups(config) -> dict:
    """Latent indices of the topology-specific, shared and geometry-specific dimensions."""
    t, s, g = config.topo, config.shared, config.geom
    return {
        "topology": np.arange(t),
        "shared": np.arange(t, t + s),
        "geometry": np.arange(t + s, t + s + g),
    }


def path_roughness(values) -> float:
    """Smoothness measure of a property along a path: total variation divided by the net
    change (1 for a monotone path, larger for a wiggly one); NaNs (invalid points) skipped."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if len(v) < 2:
        return float("nan")
    net = abs(v[-1] - v[0])
    tv = np.abs(np.diff(v)).sum()
    return float(tv / net) if net > 0 else float("inf")


def neighbourhood(z0, beta: float, count: int, rng: np.random.Generator) -> np.ndarray:
    """Samples ``z = z0 + beta * eps``, ``eps ~ N(0, I)`` (Supplementary eq. 11): (count, d)."""
    z0 = np.asarray(z0, float).reshape(1, -1)
    return z0 + beta * rng.standard_normal((count, z0.shape[1]))

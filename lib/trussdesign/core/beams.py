"""Linear-elastic frame (beam) elements, 2D and 3D, Timoshenko or Euler-Bernoulli.

The 3D element is written in rotation-invariant form, so no local frame is needed for sections
with equal principal moments (circles): for a strut of length ``L`` along the unit vector ``n``,
with ``P = I - n n^T`` and ``[n]x`` the cross-product matrix, DOFs ``(u_a, theta_a, u_b,
theta_b)`` (12), the 3x3 blocks are

====================  ==========================================================
``K_uu`` (a,a)        ``EA/L n n^T + 12 EI / ((1+phi) L^3) P``
``K_u theta`` (a,a)   ``-6 EI / ((1+phi) L^2) [n]x``
``K_theta theta``     ``GJ/L n n^T + (4+phi) EI / ((1+phi) L) P``
``K_theta theta`` ab  ``-GJ/L n n^T + (2-phi) EI / ((1+phi) L) P``
====================  ==========================================================

with the Timoshenko shear parameter ``phi = 12 EI / (k G A L^2)`` (``phi = 0``:
Euler-Bernoulli). This is the exact two-node element for end-loaded straight beams, so splitting
a strut into collinear pieces changes nothing.

Shear coefficient: for a solid circle we use Cowper's ``k = 6 (1 + nu) / (7 + 6 nu)``
(0.886 at nu = 0.3); for a rectangle ``k = 10 (1 + nu) / (12 + 11 nu)`` is Cowper's value, but
the Deep-DRAM paper's ``k = 5/6`` is the default there.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "BEAM_THEORIES",
    "beam_shear",
    "shear_coefficient_circle",
    "circle_section",
    "frame3d_stiffness",
    "frame2d_stiffness",
    "frame2d_local",
    "cross_matrix",
]


#: the two beam theories every FE code of the package accepts by name
BEAM_THEORIES = ("timoshenko", "euler-bernoulli")


def beam_shear(beam: str) -> bool:
    """``True`` for ``"timoshenko"`` (shear deformation on), ``False`` for
    ``"euler-bernoulli"``; any other name is a ``ValueError`` naming the allowed ones."""
    if beam not in BEAM_THEORIES:
        raise ValueError(f"beam must be one of {BEAM_THEORIES}, got {beam!r}")
    return beam == "timoshenko"


def shear_coefficient_circle(nu: float) -> float:
    """Cowper's (1966) shear coefficient of a solid circular section."""
    return 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu)


def circle_section(r) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Area, second moment and polar moment of a solid circle of radius ``r``: ``A, I, J``."""
    r = np.asarray(r, dtype=float)
    A = np.pi * r**2
    I = np.pi * r**4 / 4.0
    return A, I, 2.0 * I


def cross_matrix(n) -> np.ndarray:
    """``[n]x`` with ``[n]x v = n x v``; ``n`` of shape ``(..., 3)`` -> ``(..., 3, 3)``."""
    n = np.asarray(n, dtype=float)
    z = np.zeros(n.shape[:-1])
    x, y, w = n[..., 0], n[..., 1], n[..., 2]
    return np.stack(
        [np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2
    )


def frame3d_stiffness(dx, r, E=1.0, nu=0.3, shear=True, k=None) -> np.ndarray:
    """Global stiffness matrices of 3D frame elements with circular sections.

    Parameters
    ----------
    dx : (m, 3) array
        Strut vectors ``x_b - x_a`` (any length unit).
    r : float or (m,) array
        Strut radii (same unit).
    E, nu : float
        Young's modulus and Poisson's ratio of the base material (``G = E / (2 (1 + nu))``).
    shear : bool
        Timoshenko (True) or Euler-Bernoulli (False).
    k : float, optional
        Shear coefficient; default :func:`shear_coefficient_circle` of ``nu``.

    Returns
    -------
    (m, 12, 12) array
        DOF order ``(u_a, theta_a, u_b, theta_b)``, each a 3-vector in global axes.
    """
    dx = np.atleast_2d(np.asarray(dx, dtype=float))
    L = np.linalg.norm(dx, axis=-1)
    if np.any(L <= 0):
        raise ValueError("zero-length strut")
    n = dx / L[:, None]
    r = np.broadcast_to(np.asarray(r, dtype=float), L.shape)
    G = E / (2.0 * (1.0 + nu))
    A, I, J = circle_section(r)
    if k is None:
        k = shear_coefficient_circle(nu)
    phi = 12.0 * E * I / (k * G * A * L**2) if shear else np.zeros_like(L)
    return _assemble_blocks(n, L, E * A, E * I, G * J, phi)


def _assemble_blocks(n, L, EA, EI, GJ, phi):
    nn = n[:, :, None] * n[:, None, :]
    P = np.eye(3) - nn
    c = EI / (1.0 + phi)
    s = (c * 6.0 / L**2)[:, None, None] * cross_matrix(n)
    kuu = (EA / L)[:, None, None] * nn + (12.0 * c / L**3)[:, None, None] * P
    kt_aa = (GJ / L)[:, None, None] * nn + ((4.0 + phi) * c / L)[:, None, None] * P
    kt_ab = -(GJ / L)[:, None, None] * nn + ((2.0 - phi) * c / L)[:, None, None] * P
    K = np.empty((len(L), 12, 12))
    K[:, 0:3, 0:3] = kuu
    K[:, 6:9, 6:9] = kuu
    K[:, 0:3, 6:9] = -kuu
    K[:, 6:9, 0:3] = -kuu
    K[:, 0:3, 3:6] = -s
    K[:, 0:3, 9:12] = -s
    K[:, 6:9, 3:6] = s
    K[:, 6:9, 9:12] = s
    K[:, 3:6, 0:3] = s  # = (-s)^T since [n]x is skew
    K[:, 9:12, 0:3] = s
    K[:, 3:6, 6:9] = -s
    K[:, 9:12, 6:9] = -s
    K[:, 3:6, 3:6] = kt_aa
    K[:, 9:12, 9:12] = kt_aa
    K[:, 3:6, 9:12] = kt_ab
    K[:, 9:12, 3:6] = kt_ab
    return K


def frame2d_local(
    dx, t, depth, E=1.0, nu=0.3, shear=True, k=5.0 / 6.0
) -> tuple[np.ndarray, np.ndarray]:
    """Local stiffness and rotation of 2D frame elements with rectangular sections.

    Returns
    -------
    Kl : (m, 6, 6) array
        Local stiffness, DOFs ``(u, v, theta)`` per node with ``u`` along the strut.
    T : (m, 6, 6) array
        Rotation with ``d_local = T @ d_global``.
    """
    dx = np.atleast_2d(np.asarray(dx, dtype=float))
    L = np.linalg.norm(dx, axis=-1)
    if np.any(L <= 0):
        raise ValueError("zero-length strut")
    c, s = dx[:, 0] / L, dx[:, 1] / L
    t = np.broadcast_to(np.asarray(t, dtype=float), L.shape)
    depth = np.broadcast_to(np.asarray(depth, dtype=float), L.shape)
    A = t * depth
    I = depth * t**3 / 12.0
    G = E / (2.0 * (1.0 + nu))
    phi = 12.0 * E * I / (k * G * A * L**2) if shear else np.zeros_like(L)
    a = E * A / L
    b = E * I / ((1.0 + phi) * L**3)
    Kl = np.zeros((len(L), 6, 6))
    Kl[:, 0, 0] = Kl[:, 3, 3] = a
    Kl[:, 0, 3] = Kl[:, 3, 0] = -a
    Kl[:, 1, 1] = Kl[:, 4, 4] = 12 * b
    Kl[:, 1, 4] = Kl[:, 4, 1] = -12 * b
    Kl[:, 1, 2] = Kl[:, 2, 1] = Kl[:, 1, 5] = Kl[:, 5, 1] = 6 * b * L
    Kl[:, 4, 2] = Kl[:, 2, 4] = Kl[:, 4, 5] = Kl[:, 5, 4] = -6 * b * L
    Kl[:, 2, 2] = Kl[:, 5, 5] = (4 + phi) * b * L**2
    Kl[:, 2, 5] = Kl[:, 5, 2] = (2 - phi) * b * L**2
    T = np.zeros((len(L), 6, 6))
    for o in (0, 3):
        T[:, o, o] = T[:, o + 1, o + 1] = c
        T[:, o, o + 1] = s
        T[:, o + 1, o] = -s
        T[:, o + 2, o + 2] = 1.0
    return Kl, T


def frame2d_stiffness(dx, t, depth, E=1.0, nu=0.3, shear=True, k=5.0 / 6.0) -> np.ndarray:
    """Global stiffness matrices of 2D frame elements with rectangular sections.

    Parameters
    ----------
    dx : (m, 2) array
        Strut vectors.
    t : float or (m,)
        In-plane thickness (bending height) of the section.
    depth : float or (m,)
        Out-of-plane depth ``T`` of the section.
    E, nu : float
        Base material; ``G = E / (2 (1 + nu))``.
    shear : bool
        Timoshenko (True) or Euler-Bernoulli (False).
    k : float
        Shear coefficient (5/6 for a rectangle, as in Pahlavani et al.).

    Returns
    -------
    (m, 6, 6) array
        DOF order ``(u_ax, u_ay, theta_a, u_bx, u_by, theta_b)``.
    """
    Kl, T = frame2d_local(dx, t, depth, E, nu, shear, k)
    return np.einsum("mji,mjk,mkl->mil", T, Kl, T)

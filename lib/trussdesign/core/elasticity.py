"""Elasticity tensors in Voigt form and the quantities the papers derive from them.

Convention (the package's one convention): Voigt order ``11, 22, 33, 23, 31, 12`` with
engineering shear strains, ``sigma = C @ eps`` with ``eps = (e11, e22, e33, 2 e23, 2 e31,
2 e12)``. Then ``C[3, 3] = C2323``, and the compliance ``S = inv(C)`` has ``S[3, 3] = 1/G23``.
Every function accepts one matrix ``(6, 6)`` or a batch ``(..., 6, 6)``.

Poisson's ratios follow ``nu_ij = -eps_j / eps_i`` under uniaxial stress along ``i``, i.e.
``nu_ij = -S[j, j-th..]``: ``nu_ij = -S_ij / S_ii`` (so ``nu_ij / E_i = nu_ji / E_j``).

One source for numpy and torch: :func:`compliance`, :func:`orthotropic_components`,
:func:`from_orthotropic_components`, :func:`engineering_constants` and :func:`voigt_moduli`
take numpy arrays or torch tensors and return the same kind (differentiable for tensors), so
the FE post-processing and the losses of inverse design cannot drift apart. For tensors the
compliance is the Hermitian pseudo-inverse (the inverse of a proper stiffness, and no crash on
the singular matrices an untrained or extrapolating predictor can output).
"""

from __future__ import annotations

import sys

import numpy as np

__all__ = [
    "VOIGT_PAIRS",
    "ORTHOTROPIC_COMPONENTS",
    "POISSON_PAIRS",
    "AUXETIC_TOL",
    "is_auxetic",
    "compliance",
    "orthotropic_components",
    "from_orthotropic_components",
    "engineering_constants",
    "voigt_moduli",
    "reuss_moduli",
    "universal_anisotropy",
    "directional_modulus",
    "elastic_surface",
    "voigt_to_tensor",
    "isotropic_stiffness",
]

#: tensor index pairs (i, j) of the six Voigt components, 0-based
VOIGT_PAIRS = ((0, 0), (1, 1), (2, 2), (1, 2), (2, 0), (0, 1))

#: the nine components of an orthotropic C used by Zheng et al. (2023), as Voigt (row, col)
ORTHOTROPIC_COMPONENTS = {
    "C1111": (0, 0),
    "C1122": (0, 1),
    "C1133": (0, 2),
    "C2222": (1, 1),
    "C2233": (1, 2),
    "C3333": (2, 2),
    "C2323": (3, 3),
    "C3131": (4, 4),
    "C1212": (5, 5),
}


#: the six Poisson's ratios in the order of :func:`engineering_constants` ``["nu"]``, as
#: (i, j) of ``nu_ij = -S_ij / S_ii``
POISSON_PAIRS = {
    "nu12": (0, 1),
    "nu13": (0, 2),
    "nu23": (1, 2),
    "nu21": (1, 0),
    "nu31": (2, 0),
    "nu32": (2, 1),
}


#: Poisson's ratios within this of zero are zero: many lattices (a simple cubic one, any
#: truss without lateral coupling) have nu_ij = 0 exactly, which the FE returns as +-1e-17;
#: their sign is round-off, not auxeticity (about 4 in 10 of the ratios of a random truss set)
AUXETIC_TOL = 1e-9


def is_auxetic(nu):
    """``nu < -AUXETIC_TOL`` element-wise (numpy arrays or torch tensors): negative beyond
    round-off."""
    return (nu if _is_tensor(nu) else np.asarray(nu)) < -AUXETIC_TOL


def _is_tensor(a) -> bool:
    return type(a).__module__.startswith("torch")


def _xp(a):
    """The namespace of ``a``: ``torch`` for a tensor (already imported by whoever made the
    tensor; this module never imports it), else ``numpy``."""
    if _is_tensor(a):
        return sys.modules["torch"]
    return np


def _check(C, shape=(6, 6)):
    if not _is_tensor(C):
        C = np.asarray(C, dtype=float)
    if tuple(C.shape[-len(shape) :]) != shape:
        raise ValueError(f"expected an array of shape (..., {', '.join(map(str, shape))}), "
                         f"got {tuple(C.shape)}")  # fmt: skip
    return C


def compliance(C) -> np.ndarray:
    """``S = inv(C)``, shape ``(..., 6, 6)``; numpy raises ``numpy.linalg.LinAlgError`` if
    ``C`` is singular, torch returns the Hermitian pseudo-inverse."""
    C = _check(C)
    if _is_tensor(C):
        return _xp(C).linalg.pinv(C, hermitian=True)
    return np.linalg.inv(C)


def orthotropic_components(C) -> np.ndarray:
    """The 9-vector ``(C1111, C1122, C1133, C2222, C2233, C3333, C2323, C3131, C1212)``.

    Returns shape ``(..., 9)``.
    """
    C = _check(C)
    return _xp(C).stack([C[..., i, j] for i, j in ORTHOTROPIC_COMPONENTS.values()], -1)


def from_orthotropic_components(S9) -> np.ndarray:
    """Inverse of :func:`orthotropic_components`: ``(..., 9)`` -> ``(..., 6, 6)``."""
    S9 = _check(S9, (9,))
    shape = tuple(S9.shape[:-1]) + (6, 6)
    C = S9.new_zeros(shape) if _is_tensor(S9) else np.zeros(shape)
    for k, (i, j) in enumerate(ORTHOTROPIC_COMPONENTS.values()):
        C[..., i, j] = S9[..., k]
        C[..., j, i] = S9[..., k]
    return C


def engineering_constants(C) -> dict:
    """Young's moduli, shear moduli and Poisson's ratios from the compliance.

    Returns
    -------
    dict with
        ``E``: ``(..., 3)`` = (E1, E2, E3) = 1/S_ii;
        ``G``: ``(..., 3)`` = (G23, G31, G12) = 1/S_44, 1/S_55, 1/S_66;
        ``nu``: ``(..., 6)`` = (nu12, nu13, nu23, nu21, nu31, nu32), nu_ij = -S_ij/S_ii
        (:data:`POISSON_PAIRS`).
    """
    S = compliance(C)
    xp = _xp(S)
    d = xp.diagonal(S, 0, -2, -1)
    E = 1.0 / d[..., :3]
    G = 1.0 / d[..., 3:]
    nu = xp.stack([-S[..., i, j] / S[..., i, i] for i, j in POISSON_PAIRS.values()], -1)
    return {"E": E, "G": G, "nu": nu}


def voigt_moduli(C) -> tuple:
    """Voigt bulk and shear moduli (Supplementary eqs. 5-6): ``K_V, G_V``, each ``(...)``."""
    C = _check(C)
    a = C[..., 0, 0] + C[..., 1, 1] + C[..., 2, 2]
    b = C[..., 0, 1] + C[..., 0, 2] + C[..., 1, 2]
    c = C[..., 3, 3] + C[..., 4, 4] + C[..., 5, 5]
    return (a + 2 * b) / 9.0, (a - b + 3 * c) / 15.0


def reuss_moduli(C) -> tuple[np.ndarray, np.ndarray]:
    """Reuss bulk and shear moduli (Supplementary eqs. 3-4) from ``S = inv(C)``."""
    S = compliance(C)
    a = S[..., 0, 0] + S[..., 1, 1] + S[..., 2, 2]
    b = S[..., 0, 1] + S[..., 0, 2] + S[..., 1, 2]
    c = S[..., 3, 3] + S[..., 4, 4] + S[..., 5, 5]
    return 1.0 / (a + 2 * b), 15.0 / (4 * a - 4 * b + 3 * c)


def universal_anisotropy(C) -> np.ndarray:
    """The universal anisotropy index ``A^U = 5 G_V/G_R + K_V/K_R - 6`` (>= 0, 0 if isotropic)."""
    KV, GV = voigt_moduli(C)
    KR, GR = reuss_moduli(C)
    return 5.0 * GV / GR + KV / KR - 6.0


def voigt_to_tensor(C) -> np.ndarray:
    """The 4th-order tensor ``C_ijkl`` ``(..., 3, 3, 3, 3)`` of a Voigt stiffness matrix."""
    C = _check(C)
    T = np.zeros(C.shape[:-2] + (3, 3, 3, 3))
    for I, (i, j) in enumerate(VOIGT_PAIRS):
        for J, (k, l) in enumerate(VOIGT_PAIRS):
            v = C[..., I, J]
            for a, b in {(i, j), (j, i)}:
                for c, d in {(k, l), (l, k)}:
                    T[..., a, b, c, d] = v
    return T


def directional_modulus(C, d) -> np.ndarray:
    """Directional Young's modulus ``E(d) = 1 / (S_ijkl d_i d_j d_k d_l)`` (Supp. eq. 1).

    Parameters
    ----------
    C : (6, 6) array
    d : (..., 3) array of directions (normalized here)

    Returns
    -------
    (...) array
    """
    S = compliance(_check(C))
    d = np.asarray(d, dtype=float)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    # Voigt stress of uniaxial unit stress along d; strain along d is sig^T S sig because the
    # engineering shear strains carry the factor 2
    sig = np.stack(
        [
            d[..., 0] ** 2,
            d[..., 1] ** 2,
            d[..., 2] ** 2,
            d[..., 1] * d[..., 2],
            d[..., 2] * d[..., 0],
            d[..., 0] * d[..., 1],
        ],
        axis=-1,
    )
    return 1.0 / np.einsum("...i,ij,...j->...", sig, S, sig)


def elastic_surface(C, resolution: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """Points of the elastic surface ``r(d) = E(d) d`` on a (theta, phi) grid.

    Returns
    -------
    xyz : (resolution, 2*resolution, 3) array
        Surface points (units of ``C``).
    E : (resolution, 2*resolution) array
        ``E(d)`` at each point (for colouring).
    """
    theta = np.linspace(0.0, np.pi, resolution)
    phi = np.linspace(0.0, 2.0 * np.pi, 2 * resolution)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    d = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1)
    E = directional_modulus(C, d)
    return E[..., None] * d, E


def isotropic_stiffness(E: float = 1.0, nu: float = 0.3) -> np.ndarray:
    """Voigt stiffness of an isotropic solid (a check value for the helpers above)."""
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))
    C = np.zeros((6, 6))
    C[:3, :3] = lam
    C[np.arange(3), np.arange(3)] = lam + 2 * mu
    C[np.arange(3, 6), np.arange(3, 6)] = mu
    return C

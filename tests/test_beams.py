"""Frame elements against closed-form beam theory and an independent textbook construction."""

import numpy as np
import pytest

from trussdesign.core.beams import (
    circle_section,
    frame2d_stiffness,
    frame3d_stiffness,
    shear_coefficient_circle,
)

E, NU = 1.0, 0.3
G = E / (2 * (1 + NU))


def _solve_cantilever(K, free, f):
    u = np.zeros(K.shape[0])
    u[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
    return u


@pytest.mark.parametrize("shear", [True, False])
def test_cantilever_tip_deflection_axial_and_torsion(shear):
    L, r, P = 2.0, 0.1, 1e-3
    A, I, J = circle_section(r)
    k = shear_coefficient_circle(NU)
    K = frame3d_stiffness([[L, 0, 0]], r, E, NU, shear=shear)[0]
    free = np.arange(6, 12)  # node a clamped
    f = np.zeros(12)
    f[7] = P  # transverse y load at the tip
    u = _solve_cantilever(K, free, f)
    expected = P * L**3 / (3 * E * I) + (P * L / (k * G * A) if shear else 0.0)
    assert u[7] == pytest.approx(expected, rel=1e-12)
    assert u[11] == pytest.approx(P * L**2 / (2 * E * I), rel=1e-12)  # tip rotation
    f = np.zeros(12)
    f[6] = P
    assert _solve_cantilever(K, free, f)[6] == pytest.approx(P * L / (E * A), rel=1e-12)
    f = np.zeros(12)
    f[9] = P
    assert _solve_cantilever(K, free, f)[9] == pytest.approx(P * L / (G * J), rel=1e-12)


def _textbook_local(L, A, I, J, phi):
    """Przemieniecki's 12x12 local Timoshenko element, DOFs (u v w tx ty tz) per node."""
    K = np.zeros((12, 12))
    a, t = E * A / L, G * J / L
    b = E * I / ((1 + phi) * L**3)
    for (i, j), v in {(0, 0): a, (0, 6): -a, (6, 6): a, (3, 3): t, (3, 9): -t, (9, 9): t}.items():
        K[i, j] = K[j, i] = v
    # bending in x-y (v, tz) and x-z (w, ty): sign of the coupling differs
    for v_, th, s in ((1, 5, 1.0), (2, 4, -1.0)):
        idx = [v_, th, v_ + 6, th + 6]
        kb = b * np.array(
            [
                [12, 6 * L * s, -12, 6 * L * s],
                [6 * L * s, (4 + phi) * L**2, -6 * L * s, (2 - phi) * L**2],
                [-12, -6 * L * s, 12, -6 * L * s],
                [6 * L * s, (2 - phi) * L**2, -6 * L * s, (4 + phi) * L**2],
            ]
        )
        K[np.ix_(idx, idx)] = kb
    return K


def test_rotation_invariant_form_equals_textbook_transformation():
    rng = np.random.default_rng(1)
    for _ in range(5):
        dx = rng.normal(size=3)
        r = 0.05 + 0.1 * rng.random()
        L = np.linalg.norm(dx)
        A, I, J = circle_section(r)
        phi = 12 * E * I / (shear_coefficient_circle(NU) * G * A * L**2)
        ex = dx / L
        ey = np.cross(ex, rng.normal(size=3))
        ey /= np.linalg.norm(ey)
        R = np.array([ex, ey, np.cross(ex, ey)])  # rows: local axes
        T = np.kron(np.eye(4), R)
        ref = T.T @ _textbook_local(L, A, I, J, phi) @ T
        got = frame3d_stiffness([dx], r, E, NU)[0]
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_element_has_exactly_six_rigid_modes_and_is_symmetric():
    K = frame3d_stiffness([[0.3, -0.2, 0.5]], 0.05)[0]
    np.testing.assert_allclose(K, K.T, atol=1e-15)
    ev = np.linalg.eigvalsh(K)
    assert (np.abs(ev[:6]) < 1e-10 * ev[-1]).all() and (ev[6:] > 1e-8 * ev[-1]).all()


def test_frame2d_cantilever():
    L, t, T, P = 7.5, 1.0, 10.0, 1e-2
    k = 5 / 6
    K = frame2d_stiffness([[0.0, L]], t, T, E=0.6, nu=0.3)[0]  # vertical beam
    A, I = t * T, T * t**3 / 12
    G2 = 0.6 / 2.6
    f = np.zeros(6)
    f[3] = P  # transverse (x) tip load
    u = _solve_cantilever(K, np.arange(3, 6), f)
    assert u[3] == pytest.approx(P * L**3 / (3 * 0.6 * I) + P * L / (k * G2 * A), rel=1e-12)


def test_zero_length_strut_is_an_error():
    with pytest.raises(ValueError, match="zero-length"):
        frame3d_stiffness([[0, 0, 0]], 0.1)

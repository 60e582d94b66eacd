"""Elasticity helpers against closed forms."""

import numpy as np
import pytest

from trussdesign.core import elasticity as el


def test_isotropic_constants_bounds_and_surface():
    C = el.isotropic_stiffness(2.0, 0.25)
    ec = el.engineering_constants(C)
    np.testing.assert_allclose(ec["E"], 2.0)
    np.testing.assert_allclose(ec["G"], 2.0 / 2.5)
    np.testing.assert_allclose(ec["nu"], 0.25)
    KV, GV = el.voigt_moduli(C)
    KR, GR = el.reuss_moduli(C)
    assert KV == pytest.approx(2.0 / (3 * 0.5)) and KR == pytest.approx(KV)
    assert GV == pytest.approx(0.8) and GR == pytest.approx(0.8)
    assert el.universal_anisotropy(C) == pytest.approx(0.0, abs=1e-12)
    xyz, E = el.elastic_surface(C, resolution=8)
    np.testing.assert_allclose(E, 2.0)
    np.testing.assert_allclose(np.linalg.norm(xyz, axis=-1), 2.0)


def test_cubic_anisotropy_matches_zener_closed_form_and_directional_moduli():
    C11, C12, C44 = 3.0, 1.0, 2.5
    C = np.zeros((6, 6))
    C[:3, :3] = C12
    C[range(3), range(3)] = C11
    C[range(3, 6), range(3, 6)] = C44
    A = 2 * C44 / (C11 - C12)
    assert el.universal_anisotropy(C) == pytest.approx(6 / 5 * (np.sqrt(A) - 1 / np.sqrt(A)) ** 2)
    S = np.linalg.inv(C)
    assert el.directional_modulus(C, [1, 0, 0]) == pytest.approx(1 / S[0, 0])
    # E along [111] for cubic: 1/E = S11 - 2 (S11 - S12 - S44/2) / 3
    inv111 = S[0, 0] - 2 * (S[0, 0] - S[0, 1] - S[3, 3] / 2) / 3
    assert el.directional_modulus(C, [1, 1, 1]) == pytest.approx(1 / inv111)


def test_poisson_convention_and_reciprocity():
    rng = np.random.default_rng(0)
    M = rng.normal(size=(6, 6))
    C = M @ M.T + 6 * np.eye(6)
    S = np.linalg.inv(C)
    ec = el.engineering_constants(C)
    nu12, nu21 = ec["nu"][0], ec["nu"][3]
    assert nu12 == pytest.approx(-S[0, 1] / S[0, 0])  # -eps2/eps1 under stress along 1
    assert nu12 / ec["E"][0] == pytest.approx(nu21 / ec["E"][1])


def test_orthotropic_components_round_trip_and_tensor_symmetry():
    C = el.isotropic_stiffness()
    s9 = el.orthotropic_components(C)
    assert s9.shape == (9,)
    np.testing.assert_allclose(el.from_orthotropic_components(s9), C)
    T = el.voigt_to_tensor(C)
    np.testing.assert_allclose(T, np.transpose(T, (1, 0, 2, 3)))
    np.testing.assert_allclose(T, np.transpose(T, (2, 3, 0, 1)))
    assert T[1, 2, 1, 2] == C[3, 3]


def test_bad_shape_is_an_error():
    with pytest.raises(ValueError, match="6, 6"):
        el.voigt_moduli(np.eye(3))


def test_a_zero_poisson_ratio_is_not_auxetic():
    """Simple cubic has nu_ij = 0 exactly; the FE returns it as round-off of either sign,
    which must not count as auxetic."""
    from trussdesign.core import homogenize
    from trussdesign.core.elasticity import AUXETIC_TOL, engineering_constants, is_auxetic
    from trussdesign.trusses import elementary

    nu = engineering_constants(homogenize(elementary("sc")).C[None])["nu"][0]
    assert np.abs(nu).max() < AUXETIC_TOL
    assert not is_auxetic(nu).any() and not is_auxetic(-np.abs(nu) - 1e-15).any()
    assert is_auxetic(np.array([-0.01, 0.2])).tolist() == [True, False]

"""Latent tools, inverse-design objectives and the optimization loop, exports."""

import json

import numpy as np
import pytest
import torch

from trussdesign import elasticity as el
from trussdesign.export import truss_json, truss_stl
from trussdesign.inverse import OBJECTIVES, engineering_torch, fe_objective, objective, optimize
from trussdesign.latent import axis_groups, lerp, path_roughness, slerp, traverse
from trussdesign.models import VAEConfig
from trussdesign.truss import elementary


def test_lerp_slerp_traverse():
    z0, z1 = np.array([1.0, 0, 0]), np.array([0, 2.0, 0])
    np.testing.assert_allclose(lerp(z0, z1, 3)[1], [0.5, 1.0, 0])
    s = slerp(z0, z1, 5)
    np.testing.assert_allclose(s[[0, -1]], [z0, z1], atol=1e-12)
    u = slerp(z0, np.array([0, 1.0, 0]), 7)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), 1.0)  # stays on the unit sphere
    anti = slerp(z0, -z0, 9)
    assert np.isfinite(anti).all() and np.allclose(anti[[0, -1]], [z0, -z0])
    np.testing.assert_allclose(slerp(z0, z0 * 2, 3), lerp(z0, z0 * 2, 3))
    tr = traverse(np.zeros(4), 2, 0.5, 2)
    assert tr.shape == (5, 4) and tr[:, 2].tolist() == [-1, -0.5, 0, 0.5, 1]
    g = axis_groups(VAEConfig())
    assert [len(g[k]) for k in ("topology", "shared", "geometry")] == [8, 32, 8]
    assert path_roughness([0, 1, 2, 3]) == 1.0 and path_roughness([0, 2, 1, 3]) == pytest.approx(
        5 / 3
    )


def test_objectives_match_numpy_engineering_constants():
    C = el.isotropic_stiffness(2.0, 0.25)
    C[0, 0] += 0.5
    s9 = torch.as_tensor(el.orthotropic_components(C)[None])
    e = engineering_torch(s9)
    ref = el.engineering_constants(C)
    np.testing.assert_allclose(e["E"][0].numpy(), ref["E"])
    assert float(e["nu"]["nu21"][0]) == pytest.approx(ref["nu"][3])
    KV, GV = el.voigt_moduli(C)
    assert float(OBJECTIVES["maximize-KV/GV"](s9)[0]) == pytest.approx(-KV / GV)
    assert float(OBJECTIVES["maximize-E22"](s9)[0]) == pytest.approx(-ref["E"][1])
    np.testing.assert_allclose(fe_objective("minimize-nu21", C[None]), [ref["nu"][3]])
    assert float(objective("match", el.orthotropic_components(C))(s9)[0]) == pytest.approx(0)
    with pytest.raises(ValueError, match="unknown objective"):
        objective("make-it-blue")


def test_optimization_loop_and_fe_check(tmp_path):
    from trussdesign.generative import train_vae
    from trussdesign.truss.dataset import build_dataset, load_dataset

    folder = tmp_path / "ds"
    build_dataset(folder, 120, seed=1, chains=10, shard_size=60, workers=1, progress=False)
    data = {**load_dataset(folder), "folder": folder}
    model, scaler, info = train_vae(data, (2, 4, 2), 2, 0.05, progress=False)
    r = optimize(model, scaler, data, "maximize-E22", n_init=5, steps=6, lr=0.05, record_every=2)
    assert r["path"].shape == (4, 5, 8) and r["predicted"].shape == (5,) and r["fe"].shape == (5,)
    # the initial guesses are the training structures with the largest FE-labelled E22
    E22 = el.engineering_constants(el.from_orthotropic_components(data["stiffness"]))["E"][:, 1]
    assert set(r["initial_index"]) == set(np.argsort(-E22)[:5])
    from trussdesign.inverse import path_objective

    along = path_objective(model, scaler, "maximize-E22", r["path"])
    assert along.shape == (4, 5)
    np.testing.assert_allclose(along[-1], r["predicted"], rtol=1e-5)
    ok = r["result"]["valid"]
    assert np.isfinite(r["fe"][ok]).all() and np.isnan(r["fe"][~ok]).all()


def test_exports(tmp_path):
    import pyvista as pv

    t = elementary("bcc")
    p = truss_stl(t, tmp_path / "bcc.stl", n=2, cell_size=10.0)
    mesh = pv.read(str(p))
    assert mesh.n_cells > 100
    from trussdesign.fem import homogenize

    r_mm = homogenize(t).radius * 10.0 / 2  # octant units -> mm (unit cell side 10 mm = 2 units)
    assert mesh.bounds[1] - mesh.bounds[0] == pytest.approx(2 * 10.0 + 2 * r_mm, abs=0.05)
    obj = truss_json(t, tmp_path / "bcc.json", relative_density=0.1)
    assert json.loads((tmp_path / "bcc.json").read_text()) == obj and "octant" in obj


def test_design_cli_rejects_unknown_objective(capsys):
    from trussdesign.cli import main

    assert (
        main(["design", "--target", "bogus", "--scale", "ci", "--n-init", "2", "--steps", "1"]) == 2
    )
    assert "unknown objective" in capsys.readouterr().err

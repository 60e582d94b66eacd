"""Latent tools, inverse-design objectives and the optimization loop, exports."""

import json

import numpy as np
import pytest
import torch

from trussdesign.core import elasticity as el
from trussdesign.trusses import elementary
from trussdesign.trusses.export import truss_json, truss_stl
from trussdesign.vae.decode import decode_and_homogenize
from trussdesign.vae.inverse import OBJECTIVES, fe_objective, inverse_design, objective, optimize
from trussdesign.vae.latent import axis_groups, lerp, path_roughness, slerp, traverse
from trussdesign.vae.model import VAEConfig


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
    # one source: the elasticity functions take tensors too, differentiably
    e = el.engineering_constants(el.from_orthotropic_components(s9.requires_grad_(True)))
    ref = el.engineering_constants(C)
    np.testing.assert_allclose(e["E"][0].detach().numpy(), ref["E"], rtol=1e-12)
    np.testing.assert_allclose(e["nu"][0].detach().numpy(), ref["nu"], rtol=1e-12)
    e["E"][0, 1].backward()
    assert s9.grad is not None and torch.isfinite(s9.grad).all()
    s9 = s9.detach()
    KV, GV = el.voigt_moduli(C)
    assert float(OBJECTIVES["maximize-KV/GV"](s9)[0]) == pytest.approx(-KV / GV)
    assert float(OBJECTIVES["maximize-E22"](s9)[0]) == pytest.approx(-ref["E"][1])
    np.testing.assert_allclose(fe_objective("minimize-nu21", C[None]), [ref["nu"][3]])
    assert float(objective("match", el.orthotropic_components(C))(s9)[0]) == pytest.approx(0)
    with pytest.raises(ValueError, match="unknown objective"):
        objective("make-it-blue")
    with pytest.raises(ValueError, match="unknown objective"):
        objective("maximize-E44")
    with pytest.raises(ValueError, match="9 stiffness components"):
        objective("match")


def test_every_property_has_both_objectives_and_matches_numpy():
    from trussdesign.vae.inverse import PROPERTIES, fe_property, split_objective, to_property

    C = el.isotropic_stiffness(1.0, 0.2)
    C[1, 1] += 0.3
    C[3, 3] *= 0.5
    C = np.stack([C, np.full((6, 6), np.nan)])  # the second design is invalid
    ec, (KV, GV) = el.engineering_constants(C[:1]), el.voigt_moduli(C[:1])
    ref = {"E11": ec["E"][0, 0], "E22": ec["E"][0, 1], "E33": ec["E"][0, 2], "KV": KV[0],
           "GV": GV[0], "KV/GV": KV[0] / GV[0],
           **{k: ec["nu"][0, i] for i, k in enumerate(("nu12", "nu13", "nu23", "nu21", "nu31",
                                                       "nu32"))}}  # fmt: skip
    assert set(PROPERTIES) == set(ref)
    for prop, value in ref.items():
        got = fe_property(prop, C)
        assert got[0] == pytest.approx(value, rel=1e-12) and np.isnan(got[1])
        for sense in ("maximize", "minimize"):
            name = f"{sense}-{prop}"
            assert split_objective(name)[0] == prop
            np.testing.assert_allclose(to_property(name, fe_objective(name, C)), got)


@pytest.fixture(scope="module")
def tiny_vae(tmp_path_factory):
    """A 120-truss dataset and a 10-epoch VAE whose decoded trusses are valid: enough to
    exercise the loops, not to design."""
    from trussdesign.pipelines import cached_vae
    from trussdesign.trusses.dataset import build_dataset, load_dataset
    from trussdesign.vae.training import VAEOptions

    folder = tmp_path_factory.mktemp("inverse") / "ds"
    build_dataset(folder, 120, seed=1, chains=10, shard_size=60, workers=1, progress=False)
    data = {**load_dataset(folder), "folder": folder}
    options = VAEOptions(latent=(2, 4, 2), epochs=10, width=0.1, batch_size=32, lr=2e-3)
    model, scaler, info = cached_vae(data, options, progress=False)
    return data, model, scaler, info


def test_optimization_loop_and_fe_check(tiny_vae):
    from trussdesign.vae.inverse import path_objective

    data, model, scaler, _ = tiny_vae
    r = optimize(model, scaler, data, "maximize-E22", n_init=5, steps=7, lr=0.05, record_every=3)
    # recorded: the start, every 3 steps and the end
    assert r.steps.tolist() == [0, 3, 6, 7]
    assert r.path.shape == (4, 5, 8) and r.predicted.shape == (5,) and r.fe.shape == (5,)
    # the initial guesses are the training structures with the largest FE-labelled E22
    E22 = el.engineering_constants(el.from_orthotropic_components(data["stiffness"]))["E"][:, 1]
    assert set(r.initial_index) == set(np.argsort(-E22)[:5])
    along = path_objective(model, scaler, "maximize-E22", r.path)
    assert along.shape == (4, 5)
    np.testing.assert_allclose(along[-1], r.predicted, rtol=1e-5)
    ok = r.checked.valid[-5:]
    assert np.isfinite(r.fe[ok]).all() and np.isnan(r.fe[~ok]).all()
    np.testing.assert_array_equal(r.path_fe[-1], r.fe)
    assert [t is not None for t in r.path_trusses(3)] == ok.tolist()
    assert r.path_trusses(r.best.step)[r.best.candidate] is r.best.truss
    # the result is the best by FE over the whole path, and its record is self-consistent
    b = r.best
    assert b.fe == np.nanmin(r.path_fe) == r.path_fe[b.step, b.candidate]
    assert r.final_best.fe == np.nanmin(r.fe) >= b.fe
    np.testing.assert_array_equal(b.z, r.path[b.step, b.candidate])
    np.testing.assert_array_equal(r.path_C[b.step, b.candidate], b.C)
    again = decode_and_homogenize(model, b.z)
    # (a single point decodes like a batch up to float32 rounding)
    np.testing.assert_allclose(fe_objective("maximize-E22", again.C), [b.fe], rtol=1e-6)
    assert -b.fe == pytest.approx(el.engineering_constants(b.C)["E"][1])
    with pytest.raises(ValueError, match="positive"):
        optimize(model, scaler, data, "maximize-E22", n_init=5, steps=0)


def test_fe_guided_refinement_only_improves_and_is_seeded(tiny_vae):
    from trussdesign.vae.inverse import refine

    data, model, scaler, _ = tiny_vae
    r = optimize(model, scaler, data, "minimize-nu21", n_init=4, steps=4, record_every=2)
    z, fe = r.path.reshape(-1, 8), r.path_fe.ravel()
    kw = dict(betas=(0.5, 0.1), rounds=2, parents=3, children=4)
    a = refine(model, "minimize-nu21", z, fe, np.random.default_rng(3), **kw)
    b = refine(model, "minimize-nu21", z, fe, np.random.default_rng(3), **kw)
    assert a.evaluated == 2 * 2 * 3 * 4 and len(a.history) == 4
    np.testing.assert_array_equal(a.fe, b.fe)  # same seed, same search
    assert (np.diff(a.history) <= 0).all() and a.history[0] <= np.nanmin(fe)
    best = a.best
    assert best.fe == pytest.approx(a.fe.min(), rel=1e-6) and a.fe.min() == a.history[-1]
    nu21 = el.engineering_constants(decode_and_homogenize(model, best.z).C)["nu"][0, 3]
    assert nu21 == pytest.approx(best.fe, rel=1e-6)
    with pytest.raises(ValueError, match="valid"):
        refine(model, "minimize-nu21", z[:2], [np.nan, np.nan], np.random.default_rng(0))


def test_inverse_design_pipeline_is_the_search_plus_refinement(tiny_vae, tmp_path):
    """One call: the same gradient search and refinement as the parts, the better of the two
    as the best, the percentage beyond the training extreme from its definition, exports that
    homogenize back to the reported property."""
    from trussdesign.cli import homogenize_records
    from trussdesign.trusses.structures import load_structures
    from trussdesign.vae.inverse import fe_property, refine, training_extreme

    data, model, scaler, info = tiny_vae
    train = info["split"]["train"]
    res = inverse_design(model, scaler, data, "minimize-nu21", train, n_init=4, steps=4,
                         refine_rounds=1, seed=3)  # fmt: skip
    r = optimize(model, scaler, data, "minimize-nu21", n_init=4, steps=4, train_index=train)
    np.testing.assert_array_equal(res.search.path_fe, r.path_fe)
    ref = refine(model, "minimize-nu21", r.path.reshape(-1, 8), r.path_fe.ravel(),
                 np.random.default_rng(3), rounds=1)  # fmt: skip
    assert res.refinement.best.fe == ref.best.fe
    assert res.best.fe == min(r.best.fe, ref.best.fe)
    ext = training_extreme("minimize-nu21", data, train)
    nu21 = el.engineering_constants(el.from_orthotropic_components(data["stiffness"][train]))
    assert ext == pytest.approx(nu21["nu"][:, 3].min(), rel=1e-12)
    assert res.training_extreme == ext and res.n_training == len(train)
    v = res.value(res.best)
    assert v == res.best.fe  # minimize: the objective is the property itself
    assert res.beyond_percent(res.best) == pytest.approx(100 * (ext - v) / abs(ext))
    s = res.summary()
    assert s["best_fe"] == v and s["refine_evaluated"] == ref.evaluated
    line = res.describe()  # one readable sentence, no "None"
    assert "None" not in line and f"{v:.4g}" in line and "refinement" in line, line
    files = res.export(tmp_path / "best", n=1)
    (rec,) = homogenize_records(load_structures(files["json"]))
    assert fe_property("nu21", np.array(rec["C"])[None])[0] == pytest.approx(v, rel=1e-9)
    assert files["stl"].stat().st_size > 0
    res.search.best = None  # no valid design: said so in words
    assert "gradient search: no valid design" in res.describe()


def test_design_cli_reports_gradient_and_refined_designs(tiny_vae, monkeypatch, capsys, tmp_path):
    import trussdesign.pipelines as gen
    from trussdesign.cli import main

    monkeypatch.setattr(gen, "preset_vae", lambda scale, seed, progress=False: tiny_vae)
    args = ["design", "--target", "maximize-KV/GV", "--scale", "ci", "--n-init", "3"]
    assert main([*args, "--steps", "2", "--refine", "1", "--stl", str(tmp_path / "b.stl")]) == 0
    out = json.loads(capsys.readouterr().out)
    # 4 radii x 1 round x at most 10 parents x 20 children (fewer parents while the pool is small)
    assert len(out["candidates"]) == 3 and 0 < out["refined"]["evaluated"] <= 4 * 10 * 20
    assert out["best"]["fe"] == min(out["gradient_best"]["fe"], out["refined"]["fe"])
    assert out["best"]["property"] == -out["best"]["fe"]  # K_V/G_V itself
    assert "octant" in out["best"]["structure"] and (tmp_path / "b.stl").stat().st_size > 0


def test_exports(tmp_path):
    import pyvista as pv

    t = elementary("bcc")
    p = truss_stl(t, tmp_path / "bcc.stl", n=2, cell_size=10.0)
    mesh = pv.read(str(p))
    assert mesh.n_cells > 100
    from trussdesign.core.homogenize import homogenize

    # the export's radius is the FE's radius at the same density
    assert t.radius_for_density(0.15) == pytest.approx(homogenize(t).radius, rel=1e-14)
    r_mm = homogenize(t).radius * 10.0 / 2  # octant units -> mm (unit cell side 10 mm = 2 units)
    assert mesh.bounds[1] - mesh.bounds[0] == pytest.approx(2 * 10.0 + 2 * r_mm, abs=0.05)
    obj = truss_json(t, tmp_path / "bcc.json", relative_density=0.1)
    assert json.loads((tmp_path / "bcc.json").read_text()) == obj and "octant" in obj


def test_design_cli_rejects_unknown_objective(capsys):
    from trussdesign.cli import main

    assert main(["design", "--target", "bogus", "--scale", "ci"]) == 2  # before any training
    assert "unknown objective" in capsys.readouterr().err


def test_design_cli_matches_a_stiffness_vector(tiny_vae, monkeypatch, capsys):
    import trussdesign.pipelines as gen
    from trussdesign.cli import main

    data, _, _, info = tiny_vae
    monkeypatch.setattr(gen, "preset_vae", lambda scale, seed, progress=False: tiny_vae)
    target = data["stiffness"][info["split"]["train"][7]]
    args = ["design", "--target", "match", "--stiffness", *map(str, target), "--scale", "ci"]
    assert main([*args, "--n-init", "2", "--steps", "2", "--refine", "0"]) == 0
    out = json.loads(capsys.readouterr().out)
    # the closest training truss is the target itself; no refinement was asked for
    assert out["initial_best_fe"] == pytest.approx(0.0, abs=1e-12) and "refined" not in out
    assert main(["design", "--target", "match", "--scale", "ci"]) == 2
    assert "9 stiffness components" in capsys.readouterr().err


def test_design_benchmark_reports_its_parts(tiny_vae, monkeypatch, capsys):
    import trussdesign.pipelines as gen
    from trussdesign.bench import main

    monkeypatch.setattr(gen, "preset_vae", lambda scale, seed, progress=False: tiny_vae)
    assert main(["design", "--scale", "ci", "--n-init", "3", "--steps", "4"]) == 0
    out = capsys.readouterr().out
    assert "gradient search" in out and "15 points" in out and "per 1,000 FE checks" in out


def test_decoded_mechanisms_are_invalid(tiny_vae, monkeypatch):
    import dataclasses

    import trussdesign.vae.decode as decode

    _, model, _, _ = tiny_vae
    z = np.random.default_rng(0).standard_normal((3, 8)) * 0.1
    real = decode.homogenize
    before = decode_and_homogenize(model, z)
    assert before.valid.all()

    def flag_first(trusses, *args, **kw):  # the FE says the first design is a mechanism
        res = real(trusses, *args, **kw)
        return dataclasses.replace(res, mechanism=np.arange(len(trusses)) == 0)

    monkeypatch.setattr(decode, "homogenize", flag_first)
    after = decode_and_homogenize(model, z)
    assert after.valid.tolist() == [False, True, True] and after.trusses[0] is None
    assert np.isnan(after.C[0]).all() and np.isnan(after.radius[0])
    np.testing.assert_array_equal(after.C[1:], before.C[1:])


def test_inverse_design_labels_and_exports_designs_as_its_data(tiny_vae, tmp_path):
    """By default the data's rules and strut count (its store's meta); given ones are used by
    every FE check, written into the summary and the export, which then homogenizes back to
    the reported value."""
    from trussdesign.cli import homogenize_records
    from trussdesign.trusses.structures import load_structures
    from trussdesign.vae.inverse import fe_property

    data, model, scaler, info = tiny_vae
    train = info["split"]["train"]
    kw = dict(n_init=3, steps=2, refine_rounds=1, seed=0)
    own = inverse_design(model, scaler, data, "maximize-E22", train, **kw)
    assert own.conventions == {"rules": "paper-text", "mirror_struts": "merged"}
    res = inverse_design(model, scaler, data, "maximize-E22", train, mirror_struts="doubled",
                         rules="authors", **kw)  # fmt: skip
    assert res.summary()["mirror_struts"] == "doubled" and res.summary()["rules"] == "authors"
    again = decode_and_homogenize(model, res.best.z, rules="authors", mirror_struts="doubled")
    np.testing.assert_allclose(again.C[0], res.best.C, rtol=1e-6)
    files = res.export(tmp_path / "doubled")
    (rec,) = homogenize_records(load_structures(files["json"]))
    v = fe_property("E22", np.array(rec["C"])[None])[0]
    assert v == pytest.approx(res.value(res.best), rel=1e-6)

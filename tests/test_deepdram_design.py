"""The size-agnostic pipeline: tiling samples, the size-agnostic model with unit cells, the
Deep-DRAM design and sweep, and the 2.5D STL export."""

import json

import numpy as np
import pytest

from trussdesign.deepdram.design import (
    MSE_THRESHOLD,
    DeepDRAMModels,
    design_tiling,
    fe_check,
    heatmap_targets,
    pack,
    sweep,
    tiling_mse,
    unpack,
)
from trussdesign.deepdram.training import (
    predict_sizes,
    train_cvae,
    train_forward,
    train_size_agnostic,
)
from trussdesign.io.mesh import network_mesh
from trussdesign.networks import PROPERTY_NAMES, unit_cell_properties
from trussdesign.networks.datasets import _Triples, build_tiling_samples, sample_tilings
from trussdesign.networks.export import network_stl
from trussdesign.networks.network import from_design, tile
from trussdesign.networks.specimen import MATERIAL
from trussdesign.networks.tiling_solver import specimen_properties


@pytest.fixture(scope="module")
def models(cells, tmp_path_factory):
    root = tmp_path_factory.mktemp("dd")
    fwd, sc, _ = train_forward(cells, root / "f", epochs=5, width=0.2, lr=1e-3)
    cv, _ = train_cvae(cells, fwd, sc, root / "c", epochs=3, width=0.2)
    n = 30
    triples = sample_tilings(n, [(2, 2), (4, 2)], 40, np.random.default_rng(0))
    store = build_tiling_samples(
        root / "t",
        cells["design"][:n],
        triples,
        [(2, 2), (4, 2)],
        chunk=16,
        workers=1,
        progress=False,
    )
    tl = store.read()
    sm, ss, info = train_size_agnostic(tl, root / "s", epochs=3, width=0.2, lr=1e-3, cells=cells)
    return DeepDRAMModels(fwd, sc, cv, size_model=sm, size_scalers=ss, size_info=info, tilings=tl)


def test_pack_roundtrip():
    d = (np.random.default_rng(0).random((50, 42)) < 0.4).astype(np.uint8)
    np.testing.assert_array_equal(unpack(pack(d)), d)
    assert pack(np.ones((1, 42)))[0] == 2**42 - 1


def test_heatmap_targets_are_the_paper_grid():
    nu, T = heatmap_targets()
    assert len(nu) == 14 and nu[0] == -1.0 and nu[-1] == pytest.approx(1.6)
    assert T.shape == (196, 4) and np.all(T[:, :2] == 0.03)
    assert T[1 * 14 + 2, 2] == pytest.approx(-0.8) and T[1 * 14 + 2, 3] == pytest.approx(-0.6)


def test_sample_tilings_distinct_and_full_product():
    sizes = [(2, 2), (2, 4), (4, 4)]
    t = sample_tilings(10, sizes, 12, np.random.default_rng(1))
    assert len(np.unique(t, axis=0)) == 12 and t[:, 0].max() < 10
    full = sample_tilings(10, sizes, 10**6, None)
    product = {(c, a, b) for c in range(10) for a, b in sizes}  # every (cell, D1, D2) once
    assert len(full) == 30 and {tuple(r) for r in full.tolist()} == product
    lazy = _Triples(full, 10, sizes)
    assert lazy.rows is None  # the full product is not stored
    np.testing.assert_array_equal(lazy[slice(7, 19)], full[7:19])
    assert _Triples(t, 10, sizes).rows is t


def test_tiling_samples_match_direct_fe_and_resume(cells, tmp_path):
    designs = cells["design"][:5]
    triples = np.array([[0, 2, 2], [3, 2, 2], [1, 4, 2], [4, 2, 4]])
    sizes = [(2, 2), (4, 2), (2, 4)]
    store = build_tiling_samples(
        tmp_path, designs, triples, sizes, chunk=3, workers=1, progress=False
    )
    data = store.read()
    for row, (i, D1, D2) in enumerate(triples):
        ref = specimen_properties(designs[i : i + 1], D1, D2)
        for k in PROPERTY_NAMES:
            assert data[k][row] == pytest.approx(ref[k][0], rel=1e-9)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    build_tiling_samples(tmp_path, designs, triples, sizes, chunk=3, workers=1, progress=False)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before
    with pytest.raises(ValueError, match="no tilings"):
        build_tiling_samples(tmp_path / "x", designs, np.zeros((0, 3)), sizes)


def test_size_agnostic_with_unit_cells(models):
    info, tl = models.size_info, models.tilings
    xs, ys = models.size_scalers
    assert xs.data_min_[42] == 1 and xs.data_max_[42] == 4  # unit cells enter as 1 x 1
    assert len(info["split"]["test"]) == 4  # 10% of the 40 tilings, tilings only
    p = predict_sizes(models.size_model, models.size_scalers, tl["design"][:3], 2, 2)
    assert p.shape == (3, 4) and np.isfinite(p).all()


def test_sweep_agrees_with_single_designs(models):
    target = np.array([0.03, 0.03, 0.2, 0.2])
    one = design_tiling(models, target, 4, 2, n=300, seed=5)
    assert np.all(np.diff(one.mse) >= 0) and one.distinct == len(one.designs)
    # every candidate lies in the design space; connected ones outside it are counted, dropped
    from trussdesign.networks.network import in_design_space

    assert in_design_space(one.designs).all() and one.valid + one.outside <= one.generated
    np.testing.assert_allclose(one.mse, tiling_mse(one.predicted, target))
    targets = np.array([target, [0.03, 0.03, -0.4, -0.4]])
    sw = sweep(models, targets, [(2, 2), (4, 2)], n=300, seed=5, block=1, keep=3)
    assert sw.mse.shape == (2, 2) and sw.design.shape == (2, 2, 42)
    # block=1 and seed + 0 for the first target: the same candidates as design_tiling
    assert sw.mse[1, 0] == pytest.approx(one.mse[0])
    np.testing.assert_array_equal(sw.design[1, 0], one.designs[0])
    assert sw.n_below[1, 0] == int((one.mse < MSE_THRESHOLD).sum())
    top = sw.top_mse[1, 0]
    assert top[0] == sw.mse[1, 0] and np.all(np.diff(top[np.isfinite(top)]) >= 0)
    assert sw.predictions <= 2 * sw.distinct


def test_fe_check_and_2p5d_stl(cells, tmp_path):
    # closed form, independent of the FE code: the 24-strut grid of horizontal and vertical
    # struts (no diagonals) tiled D1 x D2 is 3 D2 + 1 rows of bars along 1 over a height of
    # D2 cells (3 D1 + 1 columns along 2) and has no transverse coupling: nu12 = nu21 = 0
    grid = np.zeros((1, 42), np.uint8)
    grid[0, :24] = 1
    t, W = MATERIAL["t"], 22.5  # strut width and cell size, mm
    for D1, D2 in ((2, 2), (4, 2), (2, 6)):
        fe = fe_check(grid, D1, D2)[0]
        np.testing.assert_allclose(fe[:2], [(3 * D2 + 1) * t / (D2 * W),
                                            (3 * D1 + 1) * t / (D1 * W)], rtol=1e-10)  # fmt: skip
        np.testing.assert_allclose(fe[2:], 0.0, atol=1e-12)
    fe = fe_check(cells["design"][:2], 2, 2)
    assert fe.shape == (2, 4) and np.isfinite(fe).all()
    m = network_mesh([[0, 0], [10, 0]], [[0, 1]], t=1.0, T=10.0, n_sides=8)
    pillar = 0.5 * 8 * 0.5**2 * np.sin(2 * np.pi / 8) * 10.0  # regular octagon, radius t/2
    assert m.volume == pytest.approx(10 * 1 * 10 + pillar)  # one solid: half of each pillar in
    open_edges = m.extract_feature_edges(
        boundary_edges=True, non_manifold_edges=True, feature_edges=False, manifold_edges=False
    )
    assert open_edges.n_cells == 0
    net = tile(cells["design"][0], 2, 2)
    path = network_stl(net, tmp_path / "tiling.stl")
    assert path.stat().st_size > 1000
    with pytest.raises(ValueError, match="no struts"):
        network_mesh([[0, 0]], np.zeros((0, 2), int))
    assert from_design(cells["design"][0]).edges.shape[1] == 2
    json.dumps(fe.tolist())


def test_deepdram_cli(tmp_path, capsys):
    from trussdesign.cli import main

    stl = tmp_path / "best.stl"
    argv = [
        "deepdram",
        "--target",
        "0.03",
        "0.03",
        "0.2",
        "0.2",
        "--size",
        "2",
        "4",
        "--scale",
        "ci",
        "--candidates",
        "200",
        "--fe",
        "2",
        "--stl",
        str(stl),
    ]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["size"] == [2, 4] and out["generated"] == 200 and len(out["best"]) == 2
    target = np.array([0.03, 0.03, 0.2, 0.2])
    for b in out["best"]:
        fe = np.array([b["fe"][k] for k in PROPERTY_NAMES])
        assert b["mse_fe"] == pytest.approx(((fe - target) ** 2).mean())
        assert len(b["design"]) == 42
    assert out["best"][0]["mse_predicted"] <= out["best"][1]["mse_predicted"]
    assert stl.stat().st_size > 1000


def test_deepdram_cli_rejects_bad_size(capsys):
    from trussdesign.cli import main

    argv = ["deepdram", "--target", "0.03", "0.03", "0.2", "0.2", "--size", "0", "4"]
    assert main(argv) == 2
    assert "tiling sizes" in capsys.readouterr().err


def test_d4_symmetries_are_exact_for_cells_and_transpose_for_tilings(cells):
    from trussdesign.networks.network import symmetry_indices

    idx, tr = symmetry_indices()
    assert len({tuple(r) for r in idx}) == 8 and tr.tolist() == [False, True] * 4
    assert sorted(idx[5]) == list(range(42))  # permutations
    from trussdesign.deepdram.training import cell_symmetries

    d = cells["design"][:6]
    for readout in ("two-edge", "paper"):
        ref = unit_cell_properties(d, readout=readout)
        ref = np.column_stack([ref[k] for k in PROPERTY_NAMES])
        exact = []
        for g in range(8):
            p = unit_cell_properties(d[:, idx[g]], readout=readout)
            p = np.column_stack([p[k] for k in PROPERTY_NAMES])
            exact.append(np.allclose(p[:, [1, 0, 3, 2]] if tr[g] else p, ref, atol=1e-12))
        # the symmetries the training may use are exactly those that hold
        assert exact == [g < cell_symmetries(readout) for g in range(8)], readout
    t = specimen_properties(d[:2], 4, 2)
    tt = specimen_properties(d[:2, idx[1]], 2, 4)
    np.testing.assert_allclose(tt["nu21"], t["nu12"], atol=1e-12)
    np.testing.assert_allclose(tt["E22_rel"], t["E11_rel"], atol=1e-12)


def test_symmetry_augmented_loss_maps_inputs_and_labels():
    import torch

    from trussdesign.deepdram.training import SymmetryAugmentedLoss, symmetric_scaler
    from trussdesign.networks.network import symmetry_indices

    idx, tr = symmetry_indices()

    class Recorder(torch.nn.Module):
        def forward(self, x):
            self.seen = x
            return torch.zeros(len(x), 4)

    bits = (torch.rand(64, 42) < 0.5).float()
    x = torch.cat([bits, torch.full((64, 1), 0.25), torch.full((64, 1), 0.75)], 1)
    y = torch.tensor([[0.1, 0.2, 0.3, 0.4]]).repeat(64, 1)
    cell = torch.arange(64) < 32
    m, loss = Recorder().train(), SymmetryAugmentedLoss(seed=1, cell_group=8)
    value, _ = loss(m, {"x": x, "y": y, "cell": cell}, epoch=0)
    seen = m.seen
    for r in range(64):
        allowed = range(8) if cell[r] else range(2)
        g = [g for g in allowed if torch.equal(seen[r, :42], bits[r, idx[g]])]
        assert g, f"record {r}: not an allowed symmetry image"
        swapped = bool(seen[r, 42] == 0.75)
        assert swapped == any(tr[k] for k in g) or len({tr[k] for k in g}) > 1
    m.eval()
    loss(m, {"x": x, "y": y}, epoch=0)
    assert torch.equal(m.seen, x)  # validation batches untouched
    assert float(value) == pytest.approx(float((y**2).mean()))  # labels permuted, same MSE
    sc = symmetric_scaler(np.array([[0.0, 1.0], [2.0, 3.0]]), [1, 0])
    assert sc.data_min_.tolist() == [0, 0] and sc.data_max_.tolist() == [3, 3]


def test_symmetric_prediction_is_exactly_invariant(cells, tmp_path):
    from trussdesign.deepdram.training import predict
    from trussdesign.networks.network import symmetry_indices

    idx, tr = symmetry_indices()
    d = cells["design"][:5].astype(np.float32)
    for readout, group in (("two-edge", (1, 3, 6)), ("paper", (1,))):
        fwd, sc, info = train_forward(cells, tmp_path / f"f-{readout}", epochs=2, width=0.2,
                                      augment=True, readout=readout)  # fmt: skip
        assert fwd.symmetric and np.allclose(sc.data_min_[[0, 2]], sc.data_min_[[1, 3]])
        p = predict(fwd, sc, d)
        for g in group:
            q = predict(fwd, sc, d[:, idx[g]])
            np.testing.assert_allclose(q[:, [1, 0, 3, 2]] if tr[g] else q, p, atol=1e-6)
    tl = {
        "design": np.repeat(cells["design"][:20], 2, axis=0),
        "D1": np.tile([2, 4], 20),
        "D2": np.tile([4, 2], 20),
    }
    for k in PROPERTY_NAMES:
        tl[k] = np.repeat(cells[k][:20], 2)
    sm, ss, _ = train_size_agnostic(
        tl, tmp_path / "s", epochs=2, width=0.2, cells=cells, augment=True
    )
    a = predict_sizes(sm, ss, d, 4, 2)
    b = predict_sizes(sm, ss, d[:, idx[1]], 2, 4)
    np.testing.assert_allclose(b[:, [1, 0, 3, 2]], a, atol=1e-6)


def test_window_designs_are_fe_confirmed(models):
    from trussdesign.deepdram.design import window_designs

    req = np.array([[0.05, 0.05, 0.3, 0.3]])
    lower, upper = [0.0, 0.0, -1.0, -1.0], [0.25, 0.25, 2.0, 2.0]  # wide: most designs qualify
    w = window_designs(models, req, 2, 2, lower, upper, n=200, want=5, max_checks=40, chunk=10)
    assert 0 < len(w.designs) <= 5 and w.checked <= 40
    np.testing.assert_allclose(w.fe, fe_check(w.designs, 2, 2))
    assert np.all((w.fe >= lower) & (w.fe <= upper))
    none = window_designs(
        models, req, 2, 2, [0, 0, 5, 5], [1, 1, 6, 6], n=50, max_checks=20, chunk=10
    )
    assert len(none.designs) == 0 and none.predicted_inside == 0
    assert none.checked == min(20, none.candidates)


def test_similar_designs_are_new_per_size_and_fe_confirmed(models):
    """Fig. 4b: each size gets a design not shown at an earlier one, inside the window by the
    specimen FE; a window nothing reaches leaves the size empty, with its checks counted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from trussdesign.deepdram.analysis import similar_designs
    from trussdesign.plot import charts

    req = np.array([[0.05, 0.05, 0.3, 0.3]])
    lower, upper = [0.0, 0.0, -1.0, -1.0], [0.25, 0.25, 2.0, 2.0]  # wide: most designs qualify
    picks = similar_designs(models, req, [(2, 2), (4, 2), (2, 2)], lower, upper, n=200,
                            max_checks=40)  # fmt: skip
    found = [p for p in picks if p.design is not None]
    assert len(found) >= 2 and [p.size for p in picks] == [(2, 2), (4, 2), (2, 2)]
    assert len({p.design.tobytes() for p in found}) == len(found)  # never the same cell twice
    for p in found:
        rec = p.record()
        fe = np.array([rec[k] for k in PROPERTY_NAMES])
        np.testing.assert_allclose(fe, fe_check(p.design, *p.size)[0], rtol=1e-8, atol=1e-12)
        assert np.all((fe >= lower) & (fe <= upper)) and rec["found"] and rec["checked"] >= 1
    none = similar_designs(models, req, [(2, 2)], [0, 0, 5, 5], [1, 1, 6, 6], n=50,
                           max_checks=20)  # fmt: skip
    assert none[0].design is None and none[0].result is None
    assert none[0].record() == {"checked": none[0].checked, "found": False}
    assert none[0].checked > 0
    fig = charts.similar_designs_row(picks[:2] + none)
    titles = [ax.get_title() for ax in fig.axes[:3]]
    assert titles[0].startswith("2 x 2\n") and titles[1].startswith("4 x 2\n")
    assert titles[2] == f"2 x 2: no new design in the window\nin {none[0].checked} FE checks"
    plt.close(fig)


def test_heatmap_fe_check_repeats_the_fe_of_accepted_cells(models):
    from trussdesign.deepdram.analysis import heatmap_fe_check

    targets = np.array([[0.03, 0.03, 0.2, 0.2], [0.03, 0.03, 0.3, 0.1], [0.03, 0.03, 5, 5]])
    sw = sweep(models, targets, [(2, 2), (4, 2)], n=200, seed=1)
    rows = heatmap_fe_check(sw, targets, 5, np.random.default_rng(0), threshold=1.0)
    accepted = (sw.mse <= 1.0).sum()
    assert len(rows) == accepted and accepted > 0
    assert 2 not in rows[:, 2]  # nu = 5 is never accepted
    from trussdesign.deepdram.design import TOLERANCES, within_tolerance

    for D1, D2, t, mse_model, mse_fe, within in rows:
        s = [tuple(x) for x in sw.sizes].index((D1, D2))
        assert mse_model == sw.mse[s, int(t)]
        fe = fe_check(sw.design[s, int(t)][None], int(D1), int(D2))
        assert mse_fe == pytest.approx(float(tiling_mse(fe, targets[int(t)])[0]), rel=1e-12)
        inside = np.all(np.abs(fe[0] - targets[int(t)]) <= TOLERANCES)
        assert within == float(inside) == float(within_tolerance(fe, targets[int(t)])[0])
    # the tolerance is what the MSE alone is not: nu = (0, 0) for (-0.4, -0.4) has MSE 0.08
    far = np.array([[0.03, 0.03, 0.0, 0.0]])
    assert tiling_mse(far, [0.03, 0.03, -0.4, -0.4])[0] < MSE_THRESHOLD
    assert not within_tolerance(far, [0.03, 0.03, -0.4, -0.4])[0]
    # at most per_size per size, drawn reproducibly
    few = heatmap_fe_check(sw, targets, 1, np.random.default_rng(0), threshold=1.0)
    assert len(few) <= 2
    again = heatmap_fe_check(sw, targets, 1, np.random.default_rng(0), threshold=1.0)
    np.testing.assert_array_equal(few, again)


def test_fe_maps_are_the_fe_of_every_best_design(models):
    """Fig. 5b's FE rows: every target's best design at every size through the FE, the MSE
    in the model's units; no design, no value (inf); accepted by FE where the sample says."""
    from trussdesign.deepdram.analysis import fe_mse_maps, heatmap_fe_check

    targets = np.array([[0.03, 0.03, 0.2, 0.2], [0.03, 0.03, -0.3, 0.1], [0.03, 0.03, 5, 5]])
    sw = sweep(models, targets, [(2, 2), (4, 2)], n=200, seed=1)
    sw.mse[1, 2] = np.inf  # as if no valid candidate
    fe = fe_mse_maps(sw, targets)
    assert fe.shape == sw.mse.shape and np.isinf(fe[1, 2])
    for s, (D1, D2) in enumerate(sw.sizes):
        for t in range(len(targets)):
            if np.isfinite(sw.mse[s, t]):
                ref = tiling_mse(fe_check(sw.design[s, t][None], int(D1), int(D2)), targets[t])
                assert fe[s, t] == pytest.approx(float(ref[0]), rel=1e-12)
    assert (fe[:, 2][np.isfinite(fe[:, 2])] > MSE_THRESHOLD).all()  # nu = 5 is out of reach
    rows = heatmap_fe_check(sw, targets, 5, np.random.default_rng(0), threshold=1.0)
    for D1, D2, t, _, mse_fe, _ in rows:  # the sampled check agrees with the maps
        s = [tuple(x) for x in sw.sizes].index((D1, D2))
        assert mse_fe == pytest.approx(fe[s, int(t)], rel=1e-12)


def test_stress_study_and_double_auxetic_search(models):
    from trussdesign.deepdram.analysis import double_auxetic_designs, stress_study

    g = stress_study(models, [0.03, 0.03, 0.2, 0.2], 2, 2, 4, np.random.default_rng(0), n=200,
                     stress_scale=0.03)  # fmt: skip
    assert g.designs.shape == (4, 42) and g.peaks.shape == (4, 2) and g.size == (2, 2)
    ref = specimen_properties(g.designs, 2, 2)
    np.testing.assert_allclose(g.peaks[:, 0], ref["max_von_mises_1"] / 0.03)
    one = design_tiling(models, np.array([0.03, 0.03, 0.2, 0.2]), 2, 2, n=200)
    assert g.accepted == int((one.mse < MSE_THRESHOLD).sum())
    # an impossible window falls back to the most double-auxetic FE-checked designs
    req = np.array([[0.03, 0.03, -0.4, -0.4]])
    f = double_auxetic_designs(models, req, 2, 2, [0, 0, -9.0, -9.0], [0.25, 0.25, -8.9, -8.9],
                               want=3, n=200, max_checks=20)  # fmt: skip
    assert f.selection == "most double-auxetic found" and f.confirmed == 0
    assert len(f.designs) <= 3 and f.checked <= 20
    nu_max = f.fe[:, 2:].max(1)
    assert np.all(np.diff(nu_max) >= 0)  # the most negative max(nu12, nu21) first
    np.testing.assert_allclose(f.fe, fe_check(f.designs, 2, 2))
    wide = double_auxetic_designs(models, req, 2, 2, [0, 0, -2, -2], [0.25, 0.25, 3, 3],
                                  want=3, n=200, max_checks=20)  # fmt: skip
    assert wide.selection == "window" and len(wide.designs) == 3
    s = f.summary()
    assert s["used"] == len(f.designs) and s["confirmed_in_window"] == 0
    assert s["max_nu_range"] == [nu_max.min(), nu_max.max()]
    assert s["double_auxetic_used"] == int((nu_max < 0).sum())


def test_stress_study_grows_its_candidates_to_the_count_and_summarizes(models):
    """A request that accepts fewer designs than asked is generated again with more
    candidates (at most ``max_n``); the summary's numbers are those of the readings."""
    from trussdesign.deepdram.analysis import stress_study
    from trussdesign.networks.features import peak_stress_readings

    target = [0.03, 0.03, 0.2, 0.2]
    few = design_tiling(models, np.array(target), 2, 2, n=100)
    want = int((few.mse < MSE_THRESHOLD).sum()) + 5
    g = stress_study(models, target, 2, 2, want, np.random.default_rng(0), n=100, max_n=400)
    assert 100 < g.candidates <= 400
    again = design_tiling(models, np.array(target), 2, 2, n=g.candidates)
    assert g.accepted == int((again.mse < MSE_THRESHOLD).sum())
    s = g.summary()
    assert s["candidates"] == g.candidates and s["analysed"] == len(g.mse)
    assert s["readings"] == peak_stress_readings(g.mse, g.peaks)
    assert s["difference_percent"] == s["readings"]["ratio, middle third"]
    lo, hi = g.extremes()
    assert s["peak_norm_low"] == pytest.approx(np.linalg.norm(g.peaks[lo]))
    assert s["peak_norm_high"] >= s["peak_norm_low"] > 0


def test_fe_check_summary_and_its_parity_chart():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from trussdesign.deepdram.analysis import fe_check_summary
    from trussdesign.plot import charts

    rows = np.array([[2, 2, 0, 0.01, 0.05, 1.0], [4, 2, 1, 0.02, 0.2, 0.0],
                     [6, 6, 2, 0.03, 0.1, 0.0]])  # fmt: skip
    s = fe_check_summary(rows)
    assert s == {"n": 3, "median_mse_model": 0.02, "median_mse_fe": 0.1,
                 "fe_accepted_fraction": 2 / 3, "fe_within_tolerance_fraction": 1 / 3}  # fmt: skip
    assert fe_check_summary(np.zeros((0, 6)))["median_mse_fe"] is None
    fig, ax = plt.subplots()
    assert charts.mse_parity(rows[:, 3], rows[:, 4], rows[:, 0] * rows[:, 1], 0.1, ax=ax) is fig
    np.testing.assert_allclose(ax.collections[0].get_offsets(), rows[:, 3:5])
    assert ax.get_xlim() == pytest.approx((0.005, 0.4)) and ax.get_xscale() == "log"
    plt.close(fig)


def test_request_errors_and_the_generated_cells_chart():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from trussdesign.deepdram.analysis import request_errors
    from trussdesign.networks import from_design, random_designs, specimen_test
    from trussdesign.plot import charts

    designs = random_designs(np.random.default_rng(1), 20, 2)
    results = [specimen_test(from_design(d)) for d in designs]
    got = np.array([[getattr(r, k) for k in PROPERTY_NAMES] for r in results])
    rows = request_errors(designs, got * 2, results)  # asked twice what they have: 50% off
    assert [r["error_percent"] for r in rows] == pytest.approx([50.0, 50.0])
    assert rows[0]["struts"] == int(designs[0].sum()) and rows[1]["fe"] == got[1].tolist()
    fig = charts.generated_cells(results, rows)
    titles = [ax.get_title() for ax in fig.axes[:4]]
    assert titles[0].startswith("I: asked") and "error 50%" in titles[0]
    assert titles[1].startswith("II: asked")
    plt.close(fig)


def test_a_broken_fe_check_fails_the_fig6_floor(models, monkeypatch):
    """Notebook 10's floor (each Fig. 6 group has analysed designs that FE accepts) holds with
    the specimen FE and fails when the FE is broken on purpose (every Poisson's ratio off by
    one): the floor reads the FE, not the model."""
    from trussdesign import ledger
    from trussdesign.deepdram import analysis

    floor = next(f for f in ledger.FLOORS if f.key == "stress.*.fe_accepted")

    def record():
        g = analysis.stress_study(models, [0.03, 0.03, 0.2, 0.2], 2, 2, 4,
                                  np.random.default_rng(0), n=200, stress_scale=0.03)  # fmt: skip
        return {"stress": [{"fe_accepted": g.fe_accepted}]}

    assert ledger.check(floor, record()) is None
    real = analysis.specimen_properties

    def broken(designs, D1=1, D2=1, **kw):
        out = dict(real(designs, D1, D2, **kw))
        out["nu12"], out["nu21"] = out["nu12"] + 1.0, out["nu21"] - 1.0
        return out

    monkeypatch.setattr(analysis, "specimen_properties", broken)
    assert ledger.check(floor, record()) is not None


def test_evaluate_cvae_scores_like_the_notebook_and_names_every_number():
    """``evaluate_cvae``: the forward model's best of 100 against the targets, its one-shot,
    the random generator's best of 100, the FE of the best designs, and the counts."""
    import torch
    from sklearn.preprocessing import MinMaxScaler

    from trussdesign.deepdram.design import evaluate_cvae
    from trussdesign.deepdram.models import CVAE, forward_model

    torch.manual_seed(0)
    cvae, fwd = CVAE(width=0.1).eval(), forward_model(0.1).eval()
    rng = np.random.default_rng(0)
    targets = np.column_stack([rng.uniform(0.01, 0.2, (6, 2)), rng.uniform(-0.5, 0.5, (6, 2))])
    scaler = MinMaxScaler().fit(targets)
    ev = evaluate_cvae(cvae, fwd, scaler, targets, seed=1, per_target=10, f1=0.5)
    assert ev["targets"] == 6 and ev["reconstruction_f1"] == 0.5
    assert 0 <= ev["valid_fraction"] <= 1 and 0 <= ev["distinct_per_target"] <= 10
    assert ev["best"].shape == (6, 42) and ev["fe"].shape == (int(ev["ok"].sum()), 4)
    assert ev["r2_best_of_100_random"] is not None  # random designs are always valid
    again = evaluate_cvae(cvae, fwd, scaler, targets, seed=1, per_target=10, f1=0.5)
    np.testing.assert_array_equal(again["best"], ev["best"])  # repeatable by seed


def test_refine_window_walks_into_a_window_the_starts_miss():
    """the FE-guided search confirms by FE, never repeats a design, keeps to the design space
    and to its budget; distance 0 inside the window, half-widths as units outside"""
    from trussdesign.deepdram.design import refine_window, window_distance
    from trussdesign.networks.network import in_design_space, random_designs

    lo, hi = np.array([0.0, 0.0, 0.2, 0.2]), np.array([1.0, 1.0, 0.4, 0.4])
    assert window_distance(np.array([[0.5, 0.5, 0.3, 0.3]]), lo, hi)[0] == 0.0
    assert window_distance(np.array([[0.5, 0.5, 0.5, 0.3]]), lo, hi)[0] == pytest.approx(1.0)
    starts = random_designs(np.random.default_rng(3), 28, 40)
    outside = window_distance(fe_check(starts, 2, 2), lo, hi) > 0
    starts = starts[outside]
    w = refine_window(starts, 2, 2, lo, hi, want=5, max_evals=3000, walkers=8, moves=12, seed=1)
    assert 0 < len(w.designs) <= 5 and w.checked <= 3000
    np.testing.assert_allclose(w.fe, fe_check(w.designs, 2, 2))
    assert (window_distance(w.fe, lo, hi) == 0).all() and in_design_space(w.designs).all()
    assert len(np.unique(w.designs, axis=0)) == len(w.designs)
    assert len(np.unique(w.checked_designs, axis=0)) == len(w.checked_designs)
    assert w.checked == len(w.checked_designs) - len(starts)
    again = refine_window(starts, 2, 2, lo, hi, want=5, max_evals=3000, walkers=8, moves=12,
                          seed=1)  # fmt: skip
    np.testing.assert_array_equal(again.designs, w.designs)  # repeatable by seed
    with pytest.raises(ValueError, match="design space"):
        refine_window(np.zeros((1, 42), np.uint8), 2, 2, lo, hi)


def test_double_auxetic_designs_fill_the_window_by_the_guided_search(models):
    from trussdesign.deepdram.analysis import double_auxetic_designs

    req = np.array([[0.05, 0.05, 0.3, 0.3]])
    lo, hi = [0.0, 0.0, 0.2, 0.2], [1.0, 1.0, 0.4, 0.4]
    plain = double_auxetic_designs(models, req, 2, 2, lo, hi, want=6, n=100, max_checks=20,
                                   min_confirmed=6)  # fmt: skip
    f = double_auxetic_designs(models, req, 2, 2, lo, hi, want=6, n=100, max_checks=20,
                               min_confirmed=6, refine_evals=3000)  # fmt: skip
    assert f.selection == "window (CVAE + FE-guided search)" and len(f.designs) == 6
    assert f.confirmed == 6 and f.confirmed_by_cvae == plain.confirmed < 6 and f.refine_checks > 0
    np.testing.assert_allclose(f.fe, fe_check(f.designs, 2, 2))

"""Deep-DRAM design space and specimen FE: closed forms, symmetries, batched = single."""

import json
import warnings
from math import comb

import numpy as np
import pytest

from trussdesign.cli import main
from trussdesign.networks import (
    EDGE_KIND,
    EDGES,
    MATERIAL,
    Z_GROUPS,
    SpecimenError,
    design_count,
    from_design,
    mirror_design,
    random_designs,
    specimen_properties,
    specimen_test,
    tile,
    transpose_design,
    unit_cell_properties,
    validity,
)

W = 22.5  # mm, one cell


@pytest.fixture(scope="module")
def designs():
    rng = np.random.default_rng(7)
    return np.concatenate([random_designs(rng, e, 8) for e in Z_GROUPS.values()])


def test_candidate_struts_and_counts():
    assert len(EDGES) == 42
    assert [EDGE_KIND.count(k) for k in "hvd"] == [12, 12, 18]
    assert len({tuple(sorted(e)) for e in EDGES.tolist()}) == 42
    assert design_count() == sum(comb(42, e) for e in (20, 24, 28, 32, 36))
    assert design_count() == pytest.approx(9.22e11, rel=1e-3)
    assert Z_GROUPS == {2.5: 20, 3.0: 24, 3.5: 28, 4.0: 32, 4.5: 36}


def test_validity_is_connectivity_of_all_16_nodes():
    full = np.ones(42, int)
    assert validity(full)[0]
    no_node_5 = full.copy()
    no_node_5[[k for k, e in enumerate(EDGES) if 5 in e]] = 0
    assert not validity(no_node_5)[0]
    verticals = np.zeros(42, int)
    verticals[12:24] = 1  # four separate columns
    assert not validity(verticals)[0]
    rng = np.random.default_rng(0)
    d = random_designs(rng, 24, 50)
    assert d.sum(axis=1).tolist() == [24] * 50 and validity(d).all()


def test_closed_form_moduli():
    verticals = np.zeros(42)
    verticals[12:24] = 1
    r = specimen_test(from_design(verticals))
    assert r.E22_rel == pytest.approx(4 * MATERIAL["t"] / W, rel=1e-12)
    assert r.E11_rel is None and "not connected" in r.errors[1]
    row = np.zeros(42)
    row[0:3] = 1
    r = specimen_test(from_design(row))
    assert r.E11_rel == pytest.approx(MATERIAL["t"] / W, rel=1e-12)
    assert "top edge" in r.errors[2]


def test_symmetries(designs):
    base = unit_cell_properties(designs)
    for axis in ("x", "y"):
        m = unit_cell_properties(mirror_design(designs, axis))
        for k in ("E11_rel", "E22_rel", "nu12", "nu21", "max_von_mises_1", "max_von_mises_2"):
            np.testing.assert_allclose(m[k], base[k], rtol=1e-10, atol=1e-14)
    t = unit_cell_properties(transpose_design(designs))
    for a, b in (("E11_rel", "E22_rel"), ("nu12", "nu21"), ("max_von_mises_1", "max_von_mises_2")):
        np.testing.assert_allclose(t[a], base[b], rtol=1e-10, atol=1e-14)


def test_batched_equals_single_and_paper_ranges(designs):
    batch = unit_cell_properties(designs)
    for b in range(0, len(designs), 7):
        s = specimen_test(from_design(designs[b]))
        assert s.E11_rel == pytest.approx(batch["E11_rel"][b], rel=1e-10)
        assert s.nu21 == pytest.approx(batch["nu21"][b], rel=1e-9, abs=1e-12)
        assert s.max_von_mises_2 == pytest.approx(batch["max_von_mises_2"][b], rel=1e-10)
    assert (batch["E11_rel"] > 0).all() and (batch["E11_rel"] < 0.25).all()


def test_tiling_of_full_cell_is_full_grid_and_mirrored_tiles_match():
    net = tile(np.ones(42), 3, 2)
    nx, ny = net.grid
    assert (nx, ny) == (10, 7)
    assert len(net.edges) == (nx - 1) * ny + nx * (ny - 1) + 2 * (nx - 1) * (ny - 1)
    rng = np.random.default_rng(1)
    d = random_designs(rng, 28, 1)[0]
    # cell (1, 0) of a 2x1 tiling is the x-mirror of the design
    t2 = tile(d, 2, 1)
    right = {tuple(sorted(e)) for e in t2.edges.tolist()}
    mirrored = tile(mirror_design(d, "x"), 1, 1)
    # node k = 4j + i of the lone cell sits at (i + 3, j) on the 7-wide grid: 7j + i + 3
    moved = lambda k: k + 3 * (k // 4) + 3
    shifted = {tuple(sorted((moved(a), moved(b)))) for a, b in mirrored.edges}
    assert shifted <= right


def test_tilings_batched_path_and_errors(designs):
    r = specimen_properties(designs[:2], 2, 3)
    s = specimen_test(tile(designs[1], 2, 3))
    assert r["nu12"][1] == pytest.approx(s.nu12)
    assert s.network.grid == (7, 10)
    bad = np.zeros((1, 42))
    bad[0, :3] = 1
    with pytest.raises(SpecimenError, match="not connected networks"):
        unit_cell_properties(bad)
    with pytest.raises(SpecimenError, match="no struts"):
        specimen_test(from_design(np.zeros(42)))


def test_floating_pieces_are_dropped_with_a_warning():
    from trussdesign.networks.network import Network, node_positions

    nodes = node_positions(4, 4)
    edges = [
        (0, 1),
        (1, 2),
        (2, 3),
        (12, 13),
        (13, 14),
        (14, 15),
        (0, 4),
        (4, 8),
        (8, 12),
        (3, 7),
        (7, 11),
        (11, 15),
        (5, 6),
    ]
    with pytest.warns(UserWarning, match="dropped"):
        r = specimen_test(Network(nodes, edges))
    assert r.E11_rel > 0 and r.E22_rel > 0


def test_specimen_cli(tmp_path, capsys, designs):
    src = tmp_path / "in.json"
    items = [
        {"design": designs[0].tolist()},
        {"design": designs[0].tolist(), "tiling": [2, 2]},
        {"grid": [4, 4], "edges": [[0, 1], [1, 2], [2, 3]]},
    ]
    src.write_text(json.dumps(items))
    assert main(["specimen", str(src), "-o", str(tmp_path / "o.json")]) == 0
    out = json.loads((tmp_path / "o.json").read_text())
    ref = unit_cell_properties(designs[:1])
    assert out[0]["E11_rel"] == pytest.approx(ref["E11_rel"][0])
    assert out[2]["E22_rel"] is None and "load case 2" in out[2]["error"]
    src.write_text(json.dumps({"design": [1] * 41}))
    assert main(["specimen", str(src)]) == 2
    assert "42 bits" in capsys.readouterr().err
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        src.write_text(json.dumps({"design": designs[0].tolist(), "colour": 1}))
        assert main(["specimen", str(src)]) == 2


def test_large_size_limit_recovers_a_one_over_d_law():
    from trussdesign.networks.datasets import large_size_limit

    D = np.arange(2, 21, 2)
    assert large_size_limit(D, 0.3 + 0.7 / D) == pytest.approx(0.3)
    assert large_size_limit([2, 4], [1.0, 2.0]) == 2.0  # too few sizes: largest one


def test_peak_stress_extremes_pick_within_the_middle_mse_band():
    from trussdesign.networks.features import peak_stress_extremes

    mse = np.array([0.01, 0.02, 0.03, 0.04, 0.05, 0.06])
    peaks = np.array([[0, 0], [9, 9], [3, 4], [1, 1], [5, 12], [100, 100]], float)
    # middle third of the MSE range: 0.0267..0.0433 -> designs 2, 3; norms 5 and 1.41
    assert peak_stress_extremes(mse, peaks) == (3, 2)
    assert peak_stress_extremes(mse[:2], peaks[:2]) == (0, 1)  # few designs: all of them
    with pytest.raises(ValueError, match="no designs"):
        peak_stress_extremes([], np.zeros((0, 2)))


def test_zones_probabilities_and_dominant_structures(designs):
    from trussdesign.networks.features import (
        dominant_structure,
        dominant_structures,
        stiffness_zones,
        strut_probability,
    )

    E = np.array([0.05, 0.01, 0.09, 0.03, 0.07, 0.02, 0.08, 0.04, 0.06])
    fe = np.column_stack([E - 0.005, E + 0.005, E, E])  # mean modulus E
    assert stiffness_zones(fe).tolist() == [1, 0, 2, 0, 2, 0, 2, 1, 1]  # terciles of E
    d = np.zeros((4, 42), np.uint8)
    d[:, :3] = 1
    d[:2, 5] = 1  # strut 5 in half of the designs, 3.5 struts on average
    np.testing.assert_allclose(strut_probability(d)[[0, 5, 6]], [1.0, 0.5, 0.0])
    dom = dominant_structure(d)
    assert dom.sum() == 4 and dom[[0, 1, 2, 5]].all()  # round(3.5) = 4 most probable struts
    # on real designs: zones partition them, each valid dominant structure is FE-tested
    sel = designs[:12]
    props = unit_cell_properties(sel)
    fe = np.column_stack([props[k] for k in ("E11_rel", "E22_rel", "nu12", "nu21")])
    zones = dominant_structures(sel, fe, 2, 2)
    assert sum(z["designs"] for z in zones) == 12
    for z in zones:
        if z["valid"]:
            ref = specimen_test(tile(z["dominant"], 2, 2))
            assert z["nu12"] == ref.nu12 and z["E11_rel"] == ref.E11_rel


def test_plot_specimen_draws_a_load_case(designs):
    import matplotlib

    matplotlib.use("Agg")
    from trussdesign.plot.charts import plot_specimen

    r = specimen_test(from_design(designs[0]))
    fig = plot_specimen(r, 1, stress_scale=0.03, vmin=0)
    lines = fig.axes[0].collections[-1]
    np.testing.assert_allclose(lines.get_array(), r.von_mises[1] / 0.03)
    r.displacement[0] = None
    with pytest.raises(ValueError, match="load case 1"):
        plot_specimen(r, 0)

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
    READOUT_FIELDS,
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
    """Moduli, peak stresses and the two-edge Poisson's ratios are invariant under both
    mirrors; the paper's one-edge read-out only under the mirror that keeps its edge (nu12 is
    read at the top edge: x-mirror; nu21 at the right edge: y-mirror); the transpose swaps
    the directions under both read-outs."""
    base = unit_cell_properties(designs)
    always = ("E11_rel", "E22_rel", "max_von_mises_1", "max_von_mises_2")
    for axis, kept in (("x", "nu12"), ("y", "nu21")):
        m = unit_cell_properties(mirror_design(designs, axis))
        one_edge = [f"{kept}_{r}" for r in ("paper", "paper_free")]
        two_edge = ("nu12_two_edge", "nu21_two_edge", "nu12_two_edge_all", "nu21_two_edge_all")
        for k in (*always, *two_edge, *one_edge):
            np.testing.assert_allclose(m[k], base[k], rtol=1e-10, atol=1e-14)
        lost = {"x": "nu21", "y": "nu12"}[axis]
        for r in ("paper", "paper_free"):
            assert not np.allclose(m[f"{lost}_{r}"], base[f"{lost}_{r}"])
    t = unit_cell_properties(transpose_design(designs))
    pairs = (("E11_rel", "E22_rel"), ("nu12", "nu21"), ("max_von_mises_1", "max_von_mises_2"),
             ("nu12_two_edge", "nu21_two_edge"))  # fmt: skip
    for a, b in pairs:
        np.testing.assert_allclose(t[a], base[b], rtol=1e-10, atol=1e-14)


def test_the_readouts_and_their_relation(designs):
    """The one-edge free-node strain of the top edge plus that of the mirrored specimen's top
    edge (the original bottom edge, sign flipped) is the two-edge strain; a specimen that is
    its own mirror image reads exactly half; the paper's reading (corners counted: 2 free of 4
    top nodes) is exactly half the free-node one for every cell; the moduli do not depend on
    the read-out; an independent sparse FE of each cell gives every read-out."""
    base = unit_cell_properties(designs)
    two = unit_cell_properties(designs, readout="two-edge")
    np.testing.assert_array_equal(two["nu12"], base["nu12_two_edge"])
    np.testing.assert_array_equal(base["nu12"], base["nu12_paper"])
    np.testing.assert_array_equal(two["E11_rel"], base["E11_rel"])
    my = unit_cell_properties(mirror_design(designs, "y"))
    np.testing.assert_allclose(base["nu12_paper_free"] + my["nu12_paper_free"],
                               base["nu12_two_edge"], rtol=1e-10, atol=1e-13)  # fmt: skip
    for nu in ("nu12", "nu21"):
        np.testing.assert_allclose(base[f"{nu}_paper"], 0.5 * base[f"{nu}_paper_free"],
                                   rtol=1e-12, atol=1e-15)  # fmt: skip
        # both edges over all 4 nodes, 2 of them gripped corners: half the two-edge strain
        np.testing.assert_allclose(base[f"{nu}_two_edge_all"], 0.5 * base[f"{nu}_two_edge"],
                                   rtol=1e-12, atol=1e-15)  # fmt: skip
    free = unit_cell_properties(designs[:5], readout="paper-free")  # a batch of another size:
    np.testing.assert_allclose(free["nu21"], base["nu21_paper_free"][:5], rtol=1e-12)  # ulps
    sym = np.zeros(42, np.uint8)
    sym[[0, 1, 2, 9, 10, 11, 12, 14, 15, 17, 18, 20, 21, 23]] = 1  # top/bottom rows + verticals
    sym = np.maximum(sym, mirror_design(sym, "y"))
    r = specimen_test(from_design(sym))
    assert r.nu12_paper_free == pytest.approx(0.5 * r.nu12_two_edge, rel=1e-10, abs=1e-14)
    for k in range(0, len(designs), 9):
        s = specimen_test(from_design(designs[k]), readout="two-edge")
        assert s.nu12 == pytest.approx(base["nu12_two_edge"][k], rel=1e-9, abs=1e-12)
        for f in READOUT_FIELDS:
            assert getattr(s, f) == pytest.approx(base[f][k], rel=1e-9, abs=1e-12), f
    with pytest.raises(ValueError, match="readout"):
        unit_cell_properties(designs[:1], readout="both")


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
    t2 = tile(d, 2, 1, flip="mirror")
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
        representative_design,
        stiffness_zones,
        strut_probability,
        zone_summaries,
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
    zones = dominant_structures(sel, fe, 2, 2, lower=[0, 0, -9, -9], upper=[1, 1, 9, 9])
    assert sum(z["designs"] for z in zones) == 12
    zone = stiffness_zones(fe)
    for k, z in enumerate(zones):
        if z["valid"]:
            ref = specimen_test(tile(z["dominant"], 2, 2))
            assert z["nu12"] == ref.nu12 and z["E11_rel"] == ref.E11_rel and z["in_window"]
        # the representative is a member of its zone, with that member's properties
        member = np.flatnonzero((sel == z["representative"]).all(1))
        assert len(member) and zone[member[0]] == k
        np.testing.assert_array_equal(z["representative_fe"], fe[member[0]])
    # the record: plain numbers by name, the FE result and the arrays left out
    rows = zone_summaries([*zones, {"designs": 0, "valid": False, "struts": 0}])
    assert rows[-1] == {"struts": 0, "valid": False}
    for z, row in zip(zones, rows, strict=False):
        assert row["representative"]["nu21"] == float(z["representative_fe"][3])
        assert set(row) - {"representative"} <= set(z) and "result" not in row
        json.dumps(row)
    # the representative is the most probable member: 3 of 4 designs share struts 0-2 and 5
    d4 = np.zeros((4, 42), np.uint8)
    d4[:, :3] = 1
    d4[:3, 5] = 1
    d4[3, 9] = 1
    assert representative_design(d4) == 0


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


def test_design_space_bounds_and_independent_streams():
    from trussdesign.networks.datasets import stream
    from trussdesign.networks.network import in_design_space

    full = np.ones((1, 42), np.uint8)  # the complete grid: 42 struts, connected
    assert validity(full)[0] and not in_design_space(full)[0]
    rng = np.random.default_rng(3)
    d22 = random_designs(rng, 22, 5)  # between the groups (Z_g 2.75)
    d20 = random_designs(rng, 20, 5)
    assert in_design_space(d22).all() and not in_design_space(d22, between_groups=False).any()
    assert in_design_space(d20, between_groups=False).all()
    sparse = random_designs(rng, 17, 3, valid_only=False)
    assert not in_design_space(sparse).any()
    # one seed, independent streams per purpose and shard
    a, b = stream(0, "unit_cells", 1).random(4), stream(0, "balanced").random(4)
    assert not np.allclose(a, b)
    np.testing.assert_array_equal(a, stream(0, "unit_cells", 1).random(4))


def test_envelope_reads_every_readout():
    from trussdesign.networks.envelope import envelope, envelope_growth, extrapolated_range

    rec = {
        "E11_rel": np.array([0.01, 0.02, 0.03]),
        "E22_rel": np.array([0.02, 0.05, 0.01]),
        "nu12_paper": np.array([-0.2, 0.1, -0.5]),
        "nu21_paper": np.array([-0.1, 0.3, 0.2]),
        "nu12_paper_free": np.array([-0.4, 0.2, -1.0]),
        "nu21_paper_free": np.array([-0.2, 0.6, 0.5]),
        "nu12_two_edge": np.array([-0.4, 0.2, -1.0]),
        "nu21_two_edge": np.array([-0.2, 0.6, 0.4]),
    }
    p, t = envelope(rec, "paper"), envelope(rec, "two-edge")
    assert p["E"] == t["E"] == [0.01, 0.05]
    assert p["nu"] == [-0.5, 0.3] and t["nu"] == [-1.0, 0.6]
    assert p["double_auxetic"] == pytest.approx(1 / 3) and p["strongly_double_auxetic"] == 0
    assert envelope(rec, "paper-free")["nu"] == [-1.0, 0.6]
    with pytest.raises(ValueError, match="readout"):
        envelope(rec, "paper-corners")
    g = envelope_growth(rec, "paper", [1, 3, 10], np.random.default_rng(0), repeats=4)
    assert g["sizes"].tolist() == [1, 3] and g["nu_min"][-1].tolist() == [-0.5] * 3
    lo, hi = extrapolated_range(g, 30)  # a line through the two sizes' medians
    assert np.isfinite([lo, hi]).all() and lo <= -0.5 and hi >= 0.3
    with pytest.raises(ValueError, match="at least two sizes"):
        extrapolated_range({**g, "sizes": g["sizes"][1:]}, 30)


def _readouts_by_hand(design, D1, D2):
    """Every read-out from first principles: the nodes at the top / bottom / right / left edges
    by their coordinates (the corners counted for the paper's reading, left out for the
    others), transverse displacements summed by hand."""
    net = tile(design, D1, D2) if (D1, D2) != (1, 1) else from_design(design)
    r = specimen_test(net)
    x, y = net.nodes[:, 0], net.nodes[:, 1]
    used = np.zeros(len(x), bool)
    used[net.edges.ravel()] = True
    W, H = x.max() - x.min(), y.max() - y.min()
    out = {}
    for lc, name, transverse, far_of, near_of, size in (
        (0, "nu12", 1, y == y.max(), y == y.min(), H),
        (1, "nu21", 0, x == x.max(), x == x.min(), W),
    ):
        grip = (x == x.min()) | (x == x.max()) if lc == 0 else (y == y.min()) | (y == y.max())
        u = r.displacement[lc][:, transverse]
        far, near = used & far_of & ~grip, used & near_of & ~grip
        edge = used & far_of  # n_T: every node of the top (right) edge, corners included
        edge_near = used & near_of
        out[f"{name}_paper"] = -u[edge].sum() / (size * edge.sum()) / 0.05
        out[f"{name}_paper_free"] = -u[far].sum() / (size * far.sum()) / 0.05
        out[f"{name}_two_edge"] = -(u[far].mean() - u[near].mean()) / size / 0.05
        every = u[edge].sum() / edge.sum() - u[edge_near].sum() / edge_near.sum()
        out[f"{name}_two_edge_all"] = -every / size / 0.05
    return out


def test_specimen_cli_reports_every_readout_like_a_hand_computation(tmp_path, designs):
    src = tmp_path / "in.json"
    cases = [(designs[k], (1, 1)) for k in (1, 9, 17)] + [
        (designs[4], (2, 2)),
        (designs[12], (4, 2)),
    ]
    items = [{"design": d.tolist(), "tiling": list(t)} for d, t in cases]
    items.append({"design": designs[2].tolist(), "readout": "two-edge"})
    src.write_text(json.dumps(items))
    assert main(["specimen", str(src), "-o", str(tmp_path / "o.json")]) == 0
    out = json.loads((tmp_path / "o.json").read_text())
    for rec, (d, t) in zip(out, cases, strict=False):
        ref = _readouts_by_hand(d, *t)
        for k, v in ref.items():
            assert rec[k] == pytest.approx(v, rel=1e-6, abs=1e-9), (t, k)
        assert rec["nu12"] == rec["nu12_paper"] and rec["readout"] == "paper"
    assert out[-1]["readout"] == "two-edge" and out[-1]["nu21"] == out[-1]["nu21_two_edge"]
    src.write_text(json.dumps({"design": designs[0].tolist(), "readout": "three-edge"}))
    assert main(["specimen", str(src)]) == 2


def test_loose_places_shared_struts_and_crossing_joints(designs):
    """The two readings of the paper's loose places: mirrored neighbours' coinciding boundary
    struts kept once (default) or twice, and crossing diagonals joined at the square's centre.
    Both only add stiffness (more material, or a constraint), so E never drops; the length of
    material is conserved by the joint."""
    from trussdesign.networks import join_crossings

    d = designs[3]
    merged, doubled = tile(d, 2, 2), tile(d, 2, 2, shared="double")
    assert len(doubled.edges) == 4 * int(d.sum()) > len(merged.edges)
    assert len(np.unique(doubled.edges, axis=0)) == len(merged.edges)
    one = tile(d, 1, 1, shared="double")
    np.testing.assert_array_equal(np.sort(one.edges, 0), np.sort(tile(d, 1, 1).edges, 0))
    a, b = specimen_test(merged), specimen_test(doubled)
    assert b.E11_rel >= a.E11_rel * (1 - 1e-12) and b.E22_rel >= a.E22_rel * (1 - 1e-12)
    with pytest.raises(ValueError, match="shared"):
        tile(d, 2, 2, shared="sum")

    x = np.zeros(42, np.uint8)
    x[24:26] = 1  # the two diagonals of the bottom-left square
    net = from_design(x)
    j = join_crossings(net)
    assert len(j.nodes) == 17 and len(j.edges) == 4
    np.testing.assert_allclose(j.nodes[16], [3.75, 3.75])
    for k in range(len(designs)):
        net = from_design(designs[k])
        j = join_crossings(net)
        e = np.sort(net.edges, 1)
        sq = {}
        for a_, b_ in e.tolist():
            (ja, ia), (jb, ib) = divmod(a_, 4), divmod(b_, 4)
            if abs(ia - ib) == 1 and jb - ja == 1:
                sq.setdefault((ja, min(ia, ib)), 0)
                sq[(ja, min(ia, ib))] += 1
        c = sum(v == 2 for v in sq.values())
        assert len(j.nodes) == 16 + c and len(j.edges) == len(e) + 2 * c

        def length(n):
            return np.linalg.norm(n.nodes[n.edges[:, 1]] - n.nodes[n.edges[:, 0]], axis=1).sum()

        assert length(j) == pytest.approx(length(net), rel=1e-12)
        if c:
            r0, r1 = specimen_test(net), specimen_test(j)
            assert r1.E11_rel >= r0.E11_rel * (1 - 1e-9) and r1.E22_rel >= r0.E22_rel * (1 - 1e-9)
    with pytest.raises(ValueError, match="grid"):
        join_crossings(type(net)(net.nodes, net.edges))


def test_mirror_symmetric_solve_equals_the_full_solve(designs):
    """The specimen solver reduces a mirror-symmetric specimen (every even tiling) to the
    symmetric fields of a half or a quarter; it gives the full solve's properties, fields and
    peak stresses to 1e-10, for shared struts kept once or twice and joined crossings, and
    it leaves asymmetric specimens (odd tilings of asymmetric cells) to the full solve."""
    from trussdesign.networks import RESULT_FIELDS, join_crossings
    from trussdesign.networks.specimen import _mirror_reduction

    cases = [(designs[k], s) for k, s in ((0, (2, 2)), (5, (4, 2)), (7, (2, 6)), (11, (3, 3)),
                                          (13, (3, 2)), (2, (1, 1)))]  # fmt: skip
    planes = []
    for d, (D1, D2) in cases:
        for net in (
            tile(d, D1, D2, flip="mirror"),
            tile(d, D1, D2, shared="double", flip="mirror"),
            join_crossings(tile(d, D1, D2, flip="mirror")),
        ):
            lo, hi = net.nodes.min(0), net.nodes.max(0)
            sym = _mirror_reduction(net.nodes, net.edges, lo, hi - lo)
            planes.append(0 if sym is None else round(3 * len(net.nodes) / sym.T.shape[1]))
            a, b = specimen_test(net), specimen_test(net, symmetry=False)
            for k in RESULT_FIELDS:
                assert getattr(a, k) == pytest.approx(getattr(b, k), rel=1e-10, abs=1e-13), k
            for lc in (0, 1):
                scale = np.abs(b.displacement[lc]).max()
                np.testing.assert_allclose(a.displacement[lc], b.displacement[lc], rtol=1e-9,
                                           atol=1e-12 * scale)  # fmt: skip
                np.testing.assert_allclose(a.von_mises[lc], b.von_mises[lc], rtol=1e-9, atol=1e-12)
    # even x even: a quarter (about 4x fewer unknowns); 4 x 2 and 2 x 6 too; odd sizes of
    # asymmetric cells: at most one plane
    assert all(p >= 3 for p in planes[:9])


def test_tiling_conventions_place_flipped_copies_of_the_cell():
    """``tile(flip=...)``: each convention puts the cell, its mirror images or its 180-degree
    turn where it says; at 1 x 1 all are the cell; the generic path equals the candidate path
    for the mirror convention; a cell symmetric under both mirrors tiles the same under all."""
    from trussdesign.networks import FLIPS, design_from_edges, mirror_design, tile
    from trussdesign.networks.network import _place

    rng = np.random.default_rng(4)
    d = rng.random(42) < 0.5
    for flip in FLIPS:
        np.testing.assert_array_equal(tile(d, 1, 1, flip=flip).edges, tile(d, 1, 1).edges)
    for D1, D2 in ((2, 2), (3, 2), (4, 6)):
        generic = np.unique(_place(EDGES[d], D1, D2, "mirror"), axis=0)
        np.testing.assert_array_equal(generic, tile(d, D1, D2, flip="mirror").edges)

    def cell(flip, a, b, D1=2, D2=2):  # the design of cell (a, b), from its placed struts
        placed = _place(EDGES[d], D1, D2, flip).reshape(D1 * D2, -1, 2)[a * D2 + b]
        j, i = np.divmod(placed, 3 * D1 + 1)
        return design_from_edges(np.sort((j - 3 * b) * 4 + (i - 3 * a), axis=1))

    mx, my = mirror_design(d, "x"), mirror_design(d, "y")
    expect = {"mirror": {(1, 0): mx, (0, 1): my, (1, 1): mirror_design(mx, "y")},
              "swapped": {(1, 0): my, (0, 1): mx, (1, 1): mirror_design(mx, "y")},
              "rotate": {(1, 0): mirror_design(mx, "y"), (0, 1): mirror_design(mx, "y"),
                         (1, 1): d},
              "translate": {(1, 0): d, (0, 1): d, (1, 1): d}}  # fmt: skip
    for flip, cells in expect.items():
        for (a, b), want in cells.items():
            np.testing.assert_array_equal(cell(flip, a, b), want.astype(bool), err_msg=flip)
    sym = d | mx | my | mirror_design(mx, "y")
    nets = [tile(sym, 4, 2, flip=f).edges for f in FLIPS]
    for e in nets[1:]:
        np.testing.assert_array_equal(e, nets[0])
    with pytest.raises(ValueError, match="flip must be one of"):
        tile(d, 2, 2, flip="glide")


def test_quadrant_shape_tells_a_hyperbola_bound_cloud_from_a_convex_one():
    from trussdesign.networks.envelope import quadrant_shape

    # points on nu12 nu21 = c in the first quadrant, arms of length R: inward = 2 sqrt(c) / R
    c, R = 0.04, 1.0
    x = np.geomspace(c / R, R, 401)
    q = quadrant_shape(np.r_[x, -x], np.r_[c / x, -c / x])  # the branches in I and III
    assert q["product"] == pytest.approx([c, c])
    for name in ("I", "III"):
        assert q[name]["arm_12"] == pytest.approx(R) and q[name]["arm_21"] == pytest.approx(R)
        assert q[name]["diagonal"] == pytest.approx(np.sqrt(c), rel=1e-2)
        assert q[name]["inward"] == pytest.approx(2 * np.sqrt(c) / R, rel=1e-2)
    assert q["II"] == {"n": 0, "arm_12": None, "arm_21": None, "diagonal": None,
                       "inward": None, "product": None}  # fmt: skip
    # a quarter disc (convex): the diagonal reaches R / sqrt(2), inward = sqrt(2) >= 1
    t = np.linspace(0, np.pi / 2, 201)[1:-1]
    q = quadrant_shape(np.cos(t), -np.sin(t))
    assert q["IV"]["inward"] == pytest.approx(np.sqrt(2), rel=1e-3) and q["product"][1] < 0
    with pytest.raises(ValueError, match="must be finite"):
        quadrant_shape([0.1, np.nan], [0.2, 0.3])
    with pytest.raises(ValueError, match="equal, non-empty"):
        quadrant_shape([0.1], [0.2, 0.3])


def test_the_hyperbolas_are_drawn_inside_the_axes_on_both_branches():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from trussdesign.plot import charts

    fig, ax = plt.subplots()
    ax.set_xlim(-1, 2)
    ax.set_ylim(-0.5, 1)
    assert charts.hyperbolas([-0.05, 0.2], ax=ax) is fig
    lines = ax.get_lines()
    assert len(lines) == 4  # two hyperbolas, two branches each
    for line in lines:
        x, y = line.get_xdata(), line.get_ydata()
        assert len(x) and (y >= -0.5).all() and (y <= 1).all()
        np.testing.assert_allclose(x * y, x[0] * y[0])  # one product along each
    assert ax.get_xlim() == (-1, 2) and len([h for h in lines if h.get_label()[0] != "_"]) == 2
    plt.close(fig)


def test_the_peak_stress_chart_marks_the_pair_on_their_points():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from trussdesign.plot import charts

    peaks = np.array([[1.0, 2.0], [3.0, 1.5], [2.0, 2.5]])
    fig, ax = plt.subplots()
    assert charts.peak_stresses(peaks, [0.01, 0.02, 0.03], (2, 1), ax=ax, colorbar=False) is fig
    np.testing.assert_allclose(ax.collections[0].get_offsets(), peaks)
    marks = {t.get_text(): t.xy for t in ax.texts}
    assert marks == {"1": tuple(peaks[2]), "2": tuple(peaks[1])}
    plt.close(fig)


def test_the_zone_charts_and_paired_bars_draw_what_they_are_given(designs):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from trussdesign.networks import EDGES, node_positions
    from trussdesign.networks.features import dominant_structures
    from trussdesign.plot import charts

    fig, ax = plt.subplots()
    E = np.arange(1.0, 10.0)
    assert charts.zone_histogram(E, ax=ax, label="a") is fig
    edges = [line.get_xdata()[0] for line in ax.get_lines()]
    np.testing.assert_allclose(edges, np.quantile(E, [1 / 3, 2 / 3]))
    plt.close(fig)
    fig, ax = plt.subplots()
    charts.paired_bars(["x", "y"], [1, 2], [3, 4], ("p", "q"), ax=ax)
    assert [round(b.get_height()) for b in ax.patches] == [1, 2, 3, 4]
    with pytest.raises(ValueError, match="one pair per category"):
        charts.paired_bars(["x"], [1, 2], [3, 4], ax=ax)
    plt.close(fig)
    sel = designs[:9]
    props = unit_cell_properties(sel)
    fe = np.column_stack([props[k] for k in ("E11_rel", "E22_rel", "nu12", "nu21")])
    zone = dominant_structures(sel, fe, 2, 2)[0]
    rep = specimen_test(tile(zone["representative"], 2, 2))
    fig, axes = plt.subplots(3, 1)
    assert charts.zone_column(zone, rep, node_positions(), EDGES, axes, title="z") is fig
    assert axes[0].get_title() == "z" and "representative" in axes[1].get_title()
    assert axes[2].get_title().startswith("dominant")
    plt.close(fig)


def test_size_grid_and_the_growth_and_size_charts():
    """size_grid places each tiling at (D2, D1) of its cell only; the charts draw what they
    are given (the bands and medians, the maps and the fitted limit)"""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from trussdesign.networks.datasets import size_grid
    from trussdesign.plot import charts

    tl = {"cell": np.array([3, 3, 3, 5]), "D1": np.array([2, 4, 2, 2]),
          "D2": np.array([2, 2, 4, 2]), "nu12": np.array([0.1, 0.2, 0.3, 9.0])}  # fmt: skip
    sizes, grids = size_grid(tl, 3, ["nu12"])
    assert sizes.tolist() == [2, 4]
    np.testing.assert_array_equal(grids["nu12"], [[0.1, 0.2], [0.3, np.nan]])
    with pytest.raises(ValueError, match="no tiling of cell 7"):
        size_grid(tl, 7, ["nu12"])
    fig = charts.size_dependence(sizes, grids, {"nu12": 0.15}, {"nu12": "nu"})
    top, bottom = fig.axes[0], fig.axes[1]
    assert top.get_title() == "nu" and bottom.get_lines()[2].get_ydata()[0] == 0.15
    np.testing.assert_array_equal(bottom.get_lines()[1].get_ydata(), [0.1, 0.2])  # D2 = 2
    plt.close(fig)
    q = np.array([[-1.0, -0.8, -0.6], [-1.1, -0.9, -0.7]])
    growth = {"paper": {"sizes": np.array([10, 100]), "nu_min": q, "nu_max": -q}}
    fig = charts.envelope_growth(growth, 6_000_000, (-1.5, 1.2))
    ax = fig.axes[0]
    medians = [line for line in ax.get_lines() if line.get_linestyle() == "-"]
    np.testing.assert_array_equal(medians[0].get_ydata(), [-0.8, -0.9])
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["paper read-out", "paper (6e6 cells)"]
    plt.close(fig)
    fig, axes = plt.subplots(3, 1)
    charts.blank_column(axes, "nothing")
    assert not any(a.axison for a in axes) and axes[1].texts[0].get_text() == "nothing"
    plt.close(fig)


def test_peak_stress_readings_pin_the_band_and_the_measure():
    from trussdesign.networks.features import (
        PEAK_READINGS,
        peak_stress_difference,
        peak_stress_readings,
    )

    mse = np.array([0.01, 0.02, 0.03, 0.04, 0.05, 0.06])
    peaks = np.array([[0, 0.5], [9, 9], [3, 4], [1, 1], [5, 12], [100, 100]], float)
    # middle third: designs 2, 3 (norms 5 and sqrt 2); all: norms 0.5 and 100 sqrt 2
    assert peak_stress_difference(mse, peaks) == pytest.approx(100 * 5 / np.sqrt(2))  # ratio
    assert peak_stress_difference(mse, peaks, measure="relative") == pytest.approx(
        100 * (5 / np.sqrt(2) - 1)
    )
    assert list(PEAK_READINGS)[0] == "ratio, middle third"  # the package's reading
    r = peak_stress_readings(mse, peaks)
    assert list(r) == list(PEAK_READINGS)
    assert r["ratio, middle third"] == pytest.approx(100 * 5 / np.sqrt(2))
    assert r["relative, all accepted"] == pytest.approx(100 * (100 * np.sqrt(2) / 0.5 - 1))
    assert r["ratio, all accepted"] - r["relative, all accepted"] == pytest.approx(100)
    with pytest.raises(ValueError, match="measure"):
        peak_stress_difference(mse, peaks, measure="absolute")
    with pytest.raises(ValueError, match="band"):
        peak_stress_difference(mse, peaks, band=0)
    with pytest.raises(ValueError, match="zero"):
        peak_stress_difference(mse[:1], np.zeros((1, 2)))
    with pytest.raises(ValueError, match="finite"):
        peak_stress_difference([0.1, np.nan], np.ones((2, 2)))

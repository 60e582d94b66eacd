"""Deep-DRAM models on a small FE dataset: shapes, training, generation, ranking, metrics."""

import json

import numpy as np
import pytest
import torch

from trussdesign.deepdram.models import CVAE, forward_model, size_agnostic_model
from trussdesign.deepdram.training import (
    best_of,
    generate,
    split,
    train_cvae,
    train_forward,
    train_size_agnostic,
)
from trussdesign.ml.metrics import bit_f1, regression_metrics
from trussdesign.networks import PROPERTY_NAMES


def test_architectures_match_the_paper():
    def widths(m):
        return [layer.out_features for layer in m if isinstance(layer, torch.nn.Linear)]

    assert widths(forward_model()) == [500, 376, 252, 128, 4]
    # the paper's output layer: a ReLU after the last linear layer, so predictions of the
    # MinMax-scaled targets are never negative
    relu = forward_model(output="relu")
    assert widths(relu) == [500, 376, 252, 128, 4] and isinstance(relu[-1], torch.nn.ReLU)
    assert (relu(torch.randn(64, 42)) >= 0).all()
    with pytest.raises(ValueError, match="output must be one of"):
        forward_model(output="tanh")
    assert widths(size_agnostic_model()) == [512, 428, 343, 258, 174, 89, 4]
    c = CVAE()
    assert widths(c.recognition) == [512, 260, 16] and widths(c.reconstruction) == [260, 512, 42]
    out = c(torch.rand(3, 42), torch.rand(3, 4))
    assert out["logits"].shape == (3, 42) and out["mu"].shape == (3, 8)


def test_metrics():
    y = np.random.default_rng(0).normal(size=(100, 4))
    m = regression_metrics(y, y)
    assert m["r2"] == pytest.approx([1] * 4) and m["mse"] == pytest.approx([0] * 4)
    assert bit_f1([[1, 0, 1]], [[1, 0, 1]]) == 1.0 and bit_f1([[1, 0]], [[0, 1]]) == 0.0
    s = split(100, 1)
    assert len(s["test"]) == 10 and set(s["test"]).isdisjoint(s["train"])


def test_train_generate_rank(cells, tmp_path):
    fwd, sc, info = train_forward(cells, tmp_path / "f", epochs=30, width=0.2, lr=1e-3)
    assert len(info["test"]["r2"]) == 4 and info["metrics"]["epochs_run"] == 30
    cv, cinfo = train_cvae(cells, fwd, sc, tmp_path / "c", epochs=5, width=0.2)
    assert 0 <= cinfo["reconstruction_f1"] <= 1
    assert not any(p.requires_grad for p in fwd.parameters())  # frozen forward model
    targets = np.column_stack([cells[k] for k in PROPERTY_NAMES])[:3]
    designs, valid = generate(cv, sc, targets, 20, seed=1)
    assert designs.shape == (3, 20, 42) and valid.shape == (3, 20)
    again, _ = generate(cv, sc, targets, 20, seed=1)
    np.testing.assert_array_equal(designs, again)
    valid[:] = True  # rank all candidates: the chosen one has the smallest predicted MSE
    best, pred, mse = best_of(fwd, sc, targets, designs, valid)
    assert best.shape == (3, 42) and np.isfinite(mse).all()
    none, p_none, m_none = best_of(fwd, sc, targets, designs, np.zeros_like(valid))
    assert np.isnan(m_none).all() and np.isnan(p_none).all()


def test_size_agnostic_training(cells, tmp_path):
    n = 40
    tilings = {"design": np.repeat(cells["design"][:n], 2, axis=0),
               "D1": np.tile([2, 4], n), "D2": np.tile([2, 2], n)}  # fmt: skip
    for k in PROPERTY_NAMES:
        tilings[k] = np.repeat(cells[k][:n], 2) * np.tile([1.0, 1.1], n)
    model, (xs, ys), info = train_size_agnostic(tilings, tmp_path / "s", epochs=5, width=0.2)
    assert len(info["test"]["r2"]) == 4 and xs.n_features_in_ == 44


def test_forward_learning_curve_points_continue_one_training(tmp_path):
    """forward_point: a longer training continues the shorter one and equals it run straight;
    an earlier epoch keeps its own model and evaluation; an epoch asked out of order fails
    with a clear error (its weights are gone)"""
    from trussdesign.networks.network import random_designs
    from trussdesign.pipelines.scaling import forward_point

    rng = np.random.default_rng(0)
    designs = random_designs(rng, 28, 300)
    props = {k: rng.random(300) for k in ("E11_rel", "E22_rel", "nu12", "nu21")}
    cells = {"all": {"design": designs, **props}, "folder": tmp_path / "cells"}
    r2, m2, s2 = forward_point(cells, 200, 2, tmp_path / "a")
    r4, _, _ = forward_point(cells, 200, 4, tmp_path / "a")  # continued
    straight, _, _ = forward_point(cells, 200, 4, tmp_path / "b")
    assert r4["r2"] == straight["r2"] and r4["epochs"] == 4 and r2["epochs"] == 2
    again, m2b, _ = forward_point(cells, 200, 2, tmp_path / "a")  # after the training went on
    assert again == r2
    x = torch.as_tensor(designs[:20], dtype=torch.float32)
    with torch.no_grad():
        assert torch.equal(m2(x), m2b(x))
    with pytest.raises(RuntimeError, match="ascending order"):
        forward_point(cells, 200, 3, tmp_path / "a")


def test_nearest_size_lookup_and_seen_cells():
    """the no-learning bar of the paper's split: the same cell at its nearest training size"""
    from trussdesign.deepdram.training import nearest_size_lookup, seen_cells

    a, b = np.zeros(42, np.uint8), np.ones(42, np.uint8)
    tl = {"design": np.array([a, a, a, b, b, a, b]), "D1": np.array([2, 8, 20, 2, 4, 6, 6]),
          "D2": np.array([2, 8, 20, 2, 4, 6, 2])}  # fmt: skip
    for j, k in enumerate(PROPERTY_NAMES):
        tl[k] = np.arange(7.0) + 10 * j
    train, test = [0, 1, 2, 3], [5, 6, 4]
    got = nearest_size_lookup(tl, train, test)
    # record 5 (a at 6 x 6) is nearest to a's 8 x 8 (record 1); 6 and 4 (b) only have record 3
    np.testing.assert_array_equal(got[:, 0], [1.0, 3.0, 3.0])
    np.testing.assert_array_equal(got[:, 3], [31.0, 33.0, 33.0])
    # a cell without a training tiling has nothing to look up
    assert np.isnan(nearest_size_lookup(tl, [0, 1], [6])).all()
    np.testing.assert_array_equal(seen_cells(tl["design"], [0, 1], [5, 6, 4]), [True, False, False])


def test_error_by_width_and_within_cell_fraction_closed_forms():
    """where a size-agnostic model errs over the tilings' widths, and how much of a tiling
    set's variance is one cell's sizes: hand-computed values"""
    from trussdesign.deepdram.analysis import error_by_width, within_cell_fraction

    y = np.zeros((4, 2))
    yhat = np.array([[3.0, 1.0], [0.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
    D1, D2 = np.array([2, 20, 4, 12]), np.array([8, 2, 4, 10])  # widths 2, 2, 4, 10
    rows = {r["width"]: r for r in error_by_width(y, yhat, D1, D2)}
    np.testing.assert_allclose(rows["2"]["sse_share"], [9 / 10, 1.0])
    from trussdesign.deepdram.analysis import describe_by_width

    four = error_by_width(np.zeros((4, 4)), np.column_stack([yhat, yhat]), D1, D2)
    lines = describe_by_width(four)  # the classes with tilings only: 2, 4 and 10+
    assert len(lines) == 3 and lines[0].startswith("  width    2: 50% of the test tilings, 90%")
    np.testing.assert_allclose(rows["2"]["rms"], [np.sqrt(4.5), 1.0])
    np.testing.assert_allclose(rows["4"]["sse_share"], [1 / 10, 0.0])
    assert rows["10+"]["n"] == 1 and rows["10+"]["sse_share"] == [0.0, 0.0]
    assert rows["6-8"]["n"] == 0 and rows["6-8"]["rms"] is None
    assert sum(r["fraction"] for r in rows.values()) == 1.0
    with pytest.raises(ValueError, match="shape"):
        error_by_width(y, yhat[:3], D1, D2)
    with pytest.raises(ValueError, match="one size per row"):
        error_by_width(y, yhat, D1[:3], D2[:3])

    a, b = np.zeros(42, np.uint8), np.ones(42, np.uint8)
    tl = {"design": np.array([a, a, b, b])}
    # cell means 1 and 3 about the mean 2: between-cell SS 4, within-cell SS (1 + 1) + 0
    values = ([0, 2, 3, 3], [1, 1, 3, 3], [0, 2, 2, 0], [5, 5, 5, 6])
    for k, v in zip(PROPERTY_NAMES, values, strict=True):
        tl[k] = np.array(v, float)
    got = within_cell_fraction(tl)
    np.testing.assert_allclose(got[:3], [2 / 6, 0.0, 1.0])
    np.testing.assert_allclose(got[3], 0.5 / 0.75)
    tl["nu21"] = np.ones(4)
    with pytest.raises(ValueError, match="does not vary"):
        within_cell_fraction(tl)


def test_each_training_has_one_options_object_that_is_its_key(cells, tmp_path):
    """The three Deep-DRAM trainings take one frozen options object each (or its fields as
    keywords); bad options are named, and the key changes with every option."""
    import dataclasses

    from trussdesign.deepdram.training import CVAEOptions, ForwardOptions, SizeAgnosticOptions

    o = ForwardOptions(epochs=3, lr=1e-3)
    assert o.key() == dataclasses.asdict(o) and o.replace(lr=2e-3).key() != o.key()
    assert o.replace(output="relu").key()["output"] == "relu"
    for bad, match in (({"epochs": 0}, "epochs"), ({"lr": -1.0}, "lr"),
                       ({"output": "tanh"}, "output layer"), ({"readout": "nope"}, "read-out"),
                       ({"train_size": 0}, "train_size")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            ForwardOptions(**bad)
    with pytest.raises(ValueError, match="latent"):
        CVAEOptions(latent=0)
    with pytest.raises(ValueError, match="read-out"):
        SizeAgnosticOptions(readout="nope")
    with pytest.raises(TypeError, match="ForwardOptions"):
        train_forward(cells, tmp_path / "x", CVAEOptions())
    _, _, a = train_forward(cells, tmp_path / "a", o.replace(width=0.2))
    _, _, b = train_forward(cells, tmp_path / "b", epochs=3, lr=1e-3, width=0.2)
    assert a["test"]["r2"] == b["test"]["r2"]  # the object and its fields as keywords agree
    saved = json.loads((tmp_path / "a" / "model.json").read_text())
    assert saved["options"] == o.replace(width=0.2).key()


def test_notebook_records_of_the_forward_trainings_and_the_size_agnostic_model():
    """pipelines.deepdram's records for notebooks 08 and 09 on hand-made models: an exact
    forward model scores R^2 = 1 on the cells neither training saw and a constant one 0; the
    training mean's R^2 on test values one unit off its mean with unit variance is -1."""
    from sklearn.preprocessing import MinMaxScaler

    from trussdesign.deepdram.design import DeepDRAMModels
    from trussdesign.pipelines.deepdram import forward_trainings_record, size_agnostic_record

    rng = np.random.default_rng(3)
    X = rng.integers(0, 2, (60, 42)).astype(np.float32)
    W = rng.normal(size=(4, 42)).astype(np.float32)
    scaler = MinMaxScaler().fit(rng.normal(size=(10, 4)))
    Y = scaler.inverse_transform(X @ W.T)  # the exact model's properties
    cells = {"design": X.astype(np.uint8), **{k: Y[:, i] for i, k in enumerate(PROPERTY_NAMES)}}
    exact = torch.nn.Linear(42, 4, bias=False)
    exact.weight.data = torch.as_tensor(W)
    constant = torch.nn.Linear(42, 4)
    constant.weight.data.zero_()
    test = np.arange(40, 60)
    balanced_index = np.arange(30, 50)  # its training cells 40-44 are also in `test`
    common = np.arange(45, 60)
    constant.bias.data = torch.as_tensor(scaler.transform(Y[common].mean(0, keepdims=True))[0],
                                         dtype=torch.float32)  # fmt: skip
    scores = {"r2": [0.5] * 4, "r2_overall": 0.5, "r2_uniform": 0.5}
    finfo = {"split": {"train": np.arange(40), "test": test}, "metrics": {"epochs_run": 7},
             "test": scores}  # fmt: skip
    binfo = {"split": {"train": np.arange(10, 15), "test": np.arange(5)},
             "metrics": {"epochs_run": 3}, "test": scores, "balanced_index": balanced_index,
             "scaler": scaler}  # fmt: skip
    M = DeepDRAMModels(exact, scaler, None, finfo, cells={"all": cells}, forward_balanced=constant,
                       forward_balanced_info=binfo)  # fmt: skip
    r = forward_trainings_record(M)
    assert r["common_cells"] == len(common)
    assert (r["all_cells"]["n_train"], r["all_cells"]["epochs"]) == (40, 7)
    assert (r["balanced"]["n_train"], r["balanced"]["epochs"]) == (5, 3)
    np.testing.assert_allclose(r["all_cells"]["r2_common"], 1.0, atol=1e-5)
    np.testing.assert_allclose(r["balanced"]["r2_common"], 0.0, atol=1e-5)
    assert r["balanced"]["r2"] == scores["r2"]

    M.size_info = {"split": {"train": np.array([0, 1]), "test": np.array([2, 3, 4, 5])},
                   "test": scores, "metrics": {"wall_seconds": 1.5}}  # fmt: skip
    M.tilings = {"D1": np.full(6, 2), **{k: np.r_[0.0, 0.0, 0.0, 0.0, 2.0, 2.0] for k in
                                         PROPERTY_NAMES}}  # fmt: skip
    s = size_agnostic_record(M)
    # test values (0, 0, 2, 2): mean 1, variance 1, one unit above the training mean 0
    np.testing.assert_allclose(s["size_agnostic_r2_baseline"], [-1.0] * 4)
    assert s["n_tilings"] == 6 and s["size_agnostic_train_seconds"] == 1.5
    assert s["size_agnostic_r2"] == scores["r2"]


def test_metric_readings_read_stated_numbers_as_rounded_and_name_the_admitted_readings():
    """stated_interval and stated_ratio by hand; metric_readings admits the reading that made
    a pair, on targets of very different spread, and rejects the same-unit readings whose ratio
    is a constant far from it."""
    from sklearn.metrics import mean_squared_error, r2_score
    from sklearn.preprocessing import MinMaxScaler

    from trussdesign.deepdram.analysis import metric_readings, stated_interval, stated_ratio

    np.testing.assert_allclose(stated_interval(0.997, 3), (0.9965, 0.9975))
    np.testing.assert_allclose(stated_interval(6.0e-5, digits=2), (5.95e-5, 6.05e-5))
    np.testing.assert_allclose(stated_ratio(0.997, 6.0e-5), (5.95e-5 / 0.0035, 6.05e-5 / 0.0025))
    with pytest.raises(ValueError, match="decimals or digits"):
        stated_interval(0.5)
    rng = np.random.default_rng(2)
    y = rng.normal(size=(2000, 4)) * [0.06, 0.06, 0.2, 0.2] + [0.05, 0.05, 0.0, 0.0]
    yhat = y + rng.normal(size=y.shape) * [0.002, 0.002, 0.05, 0.05]
    sc = MinMaxScaler().fit(y)
    r2 = round(float(r2_score(sc.transform(y), sc.transform(yhat))), 3)
    mse = float(f"{mean_squared_error(sc.transform(y), sc.transform(yhat)):.1e}")
    import trussdesign.ledger as ledger

    saved = dict(ledger.PAPER)
    try:
        ledger.PAPER["test.r2"] = ledger.Value(r2, "", "a test")
        ledger.PAPER["test.mse"] = ledger.Value(mse, "", "a test")
        out = metric_readings(y, (sc.data_min_, sc.data_range_), [("pair", "test.r2", "test.mse",
                                                                  None)])  # fmt: skip
    finally:
        ledger.PAPER.clear()
        ledger.PAPER.update(saved)
    assert out["n"] == 2000 and len(out["rows"]) == 10
    assert "uniform; scaled" in out["consistent"]
    assert "variance-weighted, scaled; scaled" not in out["consistent"]
    np.testing.assert_allclose(out["variance_scaled"], np.var(sc.transform(y), axis=0))


def test_cvae_options_name_an_unknown_reduction():
    from trussdesign.deepdram.training import CVAE_REDUCTIONS, CVAEOptions

    assert CVAEOptions().reduction == CVAE_REDUCTIONS[0] == "sum"
    assert CVAEOptions(reduction="mean").key()["reduction"] == "mean"
    with pytest.raises(ValueError, match="unknown reduction 'median'"):
        CVAEOptions(reduction="median")

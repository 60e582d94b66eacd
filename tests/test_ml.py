"""Shared ML pieces: the seeded split, scalers with a torch inverse, metrics (closed forms)."""

import numpy as np
import pytest
import torch
from sklearn.preprocessing import MinMaxScaler

from trussdesign.ml.data import fit_standard_scaler, scaler_inverse, seeded_split
from trussdesign.ml.metrics import bit_f1, r2_columns, regression_metrics
from trussdesign.ml.nn import kl_divergence, mlp, scaled_widths


def test_seeded_split_is_a_cut_permutation():
    s = seeded_split(50, 5, 7, [3, 7])
    perm = np.random.default_rng([3, 7]).permutation(50)
    np.testing.assert_array_equal(s["test"], np.sort(perm[:5]))
    np.testing.assert_array_equal(s["val"], np.sort(perm[5:12]))
    assert len(s["train"]) == 38
    assert set(s["test"]) | set(s["val"]) | set(s["train"]) == set(range(50))
    np.testing.assert_array_equal(seeded_split(50, 5, 7, [3, 7])["val"], s["val"])
    with pytest.raises(ValueError, match="cannot split"):
        seeded_split(5, 3, 3, 0)


def test_metrics_pin_closed_forms():
    y = np.array([[0.0, 1.0], [1.0, 3.0], [2.0, 5.0]])
    yhat = y + np.array([[0.5, 0.0], [-0.5, 0.0], [0.0, 2.0]])
    # SS_tot = (2, 8); SS_res = (0.5, 4)
    np.testing.assert_allclose(r2_columns(y, yhat), [1 - 0.5 / 2, 1 - 4 / 8])
    m = regression_metrics(y, yhat)
    assert m["r2_overall"] == pytest.approx(1 - 4.5 / 10)  # variance-weighted
    assert m["mae"] == pytest.approx([1 / 3, 2 / 3]) and m["mse"] == pytest.approx([1 / 6, 4 / 3])
    assert m["r2_uniform"] == pytest.approx((0.75 + 0.5) / 2)
    # flattened: one global mean 2, SS_tot = 4 + 1 + 0 + 1 + 1 + 9 = 16, SS_res = 4.5
    assert m["r2_flattened"] == pytest.approx(1 - 4.5 / 16)
    # scaled columns (mean 0, std 2 and 4): SS_res = 0.5/4 + 4/16, SS_tot about mean 1/6
    scaled = regression_metrics(y, yhat, scale=(np.array([0.0, 0.0]), np.array([2.0, 4.0])))
    z = (y / [2.0, 4.0]).ravel()
    ss_tot = ((z - z.mean()) ** 2).sum()
    assert scaled["r2_flattened"] == pytest.approx(1 - (0.5 / 4 + 4 / 16) / ss_tot)
    # F1 = 2 TP / (2 TP + FP + FN): TP 2, FP 1, FN 1
    assert bit_f1([[1, 1, 0, 1]], [[1, 1, 1, 0]]) == pytest.approx(4 / 6)


def test_scalers_invert_in_numpy_and_torch():
    X = np.random.default_rng(0).normal(size=(40, 3)) * [1, 10, 0.1]
    for sc in (fit_standard_scaler(X), MinMaxScaler().fit(X)):
        Z = sc.transform(X)
        np.testing.assert_allclose(scaler_inverse(sc, Z), X)
        Zt = torch.tensor(Z, dtype=torch.float64, requires_grad=True)
        back = scaler_inverse(sc, Zt)
        np.testing.assert_allclose(back.detach().numpy(), X, rtol=1e-12)
        back.sum().backward()
        assert Zt.grad is not None


def test_network_pieces():
    assert scaled_widths((500, 10), 0.5) == (250, 8)
    m = mlp(3, (4, 5), 2)
    assert [layer.out_features for layer in m if isinstance(layer, torch.nn.Linear)] == [4, 5, 2]
    mu, logvar = torch.zeros(2, 3), torch.zeros(2, 3)
    assert kl_divergence(mu, logvar).tolist() == [0.0, 0.0]  # N(0, I) against itself
    assert float(kl_divergence(torch.ones(1, 2), torch.zeros(1, 2))[0]) == pytest.approx(1.0)


def _noisy_fit(run_dir, epochs, patience=None, rising_val=False):
    """A tiny regression whose loss draws from the global torch RNG (as the VAE's and CVAE's
    reparameterization does)."""
    import torch

    from trussdesign.ml import TrainConfig, fit

    g = torch.Generator().manual_seed(0)
    x = torch.randn(64, 3, generator=g)
    y = x @ torch.tensor([[1.0], [-2.0], [0.5]])
    torch.manual_seed(1)
    model = torch.nn.Linear(3, 1)

    def loss_fn(m, b, epoch):
        loss = ((m(b["x"] + 0.1 * torch.randn_like(b["x"])) - b["y"]) ** 2).mean()
        if rising_val and not m.training:
            loss = loss * 0 + epoch  # validation loss that only gets worse
        return loss, {"mse": float(loss.detach())}

    cfg = TrainConfig(epochs=epochs, batch_size=16, lr=1e-2, seed=3, progress=False,
                      patience=patience)  # fmt: skip
    res = fit(model, loss_fn, {"x": x, "y": y}, {"x": x[:8], "y": y[:8]}, cfg, run_dir)
    return model, res


def test_a_resumed_training_equals_the_uninterrupted_one(tmp_path):
    import torch

    _noisy_fit(tmp_path / "a", 6)
    _noisy_fit(tmp_path / "b", 3)
    torch.rand(1000)  # another process: the global RNG is elsewhere when the run resumes
    _noisy_fit(tmp_path / "b", 6)
    a = torch.load(tmp_path / "a" / "last.pt", weights_only=True)
    b = torch.load(tmp_path / "b" / "last.pt", weights_only=True)
    assert a["epoch"] == b["epoch"] == 6
    for k in a["model"]:
        assert torch.equal(a["model"][k], b["model"][k]), k
    # the checkpoint holds the global RNG (without restoring it this test fails: checked by
    # disabling the restore)
    state = torch.load(tmp_path / "b" / "last.pt", weights_only=True)
    assert "global_rng" in state and state["global_rng"]["cpu"].dtype == torch.uint8


def test_fit_is_idempotent_after_early_stopping(tmp_path):
    _, res = _noisy_fit(tmp_path / "r", 10, patience=2, rising_val=True)
    assert res["metrics"]["epochs_run"] == 3 and res["metrics"]["best_epoch"] == 1
    _, again = _noisy_fit(tmp_path / "r", 10, patience=2, rising_val=True)
    assert again["metrics"]["epochs_run"] == 3  # stopped runs are not trained further


def test_learning_curve_helpers():
    """nested subsets are nested and sorted; the step budget and the power law pin closed
    forms; bad inputs name the problem"""
    from trussdesign.ml.scaling import epochs_for_steps, fit_power_law, nested_subset

    pool = np.arange(100, 300)
    small, large = nested_subset(pool, 20, [0, 13]), nested_subset(pool, 120, [0, 13])
    assert set(small) <= set(large) and (np.diff(large) > 0).all() and len(large) == 120
    assert not np.array_equal(nested_subset(pool, 20, [1, 13]), small)  # the seed matters
    with pytest.raises(ValueError, match="cannot take 201"):
        nested_subset(pool, 201, 0)
    assert epochs_for_steps(4000, 1000, 128) == 500  # 8 batches per epoch
    assert epochs_for_steps(4000, 95_683, 128) == 6  # 748 per epoch: 4,488 steps
    assert epochs_for_steps(1, 10, 512) == 1
    with pytest.raises(ValueError, match="positive"):
        epochs_for_steps(0, 10, 4)
    x = np.array([1e3, 4e3, 1.6e4, 6.4e4])
    fit = fit_power_law(x, 2.0 * x**-0.5)
    assert fit.a == pytest.approx(2.0) and fit.b == pytest.approx(0.5) and fit.r2_log == 1.0
    assert fit.metric(1e6) == pytest.approx(1 - 2.0 * 1e-3)
    assert fit.extrapolation(6.4e5) == pytest.approx(1.0) and fit.extrapolation(2e4) == 0.0
    assert fit.x_for(1 - 2.0 * 1e-3) == pytest.approx(1e6)  # 2 x^-1/2 = 2e-3 at x = 1e6
    assert fit.x_for(1.0) is None and fit_power_law(x, 1e-3 * x**0.1).x_for(0.9) is None
    noisy = fit_power_law(x, 2.0 * x**-0.5 * np.array([1.1, 0.9, 1.05, 0.97]))
    assert 0.4 < noisy.b < 0.6 and 0.9 < noisy.r2_log < 1.0
    with pytest.raises(ValueError, match="positive and finite"):
        fit_power_law(x, [0.1, 0.0, 0.01, 0.001])  # a metric of exactly 1
    with pytest.raises(ValueError, match="two distinct"):
        fit_power_law([5, 5], [0.1, 0.2])


def test_learning_curve_summaries_and_verdicts():
    """fit_curves on exact power laws predicts the closed form at the paper's x, skips
    undefined points and predicts no gain for a rising error; curve_summary and
    closes_with_scale read those predictions against the paper's value"""
    from trussdesign.ml.scaling import (
        closes_with_scale,
        curve_summary,
        describe_curve,
        fit_curves,
    )

    x = [1e3, 1e4, 1e5]
    rows = [{"n": n, "good": 1 - 0.1 * (n / 1e3) ** -0.5, "bad": 1 - 1e-3 * n / 1e3,
             "some": None if n == 1e4 else 1 - (n / 1e3) ** -1.0} for n in x]  # fmt: skip
    fits = fit_curves(rows, "n", ["good", "bad", "some"], 1e7)
    assert fits["good"]["at_paper"] == pytest.approx(1 - 0.1 * 1e4**-0.5)
    assert fits["good"]["decades"] == pytest.approx(2.0)
    assert fits["bad"]["at_paper"] is None and fits["bad"]["fit"].b == pytest.approx(-1.0)
    assert fits["some"]["fit"].b == pytest.approx(1.0)  # on the two defined points
    s = curve_summary({"size": fits["good"], "steps": fits["bad"]}, [r["good"] for r in rows],
                      paper=0.998)  # fmt: skip
    assert s["exponent_size"] == pytest.approx(0.5) and s["at_paper_steps"] is None
    assert s["measured_best"] == pytest.approx(rows[-1]["good"])
    short = {**s, "paper": 0.9999}
    table = {"vae": {"rows": rows, "n": 5, "a": s, "b": short, "none": {**s, "paper": None}}}
    assert closes_with_scale(table) == {"vae.a": True, "vae.b": False}
    line = describe_curve("R^2", s)
    assert "at the paper's steps no gain" in line and "paper 0.998" in line
    with pytest.raises(ValueError, match="no defined measurement"):
        curve_summary({"size": fits["good"]}, [None, None])


def test_training_thread_policy_is_opt_in_and_restores_torch(tmp_path, monkeypatch):
    """Unset, a training keeps torch's threads (reproducible whatever runs beside it); an
    integer fixes them; ``auto`` follows the free cores; the setting is restored after."""
    import torch

    from trussdesign.threads import CoreMonitor, training_threads

    monkeypatch.delenv("TRUSSDESIGN_TRAIN_THREADS", raising=False)
    assert training_threads() is None
    before = torch.get_num_threads()
    _, res = _noisy_fit(tmp_path / "a", 2)
    assert {h["threads"] for h in res["history"]} == {before}
    monkeypatch.setenv("TRUSSDESIGN_TRAIN_THREADS", "1")
    _, res = _noisy_fit(tmp_path / "b", 2)
    assert {h["threads"] for h in res["history"]} == {1} and torch.get_num_threads() == before
    monkeypatch.setenv("TRUSSDESIGN_TRAIN_THREADS", "auto")
    m = CoreMonitor()
    assert 1 <= training_threads(m, wait=0.05) <= m.cores
    free = m.free(wait=0.05)
    assert 0.0 <= free <= m.cores
    monkeypatch.setenv("TRUSSDESIGN_TRAIN_THREADS", "many")
    with pytest.raises(ValueError, match="an integer or 'auto'"):
        training_threads()


def test_adam_implementations_take_the_same_step():
    """The fused update every training runs equals torch's per-parameter loop to rounding;
    an unknown implementation is named."""
    from trussdesign.ml.train import ADAM_IMPLEMENTATIONS, adam

    results = []
    for impl in ADAM_IMPLEMENTATIONS:
        torch.manual_seed(0)
        net = torch.nn.Sequential(torch.nn.Linear(5, 7), torch.nn.ReLU(), torch.nn.Linear(7, 2))
        opt = adam(net.parameters(), 1e-2, impl)
        x = torch.randn(16, 5, generator=torch.Generator().manual_seed(1))
        for _ in range(20):
            opt.zero_grad()
            net(x).square().mean().backward()
            opt.step()
        results.append(torch.cat([p.detach().flatten() for p in net.parameters()]))
    assert adam(net.parameters(), 1e-3).defaults["fused"] is True
    for r in results[1:]:
        torch.testing.assert_close(r, results[0], rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="Adam implementation must be one of"):
        adam(net.parameters(), 1e-3, "adamw")


def test_each_reading_of_an_overall_r2_and_mse_is_linear_in_the_column_errors():
    """reading_coefficients against scikit-learn's own numbers for every reading, on columns of
    very different spread; reading_admits accepts the pair a reading gives and rejects it under
    a reading whose ratio cannot reach it."""
    from sklearn.metrics import mean_squared_error, r2_score

    from trussdesign.ml.metrics import (
        MSE_UNITS,
        R2_READINGS,
        mse_r2_ratio_bounds,
        reading_admits,
        reading_coefficients,
    )

    rng = np.random.default_rng(1)
    y = rng.normal(size=(500, 4)) * [0.05, 0.06, 0.4, 0.3] + [0.03, 0.03, 0.1, -0.1]
    yhat = y + rng.normal(size=y.shape) * [0.004, 0.001, 0.1, 0.02]
    sc = MinMaxScaler().fit(y)
    scale = (sc.data_min_, sc.data_range_)
    s, sh = sc.transform(y), sc.transform(yhat)
    m = ((y - yhat) ** 2).mean(axis=0)
    r2 = {
        "uniform": r2_score(y, yhat),
        "variance-weighted": r2_score(y, yhat, multioutput="variance_weighted"),
        "variance-weighted, scaled": r2_score(s, sh, multioutput="variance_weighted"),
        "flattened": r2_score(y.ravel(), yhat.ravel()),
        "flattened, scaled": r2_score(s.ravel(), sh.ravel()),
    }
    mse = {"raw": mean_squared_error(y, yhat), "scaled": mean_squared_error(s, sh)}
    assert set(r2) == set(R2_READINGS) and set(mse) == set(MSE_UNITS)
    for reading in R2_READINGS:
        for units in MSE_UNITS:
            a, b = reading_coefficients(y, scale, reading, units)
            np.testing.assert_allclose(a @ m, 1 - r2[reading], rtol=1e-10)
            np.testing.assert_allclose(b @ m, mse[units], rtol=1e-10)
            lo, hi = mse_r2_ratio_bounds(y, scale, reading, units)
            assert lo * (1 - 1e-9) <= mse[units] / (1 - r2[reading]) <= hi * (1 + 1e-9)
    pair = ((r2["uniform"] - 1e-9, r2["uniform"] + 1e-9), (mse["scaled"] * (1 - 1e-9),
                                                           mse["scaled"] * (1 + 1e-9)))  # fmt: skip
    assert reading_admits(y, scale, "uniform", "scaled", *pair)
    # the same pair under the variance-weighted raw reading: its ratio is the mean variance
    assert not reading_admits(y, scale, "variance-weighted", "raw", *pair)
    # every column's R^2 above the pair's mean of them: no split of the error gives the pair
    assert not reading_admits(y, scale, "uniform", "scaled", *pair, [r2["uniform"] + 1e-3] * 4)
    # a bound on one column only leaves splits that give it
    assert reading_admits(y, scale, "uniform", "scaled", *pair, (None, None, 0.99, None))
    with pytest.raises(ValueError, match="r2_reading"):
        reading_coefficients(y, scale, "weighted", "raw")
    with pytest.raises(ValueError, match="does not vary"):
        reading_coefficients(np.c_[y[:, :3], np.ones(len(y))], scale, "uniform", "raw")

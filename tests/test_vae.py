"""The truss VAE: overlapping embedding, losses, schedule, scaling, training, loading."""

import json

import numpy as np
import pytest
import torch

from trussdesign.ml.data import (
    fit_standard_scaler,
    scaler_from_dict,
    scaler_inverse,
    scaler_to_dict,
)
from trussdesign.ml.metrics import r2_columns
from trussdesign.ml.nn import kl_divergence
from trussdesign.ml.train import cyclical_beta
from trussdesign.pipelines import cached_vae
from trussdesign.trusses import Truss, elementary
from trussdesign.trusses.dataset import build_dataset, load_dataset
from trussdesign.vae.decode import decode_trusses, repair
from trussdesign.vae.evaluate import evaluate_vae
from trussdesign.vae.latent import neighbourhood
from trussdesign.vae.model import TrussVAE, VAEConfig, feature_mask, node_presence
from trussdesign.vae.training import LAMBDA_X, VAEOptions, dataset_split, load_vae, vae_loss


def test_overlapping_embedding_follows_eq3():
    torch.manual_seed(0)
    m = TrussVAE(VAEConfig(topo=3, shared=4, geom=2, width=0.05))
    a, x = torch.rand(5, 378), torch.rand(5, 27) - 0.5
    mu, logvar = m.encode(a, x)
    assert mu.shape == (5, 9) and logvar.shape == (5, 9)
    mu_a, _ = m.enc_a(a).chunk(2, -1)
    mu_x, _ = m.enc_x(x * feature_mask(a)).chunk(2, -1)
    torch.testing.assert_close(mu[:, :3], mu_a[:, :3])
    torch.testing.assert_close(mu[:, 3:7], 0.5 * (mu_a[:, 3:] + mu_x[:, :4]))
    torch.testing.assert_close(mu[:, 7:], mu_x[:, 4:])
    logits, feats = m.decode(mu)
    assert logits.shape == (5, 378) and feats.shape == (5, 27) and feats.abs().max() <= 0.5
    # the adjacency decoder sees only topology + shared dims, the node decoder shared + geometry
    z2 = mu.clone()
    z2[:, 7:] += 1.0
    torch.testing.assert_close(m.decode(z2)[0], logits)
    z3 = mu.clone()
    z3[:, :3] += 1.0
    torch.testing.assert_close(m.decode(z3)[1], feats)


def test_features_of_absent_nodes_are_ignored():
    """Node presence is read off the adjacency; offsets of nodes without struts change neither
    the latent nor the loss."""
    from trussdesign.trusses.octant import FEATURE_INDEX

    t = elementary("octet")
    assert 0 < t.used.sum() < 27
    a = torch.as_tensor(t.adjacency_vector[None], dtype=torch.float32)
    np.testing.assert_array_equal(node_presence(a)[0].numpy(), t.used)
    np.testing.assert_array_equal(feature_mask(a)[0].numpy(), t.used[FEATURE_INDEX[:, 0]])
    soft = a * 0.3
    np.testing.assert_allclose(node_presence(soft)[0].numpy(), 0.3 * t.used, rtol=1e-6)
    torch.manual_seed(0)
    m = TrussVAE(VAEConfig(width=0.05))
    x = torch.rand(1, 27) - 0.5
    x2 = x.clone()
    x2[0, ~torch.as_tensor(t.used[FEATURE_INDEX[:, 0]])] = 0.4
    torch.testing.assert_close(m.encode(a, x)[0], m.encode(a, x2)[0])
    m.eval()
    s = torch.zeros(1, 9)
    loss = [vae_loss(m, {"a": a, "x": xx, "s": s}, 0)[1]["recon_x"] for xx in (x, x2)]
    assert loss[0] == pytest.approx(loss[1])


def test_paper_architecture_sizes():
    m = TrussVAE(VAEConfig())
    assert m.config.d == 48
    widths = [layer.out_features for layer in m.predictor if isinstance(layer, torch.nn.Linear)]
    assert widths == [400, 800, 1000, 400, 400, 200, 9]
    assert m.enc_a[0].in_features == 378 and m.enc_x[0].in_features == 27


def test_kl_closed_form_and_reparameterization():
    mu = torch.tensor([[0.0, 1.0]])
    logvar = torch.log(torch.tensor([[1.0, 4.0]]))
    expected = 0.5 * ((1 + 0 - 1 - 0) + (4 + 1 - 1 - np.log(4)))
    assert float(kl_divergence(mu, logvar)) == pytest.approx(expected)
    g = torch.Generator().manual_seed(0)
    z = TrussVAE.reparameterize(mu.expand(20000, 2), logvar.expand(20000, 2), g)
    assert z.mean(0).numpy() == pytest.approx([0, 1], abs=0.05)
    assert z.std(0).numpy() == pytest.approx([1, 2], abs=0.05)


def test_cyclical_schedule():
    # a short training evaluated per batch anneals: 6 epochs, 10 batches each
    short = [
        cyclical_beta(e + b / 10, 6, cycles=4, warmup=0.25) for e in range(6) for b in range(10)
    ]
    assert short[:15] == [0.0] * 15 and max(short) == 1.0 and short.count(1.0) > 10
    b = [cyclical_beta(e, 40, cycles=4, ratio=0.5) for e in range(40)]
    assert b[0] == 0 and b[5] == pytest.approx(1.0) and b[9] == 1 and b[10] == 0
    assert all(0 <= v <= 1 for v in b)
    w = [cyclical_beta(e, 40, cycles=3, ratio=0.5, warmup=0.25) for e in range(40)]
    assert w[:10] == [0.0] * 10 and w[10 + 5] == pytest.approx(1.0) and w[20] == 0.0


def test_scaler_round_trip_and_r2():
    S = np.random.default_rng(0).normal(size=(50, 9)) * np.logspace(-4, -1, 9)
    sc = fit_standard_scaler(S)
    np.testing.assert_allclose(scaler_inverse(sc, sc.transform(S)), S)
    np.testing.assert_allclose(sc.transform(S).std(0), 1.0)
    # the torch inverse (used in the gradient search) is the same map, and the scaler
    # survives its JSON form in model.json
    Zt = torch.as_tensor(sc.transform(S), dtype=torch.float64)
    np.testing.assert_allclose(scaler_inverse(sc, Zt).numpy(), S, rtol=1e-12)
    back = scaler_from_dict(json.loads(json.dumps(scaler_to_dict(sc))))
    np.testing.assert_array_equal(back.transform(S), sc.transform(S))
    assert r2_columns(S, S) == pytest.approx(np.ones(9))
    assert r2_columns(S[:, :1], np.full((50, 1), S[:, 0].mean()))[0] == pytest.approx(0.0)


def test_repair_and_neighbourhood():
    from trussdesign.trusses import ELEMENTARY_LATTICES

    # the body node lies on no mirror plane: one strut there is a dangling strut
    t = Truss.from_edges(ELEMENTARY_LATTICES["sc_2x2x2"] + [(0, 13)])
    assert t.problems()
    r = repair(t)
    assert r is not None and not r.problems() and not r.used[13] and r.n_struts == 24
    assert repair(Truss.from_edges([(0, 1)])) is None
    # a strut longer than sqrt(3)/2 between two used nodes is dropped, the rest kept
    t = Truss.from_edges(ELEMENTARY_LATTICES["sc_2x2x2"] + [(0, 3)])
    assert [type(p).__name__ for p in t.problems()] == ["StrutTooLongError"]
    r = repair(t)
    assert r is not None and not r.problems() and r.n_struts == 24 and not r.adjacency[0, 3]
    z = neighbourhood(np.zeros(4), 0.05, 1000, np.random.default_rng(0))
    assert z.shape == (1000, 4) and z.std() == pytest.approx(0.05, rel=0.1)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    folder = tmp_path_factory.mktemp("vae") / "ds"
    build_dataset(folder, 200, seed=1, chains=10, shard_size=100, workers=1, progress=False)
    return {**load_dataset(folder), "folder": folder}


def test_train_resume_safe_load_and_evaluate(tiny):
    split = dataset_split(tiny["folder"], len(tiny["stiffness"]), seed=0)
    again = dataset_split(tiny["folder"], len(tiny["stiffness"]), seed=0)
    assert set(split["test"]).isdisjoint(split["train"]) and (split["test"] == again["test"]).all()
    model, scaler, info = cached_vae(tiny, VAEOptions(latent=(2, 4, 2), epochs=3, width=0.05), "t",
                                    progress=False)  # fmt: skip
    run = info["run"]
    meta = json.loads((run / "model.json").read_text())
    assert meta["metrics"]["epochs_run"] == 3 and len(meta["dataset_manifest_sha256"]) == 64
    torch.load(run / "best.pt", weights_only=True)  # loads without pickle code execution
    loaded, sc2 = load_vae(run)
    a = torch.rand(3, 378)
    x = torch.rand(3, 27) - 0.5
    torch.testing.assert_close(loaded.encode(a, x)[0], model.encode(a, x)[0])
    # a second call loads the finished run instead of training again
    _, _, info2 = cached_vae(tiny, VAEOptions(latent=(2, 4, 2), epochs=3, width=0.05), "t", False)
    assert info2["metrics"] == meta["metrics"]
    # an interrupted run (model.json missing) resumes from last.pt at the saved epoch
    (run / "model.json").unlink()
    _, _, info3 = cached_vae(tiny, VAEOptions(latent=(2, 4, 2), epochs=5, width=0.05), "t", False)
    assert info3["metrics"]["epochs_run"] == 5
    ev = evaluate_vae(model, scaler, tiny, split["test"], n_prior=10)
    assert 0 <= ev["adjacency_accuracy_all_pairs"] <= 1 and len(ev["r2_stiffness"]) == 9
    assert 0 <= ev["validity_raw"] <= ev["validity_repaired"] <= 1
    assert len(decode_trusses(model, torch.zeros(2, 8))) == 2


def test_offset_weight_decides_whether_the_geometry_is_encoded(tiny):
    """Eq. 4's unit-weight squared error (a decoder std of 0.71 against offsets of std 0.15)
    leaves the node offsets mostly unencoded; the default LAMBDA_X encodes them."""

    r2 = {}
    for lam in (1.0, LAMBDA_X):
        options = VAEOptions(latent=(2, 8, 4), epochs=40, width=0.1, lambda_x=lam,
                             batch_size=32, lr=2e-3)  # fmt: skip
        model, scaler, info = cached_vae(tiny, options, "g", progress=False)
        ev = evaluate_vae(model, scaler, tiny, info["split"]["train"], n_prior=1)
        r2[lam] = float(np.mean(ev["r2_offsets"]))
    assert r2[LAMBDA_X] > 0.6 and r2[LAMBDA_X] > r2[1.0] + 0.3


def test_decode_thresholds_adjacency():
    m = TrussVAE(VAEConfig(topo=2, shared=2, geom=2, width=0.05))
    with torch.no_grad():
        for p in m.dec_a.parameters():
            p.zero_()
        m.dec_a[-1].bias.fill_(-5.0)
        m.dec_a[-1].bias[1] = 5.0  # entry (0, 1) of the upper triangle
    (t,) = decode_trusses(m, torch.zeros(1, 6))
    assert t.n_struts == 1 and tuple(t.edges[0]) == (0, 1)
    assert elementary("sc").n_struts == 6


def test_decoded_values_validity_record_and_path_strip():
    """values() leaves invalid points NaN; the validity record counts the plain and the
    post-processed designs; the path strip marks the post-processed one with its threshold"""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from trussdesign.core.homogenize import homogenize
    from trussdesign.plot import render
    from trussdesign.vae.decode import Decoded

    t = elementary("sc")
    C = homogenize(t, relative_density=0.05).C
    Cs = np.stack([C, np.full((6, 6), np.nan), C])
    d = Decoded([t, None, t], np.array([True, False, True]), Cs, np.array([0.1, np.nan, 0.1]),
                np.array([0.5, np.nan, 0.3]))  # fmt: skip
    v = d.values(lambda c: c[:, 0, 0])
    assert v[0] == v[2] == C[0, 0] and np.isnan(v[1])
    assert d.validity_record() == {"valid": 1, "valid_fraction": 1 / 3, "post_processed": 1,
                                   "valid_fraction_post_processed": 2 / 3,
                                   "thresholds": [0.5, None, 0.3]}  # fmt: skip
    path = d.path_record(np.array([1.0, np.nan, 3.0]))
    assert path["roughness"] == 1.0 and path["values"] == [1.0, None, 3.0]  # monotone, NaN skipped
    assert {k: path[k] for k in d.validity_record()} == d.validity_record()
    with pytest.raises(ValueError, match="path of 3 points"):
        d.path_record(v[:2])
    assert d.distinct() == [0]  # the same truss twice, the invalid point left out
    assert Decoded([t, elementary("bcc"), t], d.valid, Cs, d.radius).distinct() == [0, 1]
    fig = render.path_strip(d, "path", v, "$C_{1111}$", resolution=8)
    texts = [x.get_text() for ax in fig.axes for x in ax.texts]
    texts += [ax.get_title() for ax in fig.axes]
    assert "path 2" in texts and any("t = 0.3" in x for x in texts)
    plt.close(fig)


def test_parity_grid_and_neighbourhood_chart():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from trussdesign.plot import charts

    y = np.arange(12.0).reshape(4, 3)
    fig = charts.parity_grid(y, y + 1, {"a": 0, "b": 1, "c": 2}, [0.5, 0.6, 0.7], shape=(2, 2),
                             title="T", title_size=7)  # fmt: skip
    axes = fig.axes
    titles = [f"{c}  $R^2$={r}00" for c, r in zip("abc", (0.5, 0.6, 0.7), strict=True)]
    assert [ax.get_title() for ax in axes[:3]] == titles
    assert not axes[3].axison and fig._suptitle.get_text() == "T"
    np.testing.assert_allclose(axes[1].collections[0].get_offsets(), np.c_[y[:, 1], y[:, 1] + 1])
    plt.close(fig)
    bg, centre = np.random.default_rng(0).normal(size=(50, 2)), np.array([0.1, 0.2])
    fig = charts.neighbourhood_pca(bg, centre, centre[None] + 0.01, [0.4, 0.2], title="b")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "PC 1 (40% of variance)" and ax.get_title() == "b"
    inset = ax.child_axes[0]
    assert inset.get_xlim() == pytest.approx((0.1 - 0.015, 0.1 + 0.015))
    plt.close(fig)


def test_train_cli_parses(monkeypatch):
    import trussdesign.cli as cli

    seen = {}
    monkeypatch.setattr(cli, "_cmd_train", lambda a: seen.update(vars(a)) or 0)
    assert cli.main(["train", "vae", "--scale", "ci", "--latent", "4", "40", "4"]) == 0
    assert seen["latent"] == [4, 40, 4] and seen["scale"] == "ci"


def test_calibrated_feature_likelihood_closed_form():

    torch.manual_seed(0)
    model = TrussVAE(VAEConfig(width=0.05)).eval()
    a = (torch.rand(16, 378) < 0.1).float()
    x = 0.4 * (torch.rand(16, 27) - 0.5)
    batch = {"a": a, "x": x, "s": torch.zeros(16, 9)}
    _, plain = vae_loss(model, batch, 0)
    _, cal = vae_loss(model, batch, 0, sigma_x_min=0.01)
    feats = model(a, x)["features"].detach()
    m = feature_mask(a)  # only features of nodes with struts count
    assert 0 < m.mean() < 1
    err2 = (feats - x) ** 2 * m
    var = (err2.sum(0) / m.sum(0).clamp_min(1)).clamp_min(1e-4)
    expected = ((0.5 * err2 / var + 0.5 * torch.log(var)) * m).sum(-1).mean()
    assert cal["recon_x"] == pytest.approx(float(expected), rel=1e-5)
    assert plain["recon_x"] == pytest.approx(float(err2.sum(-1).mean()), rel=1e-5)
    # a floor above every per-feature error turns it into a scaled squared error plus a constant
    _, floor = vae_loss(model, batch, 0, sigma_x_min=10.0)
    const = float(m.sum(-1).mean()) * 0.5 * np.log(100.0)
    assert floor["recon_x"] == pytest.approx(plain["recon_x"] / 200 + const, rel=1e-5)


def test_permutation_augmented_training(tiny, tmp_path):
    """an augmented training runs with a scaler that treats each orbit of stiffness components
    alike; its loss sees permuted images in training (not the identity's loss) and is the
    plain loss in evaluation"""
    import torch

    from trussdesign.vae.model import TrussVAE, VAEConfig
    from trussdesign.vae.training import VAELoss, tensors, vae_loss

    options = VAEOptions(latent=(2, 4, 2), epochs=2, width=0.05, batch_size=32, augment=True)
    model, scaler, info = cached_vae(tiny, options, "t", progress=False)
    assert info["augment"] is True
    for orbit in ([0, 3, 5], [1, 2, 4], [6, 7, 8]):  # C11/C22/C33, C12/C13/C23, C44/C55/C66
        np.testing.assert_allclose(scaler.mean_[orbit], scaler.mean_[orbit[0]], rtol=1e-10)
        np.testing.assert_allclose(scaler.scale_[orbit], scaler.scale_[orbit[0]], rtol=1e-10)
    batch = tensors(tiny, info["split"]["train"][:64], scaler)
    torch.manual_seed(0)
    m = TrussVAE(VAEConfig(topo=2, shared=4, geom=2, width=0.05))
    aug = VAELoss(n_batches=1, seed=0, augment=True, epochs=2)
    losses = {}
    for mode in ("train", "eval"):
        getattr(m, mode)()
        torch.manual_seed(1)  # the same reparameterization noise for both losses
        plain = vae_loss(m, batch, 0, epochs=2)[0].item()
        torch.manual_seed(1)
        losses[mode] = (plain, aug(m, batch, 0)[0].item())
    assert losses["train"][0] != pytest.approx(losses["train"][1], rel=1e-6)
    assert losses["eval"][0] == losses["eval"][1]


def test_vae_loss_evaluates_the_kl_schedule_per_batch(tiny):
    """the third training batch of epoch 2 (of 4 per epoch) is scored at epoch 2.5"""
    import torch

    from trussdesign.vae.model import TrussVAE, VAEConfig
    from trussdesign.vae.training import VAELoss, tensors, vae_loss

    sc = fit_standard_scaler(tiny["stiffness"])
    batch = tensors(tiny, np.arange(32), sc)
    m = TrussVAE(VAEConfig(topo=2, shared=4, geom=2, width=0.05)).train()
    loss = VAELoss(n_batches=4, epochs=8, kl_warmup=0.0)
    for _ in range(2):
        loss(m, batch, 2)
    torch.manual_seed(3)
    third = loss(m, batch, 2)[1]["beta"]
    assert third == pytest.approx(vae_loss(m, batch, 2.5, epochs=8, kl_warmup=0.0)[1]["beta"])
    assert third != vae_loss(m, batch, 2, epochs=8, kl_warmup=0.0)[1]["beta"]


def test_authors_recipe_model_loss_and_training(tiny):
    """the authors' recipe: their architecture (heads, bias-free predictor on the mean), one
    noise draw per sample with sigma = exp(logvar), their summed loss on raw stiffness with
    the per-component weights, the step-decayed learning rate, an identity scaler"""
    from trussdesign.vae.model import AuthorsTrussVAE, build_vae
    from trussdesign.vae.training import AUTHORS_STIFFNESS_WEIGHTS, authors_loss, tensors

    o = VAEOptions(latent=(2, 4, 2), epochs=4, width=0.05, batch_size=32, recipe="authors")
    m = build_vae(o.config())
    assert isinstance(m, AuthorsTrussVAE) and m.config.dec_x == (640, 640, 512, 256)
    assert all(lin.bias is None for lin in m.predictor if isinstance(lin, torch.nn.Linear))
    assert m.predictor[0].out_features == 8  # first hidden layer as wide as the latent
    # one standard-normal draw per sample, scaled by exp(logvar)
    mu, lv = torch.zeros(5, 8), torch.log(torch.arange(1.0, 9.0)).expand(5, 8)
    z = m.reparameterize(mu, lv, torch.Generator().manual_seed(0))
    torch.testing.assert_close(z / torch.arange(1.0, 9.0), (z[:, :1]).expand(5, 8))
    # the loss by hand
    a = (torch.rand(6, 378, generator=torch.Generator().manual_seed(1)) < 0.1).float()
    x = 0.3 * (torch.rand(6, 27) - 0.5)
    s = torch.rand(6, 9) * 0.05
    m.eval()
    with torch.no_grad():
        loss, parts = authors_loss(m, {"a": a, "x": x, "s": s})
        out = m(a, x)
    p = torch.sigmoid(out["logits"])
    w = torch.tensor(AUTHORS_STIFFNESS_WEIGHTS)
    expect = (((p - a) ** 2).sum() + ((p.sum(1) - a.sum(1)) ** 2).sum()
              + kl_divergence(out["mu"], out["logvar"]).sum()
              + 100 * ((out["features"] - x * feature_mask(a)) ** 2).sum()
              + 1e4 * (w * (out["properties"] - s) ** 2).sum())  # fmt: skip
    assert float(loss) == pytest.approx(float(expect), rel=1e-5)
    assert parts["strut_count"] == pytest.approx(float(((p.sum(1) - a.sum(1)) ** 2).mean()),
                                                 rel=1e-5)  # fmt: skip
    # Supp. eq. 10's lambda_recon weights the reconstruction terms of their loss too
    with torch.no_grad():
        loss5, _ = authors_loss(m, {"a": a, "x": x, "s": s}, lambda_recon=5.0)
    recon = (((p - a) ** 2).sum() + ((p.sum(1) - a.sum(1)) ** 2).sum()
             + 100 * ((out["features"] - x * feature_mask(a)) ** 2).sum())  # fmt: skip
    assert float(loss5) == pytest.approx(float(expect + 4 * recon), rel=1e-5)
    assert o.replace(lambda_recon=5.0).key()["lambda_recon"] == 5.0
    # the other loss weights of ours do not apply
    with pytest.raises(ValueError, match="lambda_x"):
        o.replace(lambda_x=1.0)
    with pytest.raises(ValueError, match="unknown VAE recipe"):
        VAEOptions(recipe="nobody")
    # training: raw stiffness (identity scaler), lr halved every tenth of the epochs
    model, scaler, info = cached_vae(tiny, o, "t", progress=False)
    assert isinstance(model, AuthorsTrussVAE) and info["recipe"] == "authors"
    np.testing.assert_array_equal(scaler.mean_, 0.0)
    np.testing.assert_array_equal(scaler.scale_, 1.0)
    assert [h["lr"] for h in info["history"]] == [5e-4 * 0.5**e for e in range(4)]
    t = tensors(tiny, info["split"]["test"], scaler)
    torch.testing.assert_close(t["s"], torch.as_tensor(tiny["stiffness"][info["split"]["test"]],
                                                       dtype=torch.float32))  # fmt: skip
    loaded, _ = load_vae(info["run"])
    assert isinstance(loaded, AuthorsTrussVAE)
    ev = evaluate_vae(model, scaler, tiny, info["split"]["test"], n_prior=20)
    assert 0 <= ev["validity_raw"] <= ev["validity_connected"] <= 1


def test_validity_connected_is_the_one_component_count():
    """the paper's validity: one connected component of the decoded struts, nothing else"""
    from trussdesign.trusses.octant import connected_batch

    A = np.zeros((3, 27, 27), bool)
    A[0, 0, 1] = A[0, 1, 0] = True  # one dangling strut: connected (invalid by our checks)
    A[1, 0, 1] = A[1, 1, 0] = A[1, 5, 6] = A[1, 6, 5] = True  # two pieces
    assert connected_batch(A).tolist() == [True, False, False]  # no strut: not valid
    assert Truss(A[0].astype(np.int8), np.zeros((27, 3))).problems()


def test_post_processing_lowers_the_threshold_until_valid():
    """A point that decodes to nothing at 0.5 is decoded again at the next threshold; the
    design it gives and the threshold it took are recorded (the paper's light post-processing)."""
    from trussdesign.core.homogenize import homogenize
    from trussdesign.trusses.octant import TRIU
    from trussdesign.vae.decode import POST_PROCESS_THRESHOLDS, decode_and_homogenize

    sc = elementary("sc")
    logit = np.full(len(TRIU[0]), -8.0)
    logit[sc.adjacency[TRIU].astype(bool)] = np.log(0.38 / 0.62)  # p = 0.38 on the sc struts
    m = TrussVAE(VAEConfig(topo=2, shared=2, geom=2, width=0.05))
    with torch.no_grad():
        for p in list(m.dec_a.parameters()) + list(m.dec_x.parameters()):
            p.zero_()
        m.dec_a[-1].bias.copy_(torch.as_tensor(logit))
    z = torch.zeros(2, 6)
    plain = decode_and_homogenize(m, z)
    assert not plain.valid.any() and np.isnan(plain.threshold).all()
    fixed = decode_and_homogenize(m, z, thresholds=POST_PROCESS_THRESHOLDS)
    assert fixed.valid.all() and fixed.post_processed.all()
    np.testing.assert_array_equal(fixed.threshold, [0.35, 0.35])
    (t,) = decode_trusses(m, z[:1], 0.35)
    np.testing.assert_allclose(fixed.C[0], homogenize([repair(t)]).C[0])
    assert fixed.take([1]).threshold[0] == 0.35
    with pytest.raises(ValueError, match="thresholds"):
        decode_and_homogenize(m, z, thresholds=(0.5, 1.2))


def test_check_trusses_judges_given_trusses_as_decoded_ones():
    from trussdesign.core.homogenize import homogenize
    from trussdesign.trusses.octant import TRIU
    from trussdesign.vae.decode import check_trusses

    sc = elementary("sc")
    # the triangle round trip: the 378-vector with diagonal back to the same truss
    again = Truss.from_triangle(sc.adjacency[TRIU], sc.offsets)
    np.testing.assert_array_equal(again.adjacency, sc.adjacency)
    with pytest.raises(ValueError, match="378"):
        Truss.from_triangle(np.zeros(10), sc.offsets)
    lone = Truss.from_edges([(0, 1)])  # does not span the cell
    out = check_trusses([sc, None, lone])
    assert out.valid.tolist() == [True, False, False] and out.trusses[1:] == [None, None]
    np.testing.assert_allclose(out.C[0], homogenize([sc]).C[0])
    assert np.isnan(out.C[1:]).all() and out.threshold[0] == 0.5


def test_decoded_designs_can_be_judged_by_the_rules_and_strut_count_of_their_data():
    """``rules="authors"`` keeps the struts longer than sqrt(3)/2 and the crossing pairs that
    the authors' scheme makes (the paper text's rules drop or reject them); ``mirror_struts``
    labels the design as its data was labelled. Unknown names are named."""
    from trussdesign.core.homogenize import homogenize
    from trussdesign.trusses import ELEMENTARY_LATTICES
    from trussdesign.vae.decode import RULES, check_trusses, rules_for

    sc = Truss.from_edges(ELEMENTARY_LATTICES["sc_2x2x2"])
    long = Truss.from_edges(ELEMENTARY_LATTICES["sc_2x2x2"] + [(0, 3)])  # one strut too long
    assert [type(p).__name__ for p in long.problems()] == ["StrutTooLongError"]
    assert repair(long, "paper-text").n_struts == 24
    kept = repair(long, "authors")
    assert kept.n_struts == 25 and kept.adjacency[0, 3]
    strict = check_trusses([long], rules="paper-text")
    loose = check_trusses([long], rules="authors")
    assert not strict.valid[0] and loose.valid[0]
    np.testing.assert_allclose(loose.C[0], homogenize([long]).C[0])
    # the strut count of the FE: a lattice with struts on the mirror planes differs
    merged, doubled = (check_trusses([sc], mirror_struts=m).C[0] for m in ("merged", "doubled"))
    np.testing.assert_allclose(doubled, homogenize([sc], mirror_struts="doubled").C[0])
    assert not np.allclose(merged, doubled)
    assert set(RULES) == {"paper-text", "authors"}
    assert rules_for("paper") == "paper-text" and rules_for("authors-scripts") == "authors"
    with pytest.raises(ValueError, match="unknown design rules"):
        repair(sc, "loose")
    with pytest.raises(ValueError, match="unknown dataset generator"):
        rules_for("random")


def test_decoded_designs_are_judged_by_their_data_s_conventions_by_default(tiny, tmp_path):
    """``data_conventions`` reads the generator's rules and the FE's strut count from the
    store's meta (the defaults for data built in memory); ``evaluate_vae`` judges its prior
    samples by them and says so; the authors' rules accept every design the paper text's do."""
    from trussdesign.vae.decode import data_conventions
    from trussdesign.vae.evaluate import prior_samples

    assert data_conventions(tiny) == {"rules": "paper-text", "mirror_struts": "merged"}
    in_memory = {k: v for k, v in tiny.items() if k != "folder"}
    assert data_conventions(in_memory) == {"rules": "paper-text", "mirror_struts": "merged"}
    folder = tmp_path / "authors"
    build_dataset(folder, 40, seed=2, shard_size=40, workers=1, progress=False,
                  generator="authors", mirror_struts="doubled")  # fmt: skip
    theirs = {**load_dataset(folder), "folder": folder}
    assert data_conventions(theirs) == {"rules": "authors", "mirror_struts": "doubled"}
    model, scaler, _ = cached_vae(tiny, VAEOptions(latent=(2, 4, 2), epochs=3, width=0.05), "t",
                                  progress=False)  # fmt: skip
    test = np.arange(10)
    assert evaluate_vae(model, scaler, tiny, test, n_prior=5)["rules"] == "paper-text"
    ev = evaluate_vae(model, scaler, tiny, test, n_prior=5, rules="authors")
    assert ev["rules"] == "authors"
    strict, loose = (prior_samples(model, 200, 0, r) for r in ("paper-text", "authors"))
    assert (loose["valid"] | ~strict["valid"]).all()  # the looser rules keep every valid one
    assert (loose["valid_repaired"] | ~strict["valid_repaired"]).all()
    np.testing.assert_array_equal(loose["connected"], strict["connected"])  # not a rule

"""Evaluating the truss VAE: reconstruction, stiffness prediction and generation.

:func:`evaluate_vae` reports topology accuracy (all pairs, and pairs that are a strut in truth
or reconstruction), node-position R^2 (the paper's metric; dominated by the fixed nominal
coordinates, so also the R^2 of the free offsets alone), stiffness R^2 and the validity of
prior samples, three ways:

``validity_connected``
    the paper's validity score as the authors' code computes it (``invOpt/invOpt.py``): the
    graph of the decoded struts is one connected component (Supplementary Note 1's constraint
    (1)); no length, dangling-strut or crossing check. The measure behind the paper's 82.3%.
``validity_raw``
    ours, stricter: every constraint of the training data's design rules holds as decoded
    (:meth:`~trussdesign.trusses.octant.Truss.problems`: connected, no dangling strut, and
    under the paper text's rules struts at most ``sqrt(3)/2`` and none crossing, which the
    authors' scheme keeps neither of; :data:`~trussdesign.vae.decode.RULES`).
``validity_repaired``
    the same after the light post-processing of :func:`~trussdesign.vae.decode.repair`.

The rules are the data's (:func:`~trussdesign.vae.decode.data_conventions`) unless given, so a
model is held to the rules of the trusses it learnt from.
"""

from __future__ import annotations

import numpy as np
import torch

from ..ml.data import scaler_inverse
from ..ml.metrics import mean_baseline_r2, r2_columns
from ..trusses.octant import FREE, NODES, TRIU, connected_batch, features_to_offsets
from .decode import (
    data_conventions,
    decode_and_homogenize,
    decode_trusses,
    design_problems,
    repair,
)
from .training import tensors

__all__ = ["evaluate_vae", "prior_samples", "reconstruct_trusses"]


@torch.no_grad()
def evaluate_vae(model, scaler, data, index, n_prior: int = 1000, seed: int = 0,
                 train_index=None, rules: str | None = None) -> dict:  # fmt: skip
    """Reconstruction, prediction and generation metrics on the records ``index``, with the
    trivial baselines on the same records: ``baseline_adjacency_accuracy_all_pairs`` (no strut
    anywhere), ``baseline_r2_stiffness`` and ``baseline_r2_offsets`` (the training mean;
    :func:`~trussdesign.ml.metrics.mean_baseline_r2`). The training records are
    ``train_index`` (default: every record not in ``index``). Prior samples are judged by
    ``rules`` (:data:`~trussdesign.vae.decode.RULES`; default: the data's,
    :func:`~trussdesign.vae.decode.data_conventions`), which the result names."""
    rules = data_conventions(data)["rules"] if rules is None else rules
    t = tensors(data, index, scaler)
    mu, _ = model.encode(t["a"], t["x"])
    logits, feats = model.decode(mu)
    a_hat = (torch.sigmoid(logits) > 0.5).numpy()
    a = t["a"].numpy() > 0.5
    off = TRIU[0] != TRIU[1]
    acc_all = float((a_hat[:, off] == a[:, off]).mean())
    union = (a | a_hat)[:, off]
    acc_union = float(((a_hat == a)[:, off] & union).sum() / max(1, union.sum()))
    # node positions of the nodes used by the true truss
    off_true = data["offsets"][index]
    off_hat = np.stack([features_to_offsets(x) for x in feats.numpy()])
    used = data["adjacency"][index].any(axis=2)
    pos_true = (NODES[None] + off_true)[used]
    pos_hat = (NODES[None] + off_hat)[used]
    r2_pos = r2_columns(pos_true, pos_hat)
    # the free offsets alone (positions are dominated by the fixed nominal coordinates, so
    # their R^2 is high even for a poor model): per axis over free coordinates of used nodes
    if train_index is None:
        train_index = np.setdiff1d(np.arange(len(data["stiffness"])), index)
    used_train = data["adjacency"][train_index].any(axis=2)
    off_train = data["offsets"][train_index]
    r2_feat, base_feat = [], []
    for axis in range(3):
        free = used & FREE[None, :, axis]
        r2_feat.append(float(r2_columns(off_true[..., axis][free], off_hat[..., axis][free])[0]))
        free_train = used_train & FREE[None, :, axis]
        base_feat += mean_baseline_r2(off_train[..., axis][free_train],
                                      off_true[..., axis][free])  # fmt: skip
    S_hat = scaler_inverse(scaler, model.predict(mu).numpy())
    r2_S = r2_columns(data["stiffness"][index], S_hat)
    prior = prior_samples(model, n_prior, seed, rules)
    return {
        "adjacency_accuracy_all_pairs": acc_all,
        "adjacency_accuracy_strut_pairs": acc_union,
        "baseline_adjacency_accuracy_all_pairs": float((~a[:, off]).mean()),
        "baseline_r2_stiffness": mean_baseline_r2(
            data["stiffness"][train_index], data["stiffness"][index]
        ),
        "baseline_r2_offsets": base_feat,
        "r2_positions": r2_pos.tolist(),
        "r2_offsets": r2_feat,
        "r2_stiffness": r2_S.tolist(),
        "validity_connected": float(prior["connected"].mean()),
        "validity_raw": float(prior["valid"].mean()),
        "validity_repaired": float(prior["valid_repaired"].mean()),
        "valid_and_spanning_repaired": float(prior["spans"].mean()),
        "rules": rules,
        "predicted_stiffness": S_hat,
        "reconstructed_offsets": off_hat,
        "reconstructed_adjacency": a_hat,
    }


@torch.no_grad()
def prior_samples(model, count: int, seed: int = 0, rules: str = "paper-text") -> dict:
    """Decode ``count`` prior samples ``z ~ N(0, I)`` and check them (the validity score) by
    the design ``rules`` (:data:`~trussdesign.vae.decode.RULES`).

    Returns
    -------
    dict with ``z`` (count, d), ``trusses`` (as decoded), ``repaired`` (:func:`repair`, None where
    nothing is left), ``connected`` (the decoded struts form one connected component: the
    paper's validity), ``valid`` / ``valid_repaired`` (no violated constraint, before / after
    repair) and ``spans`` (valid after repair and spanning the cell), each (count,) bool
    """
    g = torch.Generator().manual_seed(seed)
    z = torch.randn(count, model.config.d, generator=g)
    trusses = decode_trusses(model, z)
    repaired = [repair(t, rules) for t in trusses]
    valid_rep = np.array([r is not None and not design_problems(r, rules) for r in repaired])
    return {
        "z": z.numpy(),
        "trusses": trusses,
        "repaired": repaired,
        "connected": connected_batch(np.stack([t.adjacency for t in trusses]).astype(bool)),
        "valid": np.array([not design_problems(t, rules) for t in trusses]),
        "valid_repaired": valid_rep,
        "spans": np.array([v and r.spans_cell() for v, r in zip(valid_rep, repaired, strict=True)]),
    }


@torch.no_grad()
def reconstruct_trusses(model, trusses, rules: str = "paper-text",
                        mirror_struts: str = "merged") -> dict:  # fmt: skip
    """Encode trusses (their mean embedding) and decode them again, as the inverse design
    reaches a design: whether the model can represent a truss that is not in its data.

    Parameters
    ----------
    trusses : sequence of :class:`~trussdesign.trusses.octant.Truss`
    rules, mirror_struts : how the decoded trusses are judged and labelled
        (:func:`~trussdesign.vae.decode.decode_and_homogenize`)

    Returns
    -------
    dict of (n,) arrays: ``struts`` of each truss, ``wrong_links`` (strut pairs, of 351, the
    decoded adjacency gets wrong at threshold 0.5), ``same_topology`` (none wrong), ``valid``
    (the decoded truss, repaired, is a valid design by FE) and ``C`` (n, 6, 6) its FE stiffness
    (NaN where invalid)
    """
    trusses = list(trusses)
    if not trusses:
        raise ValueError("reconstruct_trusses needs at least one truss")
    a = torch.as_tensor(np.stack([t.adjacency_vector for t in trusses]), dtype=torch.float32)
    x = torch.as_tensor(np.stack([t.node_features for t in trusses]), dtype=torch.float32)
    mu, _ = model.encode(a, x)
    logits, _ = model.decode(mu)
    off = TRIU[0] != TRIU[1]
    wrong = ((torch.sigmoid(logits) > 0.5).numpy() != (a.numpy() > 0.5))[:, off].sum(axis=1)
    checked = decode_and_homogenize(model, mu.numpy(), rules=rules, mirror_struts=mirror_struts)
    return {
        "struts": np.array([t.n_struts for t in trusses]),
        "wrong_links": wrong.astype(int),
        "same_topology": wrong == 0,
        "valid": np.asarray(checked.valid, bool),
        "C": checked.C,
    }

"""Gradient-based inverse design in the VAE's latent space (Zheng et al. 2023, Supp. Note 3.5),
checked by FE.

Objectives are small functions of the predicted stiffness components ``S`` (B, 9, original
units) returning a (B,) loss to *minimize*; :data:`OBJECTIVES` names them (adding one is one
function). The paper's procedure (:func:`optimize`): start from the training structures best
for the objective (by their FE labels), optimize their latent vectors with Adam in one batch
through the loop decode -> re-encode -> predict (so the predictor sees the code of a decodable
truss; gradients flow through the soft decoder outputs), record the path, then decode,
repair, validate and FE-homogenize every candidate. The result is the best by FE.
"""

from __future__ import annotations

import numpy as np
import torch

from .elasticity import ORTHOTROPIC_COMPONENTS

__all__ = [
    "OBJECTIVES",
    "engineering_torch",
    "objective",
    "optimize",
    "fe_objective",
    "path_objective",
]

_PAIRS = list(ORTHOTROPIC_COMPONENTS.values())
_NU = {
    "nu12": (0, 1),
    "nu13": (0, 2),
    "nu23": (1, 2),
    "nu21": (1, 0),
    "nu31": (2, 0),
    "nu32": (2, 1),
}


def _voigt(S9):
    C = S9.new_zeros(S9.shape[:-1] + (6, 6))
    for k, (i, j) in enumerate(_PAIRS):
        C[..., i, j] = S9[..., k]
        C[..., j, i] = S9[..., k]
    return C


def engineering_torch(S9) -> dict:
    """Differentiable E (B, 3), nu (dict of (B,)), K_V, G_V from 9 stiffness components."""
    C = _voigt(S9)
    # pseudo-inverse: the inverse for a proper stiffness, and no crash for the singular
    # matrices an untrained or extrapolating predictor can output
    S = torch.linalg.pinv(C, hermitian=True)
    d = torch.diagonal(S, dim1=-2, dim2=-1)
    nu = {k: -S[..., i, j] / S[..., i, i] for k, (i, j) in _NU.items()}
    a = C[..., 0, 0] + C[..., 1, 1] + C[..., 2, 2]
    b = C[..., 0, 1] + C[..., 0, 2] + C[..., 1, 2]
    c = C[..., 3, 3] + C[..., 4, 4] + C[..., 5, 5]
    return {"E": 1.0 / d[..., :3], "nu": nu, "K_V": (a + 2 * b) / 9, "G_V": (a - b + 3 * c) / 15}


def _maximize_E(i):
    return lambda S9: -engineering_torch(S9)["E"][..., i]


def _nu(name, sign):
    return lambda S9: sign * engineering_torch(S9)["nu"][name]


def _max_KG(S9):
    e = engineering_torch(S9)
    return -e["K_V"] / e["G_V"]


OBJECTIVES = {
    "maximize-E11": _maximize_E(0),
    "maximize-E22": _maximize_E(1),
    "maximize-E33": _maximize_E(2),
    "maximize-KV/GV": _max_KG,
    **{f"minimize-{k}": _nu(k, 1.0) for k in _NU},
    **{f"maximize-{k}": _nu(k, -1.0) for k in _NU},
}


def objective(name: str, target=None):
    """The loss function of a named objective, or ``"match"`` with a 9-vector ``target``
    (relative squared error)."""
    if name == "match":
        t = torch.as_tensor(np.asarray(target, float), dtype=torch.float32)
        return lambda S9: (((S9 - t) / t.abs().clamp_min(1e-6)) ** 2).mean(-1)
    try:
        return OBJECTIVES[name]
    except KeyError:
        raise ValueError(
            f"unknown objective {name!r}; choose from {sorted(OBJECTIVES)} or 'match'"
        ) from None


def fe_objective(name: str, C, target=None) -> np.ndarray:
    """The same objective evaluated on FE stiffness matrices (B, 6, 6) -> (B,) (NaN stays NaN)."""
    from .elasticity import orthotropic_components

    S9 = torch.as_tensor(orthotropic_components(np.nan_to_num(C, nan=1.0)), dtype=torch.float64)
    out = objective(name, target)(S9).numpy()
    return np.where(np.isnan(C).any(axis=(-2, -1)), np.nan, out)


def optimize(
    model,
    scaler,
    data,
    name: str,
    n_init: int = 100,
    steps: int = 200,
    lr: float = 0.01,
    target=None,
    train_index=None,
    record_every: int = 10,
) -> dict:
    """Optimize ``n_init`` latent vectors for an objective; verify every candidate by FE.

    Returns
    -------
    dict with ``path`` (steps//record_every + 1, n_init, d), ``predicted`` (n_init,) objective
    by the predictor at the end, ``fe`` (n_init,) by FE (NaN where the decoded truss is invalid),
    ``best`` (index of the best by FE), ``initial_index`` (dataset indices), ``result``
    (:func:`trussdesign.latent.decode_and_homogenize` of the final points).
    """
    from .generative import tensors
    from .latent import decode_and_homogenize

    f = objective(name, target)
    idx = np.arange(len(data["stiffness"])) if train_index is None else np.asarray(train_index)
    labels = fe_objective(name, _c_from_s9(data["stiffness"][idx]), target)
    init = idx[np.argsort(np.nan_to_num(labels, nan=np.inf))[:n_init]]
    t = tensors(data, init, scaler)
    with torch.no_grad():
        z0, _ = model.encode(t["a"], t["x"])
    z = z0.clone().requires_grad_(True)
    opt = torch.optim.Adam([z], lr=lr)
    path = [z0.numpy().copy()]
    for step in range(steps):
        logits, feats = model.decode(z)
        mu, _ = model.encode(torch.sigmoid(logits), feats)  # re-encode the decoded truss
        S9 = scaler.inverse(model.predict(mu))
        loss = f(S9).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        if (step + 1) % record_every == 0:
            path.append(z.detach().numpy().copy())
    zf = z.detach().numpy()
    with torch.no_grad():
        logits, feats = model.decode(z)
        mu, _ = model.encode(torch.sigmoid(logits), feats)
        predicted = f(scaler.inverse(model.predict(mu))).numpy()
    res = decode_and_homogenize(model, zf)
    fe = fe_objective(name, res["C"], target)
    best = int(np.nanargmin(fe)) if np.isfinite(fe).any() else None
    return {
        "path": np.stack(path),
        "predicted": predicted,
        "fe": fe,
        "best": best,
        "initial_index": init,
        "initial_fe": labels[np.argsort(np.nan_to_num(labels, nan=np.inf))[:n_init]],
        "result": res,
    }


@torch.no_grad()
def path_objective(model, scaler, name: str, path, target=None) -> np.ndarray:
    """The predictor's objective along recorded latent paths: ``path`` (T, n, d) -> (T, n),
    through the same decode -> re-encode -> predict loop as the optimization."""
    f = objective(name, target)
    z = torch.as_tensor(np.asarray(path), dtype=torch.float32)
    T, n, d = z.shape
    logits, feats = model.decode(z.reshape(-1, d))
    mu, _ = model.encode(torch.sigmoid(logits), feats)
    return f(scaler.inverse(model.predict(mu))).numpy().reshape(T, n)


def _c_from_s9(S9):
    from .elasticity import from_orthotropic_components

    return from_orthotropic_components(S9)

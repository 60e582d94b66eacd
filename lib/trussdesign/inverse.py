"""Gradient-based inverse design in the VAE's latent space (Zheng et al. 2023, Supp. Note 3.5),
checked by FE.

Objectives are small functions of the predicted stiffness components ``S`` (B, 9, original
units) returning a (B,) loss to *minimize*: ``maximize-P`` or ``minimize-P`` of a property
``P`` of :data:`PROPERTIES` (adding a property is one small function), or ``match`` of a
stiffness vector. The paper's procedure (:func:`optimize`): start from the training structures
best for the objective (by their FE labels), optimize their latent vectors with Adam in one
batch through the loop decode -> re-encode -> predict (so the predictor sees the code of a
decodable truss; gradients flow through the soft decoder outputs), record the path, then
decode, repair, validate and FE-homogenize every recorded point. The result is the best by
FE, never by the predictor. :func:`refine` goes past the paper: an FE-guided local search in
latent space around the FE-checked path.
"""

from __future__ import annotations

import time

import numpy as np
import torch

from .elasticity import ORTHOTROPIC_COMPONENTS

__all__ = [
    "OBJECTIVES",
    "engineering_torch",
    "objective",
    "PROPERTIES",
    "split_objective",
    "to_property",
    "fe_property",
    "optimize",
    "refine",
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


def _E(i):
    return lambda S9: engineering_torch(S9)["E"][..., i]


def _nu(name):
    return lambda S9: engineering_torch(S9)["nu"][name]


def _KG(S9):
    e = engineering_torch(S9)
    return e["K_V"] / e["G_V"]


#: Properties of the 9 orthotropic stiffness components (B, 9) -> (B,); objectives are
#: ``maximize-<property>`` and ``minimize-<property>`` of these
PROPERTIES = {
    "E11": _E(0),
    "E22": _E(1),
    "E33": _E(2),
    **{k: _nu(k) for k in _NU},
    "KV": lambda S9: engineering_torch(S9)["K_V"],
    "GV": lambda S9: engineering_torch(S9)["G_V"],
    "KV/GV": _KG,
}
_SENSE = {"maximize": -1.0, "minimize": 1.0}

#: The named objectives (a loss to minimize, (B, 9) -> (B,)): the paper's three targets and
#: their relatives; any ``maximize-``/``minimize-`` of :data:`PROPERTIES` is accepted too
OBJECTIVES = {
    "maximize-E11": lambda S9: -PROPERTIES["E11"](S9),
    "maximize-E22": lambda S9: -PROPERTIES["E22"](S9),
    "maximize-E33": lambda S9: -PROPERTIES["E33"](S9),
    "maximize-KV/GV": lambda S9: -PROPERTIES["KV/GV"](S9),
    **{f"minimize-{k}": PROPERTIES[k] for k in _NU},
    **{f"maximize-{k}": (lambda f: lambda S9: -f(S9))(PROPERTIES[k]) for k in _NU},
}


def split_objective(name: str) -> tuple[str, float]:
    """``"maximize-E22"`` -> ``("E22", -1.0)``: the property and the sign with which it enters
    the loss (objective = sign * property)."""
    sense, _, prop = name.partition("-")
    if sense not in _SENSE or prop not in PROPERTIES:
        raise ValueError(f"unknown objective {name!r}; choose from {sorted(OBJECTIVES)} or 'match'")
    return prop, _SENSE[sense]


def to_property(name: str, values):
    """Objective values of a named objective -> the property itself (undoes the sign)."""
    return split_objective(name)[1] * np.asarray(values, float)


def fe_property(prop: str, C) -> np.ndarray:
    """A property of :data:`PROPERTIES` from stiffness matrices (B, 6, 6) -> (B,); NaN where
    ``C`` has a NaN (an invalid design)."""
    return _on_fe(PROPERTIES[prop], C)


def _on_fe(fn, C):
    """A function of (B, 9) stiffness components applied to FE matrices (B, 6, 6), in float64;
    NaN where ``C`` has a NaN."""
    from .elasticity import orthotropic_components

    C = np.asarray(C, float)
    S9 = torch.as_tensor(orthotropic_components(np.nan_to_num(C, nan=1.0)), dtype=torch.float64)
    return np.where(np.isnan(C).any(axis=(-2, -1)), np.nan, fn(S9).numpy())


def objective(name: str, target=None):
    """The loss function of a named objective, or ``"match"`` with a 9-vector ``target``
    (relative squared error)."""
    if name == "match":
        if target is None or np.shape(target) != (9,) or not np.isfinite(target).all():
            raise ValueError(
                "objective 'match' needs a finite target of the 9 stiffness components "
                f"{list(ORTHOTROPIC_COMPONENTS)}"
            )
        t = torch.as_tensor(np.asarray(target, float), dtype=torch.float32)
        return lambda S9: (((S9 - t) / t.abs().clamp_min(1e-6)) ** 2).mean(-1)
    if name in OBJECTIVES:
        return OBJECTIVES[name]
    prop, sign = split_objective(name)
    return lambda S9: sign * PROPERTIES[prop](S9)


def fe_objective(name: str, C, target=None) -> np.ndarray:
    """The same objective evaluated on FE stiffness matrices (B, 6, 6) -> (B,) (NaN stays NaN)."""
    return _on_fe(objective(name, target), C)


def _fe_best(name, z, checked, target=None, **where) -> dict | None:
    """The best FE-checked design among latent points ``z`` (N, d) with their
    :func:`~trussdesign.latent.decode_and_homogenize` result ``checked``."""
    fe = fe_objective(name, checked["C"], target)
    if not np.isfinite(fe).any():
        return None
    i = int(np.nanargmin(fe))
    return {"z": np.asarray(z[i]), "fe": float(fe[i]), "truss": checked["trusses"][i],
            "C": checked["C"][i], **{k: int(v[i]) for k, v in where.items()}}  # fmt: skip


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

    Every recorded point of the path (the start, every ``record_every`` steps, and the end) is
    decoded, repaired and homogenized: the decoded trusses along the way are designs the
    search proposed too, and FE checks of all ``T * n_init`` of them cost a few seconds (6 s
    for 2,100 on 2 cores). ``best`` is the best of them by FE.

    Returns
    -------
    dict with
        ``path`` (T, n_init, d), T = ceil(steps / record_every) + 1, ``path[-1]`` the end;
        ``steps`` (T,) the iteration of each recorded row;
        ``predicted`` (n_init,) objective by the predictor at the end and ``fe`` (n_init,) by
        FE (NaN where the decoded truss is invalid); ``path_fe`` (T, n_init) FE along the path
        with ``path_C`` (T, n_init, 6, 6) the stiffness and ``path_trusses`` (T lists of
        n_init, None where invalid) the repaired trusses behind it;
        ``result`` :func:`trussdesign.latent.decode_and_homogenize` of the end points;
        ``best`` dict (``z`` latent point, ``fe`` its objective by FE, ``truss``, ``C``,
        ``step`` row of the path, ``candidate``) or None if no decoded truss is valid;
        ``final_best`` the same among the end points only (the paper's reading);
        ``initial_index`` (n_init,) dataset indices of the initial guesses, ``initial_fe``
        their FE-labelled objective; ``seconds`` wall times of the gradient search
        (``gradient``) and of the FE check of the path (``fe_check``).
    """
    from .generative import tensors
    from .latent import decode_and_homogenize

    if steps < 1 or record_every < 1 or n_init < 1:
        raise ValueError("steps, record_every and n_init must be positive")
    f = objective(name, target)
    idx = np.arange(len(data["stiffness"])) if train_index is None else np.asarray(train_index)
    labels = fe_objective(name, _c_from_s9(data["stiffness"][idx]), target)
    order = np.argsort(np.nan_to_num(labels, nan=np.inf))[:n_init]
    init = idx[order]
    t = tensors(data, init, scaler)
    with torch.no_grad():
        z0, _ = model.encode(t["a"], t["x"])
    t0 = time.perf_counter()
    z = z0.clone().requires_grad_(True)
    opt = torch.optim.Adam([z], lr=lr)
    path, at = [z0.numpy().copy()], [0]
    for step in range(1, steps + 1):
        logits, feats = model.decode(z)
        mu, _ = model.encode(torch.sigmoid(logits), feats)  # re-encode the decoded truss
        S9 = scaler.inverse(model.predict(mu))
        loss = f(S9).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        if step % record_every == 0 or step == steps:
            path.append(z.detach().numpy().copy())
            at.append(step)
    path = np.stack(path)
    T, n, d = path.shape
    predicted = path_objective(model, scaler, name, path[-1:], target)[0]
    t_opt = time.perf_counter()
    checked = decode_and_homogenize(model, path.reshape(-1, d))
    path_fe = fe_objective(name, checked["C"], target).reshape(T, n)
    rows, cand = np.divmod(np.arange(T * n), n)
    end = slice((T - 1) * n, T * n)
    result = {k: v[end] for k, v in checked.items()}
    return {
        "path": path,
        "steps": np.asarray(at),
        "predicted": predicted,
        "fe": path_fe[-1],
        "path_fe": path_fe,
        "path_C": checked["C"].reshape(T, n, 6, 6),
        "path_trusses": [checked["trusses"][i * n : (i + 1) * n] for i in range(T)],
        "result": result,
        "best": _fe_best(name, path.reshape(-1, d), checked, target, step=rows, candidate=cand),
        "final_best": _fe_best(
            name, path[-1], result, target, step=np.full(n, T - 1), candidate=np.arange(n)
        ),
        "initial_index": init,
        "initial_fe": labels[order],
        "seconds": {"gradient": t_opt - t0, "fe_check": time.perf_counter() - t_opt},
    }


def refine(
    model,
    name: str,
    z,
    fe,
    rng: np.random.Generator,
    betas=(0.5, 0.3, 0.15, 0.05),
    rounds: int = 15,
    parents: int = 10,
    children: int = 20,
    target=None,
    progress: bool = False,
) -> dict:
    """FE-guided refinement in latent space, past the paper: an elitist evolution strategy
    whose oracle is our FE, not the predictor.

    Each round takes the ``parents`` best FE-checked points so far, draws ``children``
    neighbourhood samples ``z + beta * eps`` around each (Supplementary eq. 11), decodes,
    repairs and homogenizes them, and adds the valid ones to the pool; ``rounds`` rounds at
    each ``beta`` of ``betas`` (coarse to fine). The default schedule was chosen among three
    (0.3/0.15/0.05 x 20 rounds, 0.15/0.05 x 30, this one x 15: the same 12,000 FE checks) by
    the spread over seeds 0-4 at ``default``: it was the only one whose K_V/G_V optimum
    passed the training extreme for every seed. Started from the FE-checked path of
    :func:`optimize`, it corrects what the predictor gets wrong about the decoded trusses
    (its error grows toward the property extremes, where the training data is sparse), at a
    cost of at most ``len(betas) * rounds * parents * children`` FE solves (fewer parents while
    the pool is smaller than ``parents``).

    Parameters
    ----------
    z : (N, d) latent points already checked, with ``fe`` (N,) their FE objective (NaN:
        invalid, ignored)
    rng : the generator of the neighbourhood samples

    Returns
    -------
    dict with ``z`` (M, d) and ``fe`` (M,) every valid point evaluated (the start included),
    ``history`` (len(betas) * rounds,) best objective after each round, ``evaluated`` FE
    checks run, ``valid_fraction`` of the samples, ``best`` (as in :func:`optimize`, with
    ``round``: 0 for a start point)
    """
    from tqdm.auto import tqdm

    from .generative import neighbourhood
    from .latent import decode_and_homogenize

    z, fe = np.atleast_2d(np.asarray(z, float)), np.asarray(fe, float)
    keep = np.isfinite(fe)
    if not keep.any():
        raise ValueError("refine needs at least one valid FE-checked starting point")
    Z, F, born = z[keep], fe[keep], np.zeros(int(keep.sum()), int)
    history, evaluated, valid = [], 0, 0
    schedule = [b for b in betas for _ in range(rounds)]
    for k, beta in enumerate(tqdm(schedule, desc=f"refine {name}", disable=not progress), 1):
        top = Z[np.argsort(F)[:parents]]
        kids = np.concatenate([neighbourhood(p, beta, children, rng) for p in top])
        f = fe_objective(name, decode_and_homogenize(model, kids)["C"], target)
        ok = np.isfinite(f)
        evaluated, valid = evaluated + len(kids), valid + int(ok.sum())
        Z, F = np.concatenate([Z, kids[ok]]), np.concatenate([F, f[ok]])
        born = np.concatenate([born, np.full(int(ok.sum()), k)])
        history.append(float(F.min()))
    i = int(np.argmin(F))
    checked = decode_and_homogenize(model, Z[i])  # the decoder is deterministic
    best = _fe_best(name, Z[i : i + 1], checked, target, round=born[i : i + 1])
    return {"z": Z, "fe": F, "history": np.asarray(history), "evaluated": evaluated,
            "valid_fraction": valid / max(evaluated, 1), "best": best}  # fmt: skip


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

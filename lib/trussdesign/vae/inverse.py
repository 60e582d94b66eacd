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
latent space around the FE-checked path. :func:`inverse_design` is the whole procedure in one
call (gradient search, FE check of the paths, refinement, best overall, the distance beyond
the training extreme, export), the one that notebook 06, ``trussdesign design`` and
``python -m trussdesign.bench design`` run.

Property formulas come from :mod:`trussdesign.core.elasticity` (one source for numpy and
torch), so the differentiable objectives and the FE read-out cannot drift apart.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from ..core.elasticity import (
    ORTHOTROPIC_COMPONENTS,
    POISSON_PAIRS,
    engineering_constants,
    from_orthotropic_components,
    orthotropic_components,
    voigt_moduli,
)
from ..core.homogenize import DEFAULT_OPTIONS
from ..ml.data import scaler_inverse
from ..trusses.export import truss_json, truss_stl
from .decode import Decoded, data_conventions, decode_and_homogenize
from .latent import neighbourhood
from .training import tensors

__all__ = [
    "OBJECTIVES",
    "PROPERTIES",
    "DEFAULT_LR",
    "objective",
    "split_objective",
    "to_property",
    "fe_property",
    "fe_objective",
    "path_objective",
    "training_extreme",
    "Design",
    "GradientSearch",
    "Refinement",
    "InverseDesign",
    "optimize",
    "refine",
    "inverse_design",
]

#: Adam step size of the latent search (our choice: the paper gives none; at 0.01 the 200
#: steps barely leave the starting structures)
DEFAULT_LR = 0.05


def _C(S9):
    return from_orthotropic_components(S9)


def _E(i):
    return lambda S9: engineering_constants(_C(S9))["E"][..., i]


def _nu(name):
    k = list(POISSON_PAIRS).index(name)
    return lambda S9: engineering_constants(_C(S9))["nu"][..., k]


def _KV(S9):
    return voigt_moduli(_C(S9))[0]


def _GV(S9):
    return voigt_moduli(_C(S9))[1]


def _KG(S9):
    KV, GV = voigt_moduli(_C(S9))
    return KV / GV


#: Properties of the 9 orthotropic stiffness components (B, 9) -> (B,) (torch or numpy);
#: objectives are ``maximize-<property>`` and ``minimize-<property>`` of these
PROPERTIES = {
    "E11": _E(0),
    "E22": _E(1),
    "E33": _E(2),
    **{k: _nu(k) for k in POISSON_PAIRS},
    "KV": _KV,
    "GV": _GV,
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
    **{f"minimize-{k}": PROPERTIES[k] for k in POISSON_PAIRS},
    **{f"maximize-{k}": (lambda f: lambda S9: -f(S9))(PROPERTIES[k]) for k in POISSON_PAIRS},
}


def split_objective(name: str) -> tuple[str, float]:
    """``"maximize-E22"`` -> ``("E22", -1.0)``: the property and the sign with which it enters
    the loss (objective = sign * property)."""
    sense, _, prop = name.partition("-")
    if sense not in _SENSE or prop not in PROPERTIES:
        raise ValueError(f"unknown objective {name!r}; choose from {sorted(OBJECTIVES)} or 'match'")
    return prop, _SENSE[sense]


def to_property(name: str, values) -> np.ndarray:
    """Objective values of a named objective -> the property itself (undoes the sign)."""
    return split_objective(name)[1] * np.asarray(values, float)


def fe_property(prop: str, C) -> np.ndarray:
    """A property of :data:`PROPERTIES` from stiffness matrices (B, 6, 6) -> (B,); NaN where
    ``C`` has a NaN (an invalid design)."""
    return _on_fe(PROPERTIES[prop], C)


def _on_fe(fn, C):
    """A function of (B, 9) stiffness components applied to FE matrices (B, 6, 6), in float64;
    NaN where ``C`` has a NaN."""
    C = np.asarray(C, float)
    S9 = torch.as_tensor(orthotropic_components(np.nan_to_num(C, nan=1.0)), dtype=torch.float64)
    return np.where(np.isnan(C).any(axis=(-2, -1)), np.nan, fn(S9).numpy())


def objective(name: str, target=None) -> Callable:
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


def training_extreme(name: str, data: dict, index) -> float:
    """The training set's most extreme value of the property of objective ``name`` (max for
    ``maximize-``, min for ``minimize-``), from the FE labels of the records ``index``."""
    prop, sign = split_objective(name)
    values = fe_property(prop, from_orthotropic_components(data["stiffness"][index]))
    return float(np.nanmax(values) if sign < 0 else np.nanmin(values))


@dataclass
class Design:
    """One FE-checked design.

    Attributes
    ----------
    z : (d,) latent point
    fe : float, the objective by FE (a loss: ``-E22`` for ``maximize-E22``)
    truss : the repaired :class:`~trussdesign.trusses.Truss`
    C : (6, 6) FE stiffness (units of E_s)
    step : row of the recorded path (gradient search), else None
    candidate : which of the initial guesses (gradient search), else None
    round : refinement round that found it (0: a start point), else None
    """

    z: np.ndarray
    fe: float
    truss: object
    C: np.ndarray
    step: int | None = None
    candidate: int | None = None
    round: int | None = None


@dataclass
class GradientSearch:
    """The paper's gradient search with every recorded path point FE-checked (:func:`optimize`).

    Attributes
    ----------
    path : (T, n, d) latent points, T = ceil(steps / record_every) + 1; ``path[-1]`` the end
    steps : (T,) the iteration of each recorded row
    predicted : (n,) objective by the predictor at the end
    path_fe : (T, n) objective by FE along the paths (NaN: invalid decode)
    checked : :class:`~trussdesign.vae.decode.Decoded` of all T * n path points (row-major)
    best : the best design by FE over all path points, None if none is valid
    final_best : the same among the end points only (the paper's reading)
    initial_index : (n,) dataset indices of the initial guesses
    initial_fe : (n,) their FE-labelled objective
    seconds : wall times of the gradient search (``gradient``) and the FE check (``fe_check``)
    """

    path: np.ndarray
    steps: np.ndarray
    predicted: np.ndarray
    path_fe: np.ndarray
    checked: Decoded
    best: Design | None
    final_best: Design | None
    initial_index: np.ndarray
    initial_fe: np.ndarray
    seconds: dict = field(default_factory=dict)

    @property
    def fe(self) -> np.ndarray:
        """(n,) objective by FE of the end points."""
        return self.path_fe[-1]

    @property
    def path_C(self) -> np.ndarray:
        """(T, n, 6, 6) FE stiffness along the paths (NaN where invalid)."""
        T, n = self.path_fe.shape
        return self.checked.C.reshape(T, n, 6, 6)

    def path_trusses(self, row: int) -> list:
        """The repaired trusses of recorded row ``row`` (n, None where invalid)."""
        n = self.path_fe.shape[1]
        return self.checked.trusses[row * n : (row + 1) * n]


@dataclass
class Refinement:
    """FE-guided refinement (:func:`refine`).

    Attributes
    ----------
    z : (M, d) every valid point evaluated (the start included), ``fe`` (M,) their objective
    history : (rounds,) best objective after each round
    evaluated : FE checks run; ``valid_fraction`` of the samples
    best : the best design (with ``round``)
    """

    z: np.ndarray
    fe: np.ndarray
    history: np.ndarray
    evaluated: int
    valid_fraction: float
    best: Design


def _conventions(data, rules=None, mirror_struts=None) -> dict:
    """``rules`` and ``mirror_struts``, each defaulting to the data's."""
    own = data_conventions(data) if rules is None or mirror_struts is None else {}
    return {"rules": rules or own["rules"], "mirror_struts": mirror_struts or own["mirror_struts"]}


def _fe_best(name, z, checked: Decoded, target=None, **where) -> Design | None:
    """The best FE-checked design among latent points ``z`` (N, d) with their
    :func:`~trussdesign.vae.decode.decode_and_homogenize` result ``checked``; ``where`` maps
    a :class:`Design` field to (N,) values."""
    fe = fe_objective(name, checked.C, target)
    if not np.isfinite(fe).any():
        return None
    i = int(np.nanargmin(fe))
    return Design(np.asarray(z[i]), float(fe[i]), checked.trusses[i], checked.C[i],
                  **{k: int(v[i]) for k, v in where.items()})  # fmt: skip


def optimize(
    model,
    scaler,
    data,
    name: str,
    n_init: int = 100,
    steps: int = 200,
    lr: float = DEFAULT_LR,
    target=None,
    train_index=None,
    record_every: int | None = None,
    rules: str | None = None,
    mirror_struts: str | None = None,
) -> GradientSearch:
    """Optimize ``n_init`` latent vectors for an objective; verify every candidate by FE.

    The starting points are the ``n_init`` records of ``train_index`` (default: all) best for
    the objective by their FE labels, encoded. Every recorded point of the path (the start,
    every ``record_every`` steps, default ``steps // 20``, and the end) is decoded, repaired
    and homogenized: the decoded trusses along the way are designs the search proposed too,
    and FE checks of all of them cost a few seconds. ``best`` is the best of them by FE.
    The checks hold the designs to ``rules`` and label them with ``mirror_struts``
    (:func:`~trussdesign.vae.decode.decode_and_homogenize`), by default the data's
    (:func:`~trussdesign.vae.decode.data_conventions`), so a design and the training
    extreme it is compared with are measured alike.
    """
    record_every = max(1, steps // 20) if record_every is None else record_every
    if steps < 1 or record_every < 1 or n_init < 1:
        raise ValueError("steps, record_every and n_init must be positive")
    conv = _conventions(data, rules, mirror_struts)
    f = objective(name, target)
    idx = np.arange(len(data["stiffness"])) if train_index is None else np.asarray(train_index)
    labels = fe_objective(name, from_orthotropic_components(data["stiffness"][idx]), target)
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
        S9 = scaler_inverse(scaler, model.predict(mu))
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
    checked = decode_and_homogenize(model, path.reshape(-1, d), **conv)
    path_fe = fe_objective(name, checked.C, target).reshape(T, n)
    rows, cand = np.divmod(np.arange(T * n), n)
    end = checked.take(slice((T - 1) * n, T * n))
    return GradientSearch(
        path=path,
        steps=np.asarray(at),
        predicted=predicted,
        path_fe=path_fe,
        checked=checked,
        best=_fe_best(name, path.reshape(-1, d), checked, target, step=rows, candidate=cand),
        final_best=_fe_best(
            name, path[-1], end, target, step=np.full(n, T - 1), candidate=np.arange(n)
        ),
        initial_index=init,
        initial_fe=labels[order],
        seconds={"gradient": t_opt - t0, "fe_check": time.perf_counter() - t_opt},
    )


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
    rules: str = "paper-text",
    mirror_struts: str = "merged",
) -> Refinement:
    """FE-guided refinement in latent space, past the paper: an elitist evolution strategy
    whose oracle is our FE, not the predictor.

    Each round takes the ``parents`` best FE-checked points so far, draws ``children``
    neighbourhood samples ``z + beta * eps`` around each (Supplementary eq. 11), decodes,
    repairs and homogenizes them, and adds the valid ones to the pool; ``rounds`` rounds at
    each ``beta`` of ``betas`` (coarse to fine; the README says how the schedule was chosen).
    Started from the FE-checked path of :func:`optimize`, it corrects what the predictor gets
    wrong about the decoded trusses (its error grows toward the property extremes, where the
    training data is sparse), at a cost of at most ``len(betas) * rounds * parents *
    children`` FE solves (fewer parents while the pool is smaller than ``parents``).

    Parameters
    ----------
    z : (N, d) latent points already checked, with ``fe`` (N,) their FE objective (NaN:
        invalid, ignored)
    rng : the generator of the neighbourhood samples
    rules, mirror_struts : how the children are judged and labelled
        (:func:`~trussdesign.vae.decode.decode_and_homogenize`); pass the data's
        (:func:`~trussdesign.vae.decode.data_conventions`), as :func:`inverse_design` does
    """
    from tqdm.auto import tqdm

    z, fe = np.atleast_2d(np.asarray(z, float)), np.asarray(fe, float)
    keep = np.isfinite(fe)
    if not keep.any():
        raise ValueError("refine needs at least one valid FE-checked starting point")
    Z, F, born = z[keep], fe[keep], np.zeros(int(keep.sum()), int)
    conv = {"rules": rules, "mirror_struts": mirror_struts}
    history, evaluated, valid = [], 0, 0
    schedule = [b for b in betas for _ in range(rounds)]
    for k, beta in enumerate(tqdm(schedule, desc=f"refine {name}", disable=not progress), 1):
        top = Z[np.argsort(F)[:parents]]
        kids = np.concatenate([neighbourhood(p, beta, children, rng) for p in top])
        f = fe_objective(name, decode_and_homogenize(model, kids, **conv).C, target)
        ok = np.isfinite(f)
        evaluated, valid = evaluated + len(kids), valid + int(ok.sum())
        Z, F = np.concatenate([Z, kids[ok]]), np.concatenate([F, f[ok]])
        born = np.concatenate([born, np.full(int(ok.sum()), k)])
        history.append(float(F.min()))
    i = int(np.argmin(F))
    checked = decode_and_homogenize(model, Z[i], **conv)  # the decoder is deterministic
    best = _fe_best(name, Z[i : i + 1], checked, target, round=born[i : i + 1])
    return Refinement(Z, F, np.asarray(history), evaluated, valid / max(evaluated, 1), best)


@torch.no_grad()
def path_objective(model, scaler, name: str, path, target=None) -> np.ndarray:
    """The predictor's objective along recorded latent paths: ``path`` (T, n, d) -> (T, n),
    through the same decode -> re-encode -> predict loop as the optimization."""
    f = objective(name, target)
    z = torch.as_tensor(np.asarray(path), dtype=torch.float32)
    T, n, d = z.shape
    logits, feats = model.decode(z.reshape(-1, d))
    mu, _ = model.encode(torch.sigmoid(logits), feats)
    return f(scaler_inverse(scaler, model.predict(mu))).numpy().reshape(T, n)


@dataclass
class InverseDesign:
    """The result of :func:`inverse_design`.

    Attributes
    ----------
    objective : the objective's name; ``target`` its 9-vector for ``"match"``
    search : the gradient search with its FE-checked paths
    refinement : the FE-guided refinement, None when not run (or nothing was valid)
    best : the best design by FE overall (refined or gradient), None if nothing was valid
    training_extreme : the training set's extreme of the property (None for ``"match"``),
        computed on the ``n_training`` records the VAE was trained on
    seconds : wall times: ``gradient``, ``fe_check``, ``refine``, ``total``
    conventions : the design rules and FE strut count the designs were judged by
        (``{"rules", "mirror_struts"}``, :func:`~trussdesign.vae.decode.data_conventions`)
    """

    objective: str
    search: GradientSearch
    refinement: Refinement | None
    best: Design | None
    training_extreme: float | None
    n_training: int
    target: np.ndarray | None = None
    seconds: dict = field(default_factory=dict)
    conventions: dict = field(default_factory=lambda: {"rules": "paper-text",
                                                       "mirror_struts": "merged"})  # fmt: skip

    @property
    def property(self) -> str | None:
        """The property optimized (``"E22"`` for ``maximize-E22``), None for ``"match"``."""
        return None if self.objective == "match" else split_objective(self.objective)[0]

    def value(self, design: Design | None) -> float | None:
        """A design's property by FE (its objective for ``"match"``); None for no design."""
        if design is None:
            return None
        if self.objective == "match":
            return float(design.fe)
        return float(to_property(self.objective, design.fe))

    def beyond_percent(self, design: Design | None) -> float | None:
        """How far a design's property lies beyond the training extreme, in percent of the
        extreme (> 0: outside the training data); None without a design, for ``"match"``, or
        where the extreme is 0 (a tiny training set can have min nu21 = 0)."""
        v = self.value(design)
        if v is None or self.training_extreme is None or self.training_extreme == 0:
            return None
        ext, sign = self.training_extreme, split_objective(self.objective)[1]
        return 100 * (ext - v if sign > 0 else v - ext) / abs(ext)

    def summary(self) -> dict:
        """The key numbers as plain JSON values."""
        s = self.search
        out = {
            "objective": self.objective,
            "training_extreme": self.training_extreme,
            "n_training": self.n_training,
            "candidates": int(s.path_fe.shape[1]),
            "valid_candidates": int(np.isfinite(s.fe).sum()),
            "valid_path_points": int(np.isfinite(s.path_fe).sum()),
            "initial_best_fe": float(np.nanmin(s.initial_fe)),
            **{f"{k}_seconds": v for k, v in self.seconds.items()},
            **self.conventions,
        }
        ref = self.refinement
        for key, d in (("gradient_best", s.best), ("final_step_best", s.final_best),
                       ("refined_best", None if ref is None else ref.best),
                       ("best", self.best)):  # fmt: skip
            out[f"{key}_fe"] = self.value(d)
            out[f"{key}_improvement_percent"] = self.beyond_percent(d)
        # the gain by FE over the best training truss the search started from (its stored FE
        # label), in the objective's units: > 0 when the search found a better truss; < 0
        # when no decoded design is as good as that start (decoding loses it)
        best = self.best
        start = out["initial_best_fe"]
        out["start_fe"] = start if self.objective == "match" else float(
            to_property(self.objective, start))  # fmt: skip
        out["gain_over_start"] = (None if best is None
                                  else float(start - best.fe))  # fmt: skip
        # the same against the decoded starting points (iteration 0 of the paths): what the
        # search itself added, where any decoded start is valid
        first = s.path_fe[0][np.isfinite(s.path_fe[0])]
        out["gain_over_decoded_start"] = (None if best is None or not len(first)
                                          else float(first.min() - best.fe))  # fmt: skip
        if s.best is not None:
            out["gradient_best_iteration"] = int(s.steps[s.best.step])
        if ref is not None:
            out["refine_evaluated"] = ref.evaluated
        return out

    def path_checks(self, model, scaler) -> dict:
        """How the predictor's objective along the paths agrees with their FE: the correlation
        over every valid path point (``predictor_fe_correlation``), each candidate's final
        ``[predicted, FE]`` property (``predicted_vs_fe``; FE None where invalid), and the
        conditioning of the best design's stiffness (``best_eigenvalue_ratio``, smallest over
        largest eigenvalue: far from 0, the optimum is no nearly singular artefact). Empty
        when no design is valid."""
        s = self.search
        if s.best is None or self.best is None:
            return {}
        pred = path_objective(model, scaler, self.objective, s.path, self.target)
        ok = np.isfinite(s.path_fe)
        ev = np.linalg.eigvalsh(self.best.C)
        return {
            "predictor_fe_correlation": float(np.corrcoef(pred[ok], s.path_fe[ok])[0, 1]),
            "predicted_vs_fe": [
                [
                    float(to_property(self.objective, p)),
                    None if np.isnan(f) else float(to_property(self.objective, f)),
                ]
                for p, f in zip(s.predicted, s.fe, strict=True)
            ],  # fmt: skip
            "best_eigenvalue_ratio": float(ev[0] / ev[-1]),
        }

    def figure_data(self, model, scaler, C_reference, x_property: str) -> dict | None:
        """The arrays behind one column of Fig. 4a-c (:func:`trussdesign.plot.charts.
        inverse_design_column`), None when no design is valid.

        The path shown is the one that ends best (the paper's reading); ``steps`` (T,), its
        ``predicted`` and ``fe`` property (T,) (FE NaN where invalid), ``fe_best_path`` the FE
        of the path holding the best point when that is another one (else None),
        ``best_step`` / ``best`` / ``refined`` the best point on any path and the refined
        optimum (property units), ``extreme`` the training extreme, ``cloud`` (x, y) of the
        reference stiffnesses ``C_reference`` (n, 6, 6) in the plane (``x_property``, the
        property), ``path`` (x, y) of the shown path's valid points, ``optima`` [(x, y)] of the
        best point and the refined optimum, ``start`` the shown path's decoded first truss
        (None if invalid) and ``predicted_path`` (T, n) the objective on every path.
        """
        s, prop = self.search, self.property
        if s.best is None or prop is None:
            return None
        pred = path_objective(model, scaler, self.objective, s.path, self.target)
        k = (s.final_best or s.best).candidate
        path_C = s.path_C[:, k]
        ok = np.isfinite(path_C).all(axis=(1, 2))
        refined = None if self.refinement is None else self.refinement.best
        optima = [d for d in (s.best, refined) if d is not None]
        return {
            "steps": np.asarray(s.steps),
            "predicted": to_property(self.objective, pred[:, k]),
            "fe": fe_property(prop, path_C),
            "fe_best_path": (None if s.best.candidate == k
                             else fe_property(prop, s.path_C[:, s.best.candidate])),
            "best_step": s.steps[s.best.step],
            "best": self.value(s.best),
            "refined": self.value(refined),
            "extreme": self.training_extreme,
            "cloud": (fe_property(x_property, C_reference), fe_property(prop, C_reference)),
            "path": (fe_property(x_property, path_C[ok]), fe_property(prop, path_C[ok])),
            "optima": [(fe_property(x_property, d.C[None]), fe_property(prop, d.C[None]))
                       for d in optima],
            "start": s.path_trusses(0)[k],
            "predicted_path": pred,
        }  # fmt: skip

    def describe(self) -> str:
        """One readable sentence: the training extreme, the best design by FE of the gradient
        search and of the refinement with their distance beyond the extreme, or that none of
        the decoded designs is valid."""

        def found(label, d):
            if d is None:
                return f"{label}: no valid design"
            pct = self.beyond_percent(d)
            where = "" if pct is None else f" ({pct:+.1f}% beyond the extreme)"
            return f"{label} {self.value(d):.4g}{where}"

        parts = [found("gradient search", self.search.best)]
        if self.refinement is not None:
            parts.append(found("FE-guided refinement", self.refinement.best))
        ext = self.training_extreme
        head = ("" if ext is None else
                f"training extreme {ext + 0.0:.4g} (N = {self.n_training:,}); ")  # fmt: skip
        total = self.seconds.get("total", sum(self.seconds.values()))
        return f"{self.objective}: {head}" + "; ".join(parts) + f"; {total:.1f} s"

    def export(
        self, stem, n: int = 1, relative_density: float = DEFAULT_OPTIONS["relative_density"]
    ) -> dict:
        """Write the best design as ``<stem>.stl`` (``n x n x n`` cells) and ``<stem>.json``
        (the ``trussdesign homogenize`` format, with the strut count it was labelled by, so
        ``trussdesign homogenize`` gives its value back); returns the two paths."""
        if self.best is None:
            raise ValueError(f"{self.objective}: no valid design to export")
        stem = Path(stem)
        stem.parent.mkdir(parents=True, exist_ok=True)
        stl = truss_stl(self.best.truss, stem.with_suffix(".stl"), n=n,
                        relative_density=relative_density)  # fmt: skip
        js = stem.with_suffix(".json")
        opts = {"relative_density": relative_density}
        if self.conventions["mirror_struts"] != "merged":  # the format's default
            opts["mirror_struts"] = self.conventions["mirror_struts"]
        truss_json(self.best.truss, js, **opts)
        return {"stl": stl, "json": js}


def inverse_design(
    model,
    scaler,
    data: dict,
    name: str,
    train_index,
    *,
    n_init: int = 100,
    steps: int = 200,
    lr: float = DEFAULT_LR,
    record_every: int | None = None,
    refine_rounds: int = 15,
    seed: int = 0,
    target=None,
    progress: bool = False,
    rules: str | None = None,
    mirror_struts: str | None = None,
) -> InverseDesign:
    """Latent-space inverse design, FE-verified: :func:`optimize` (the paper's gradient
    search from the ``n_init`` training structures best for the objective), the FE check of
    every recorded path point, :func:`refine` from all of them (``refine_rounds`` rounds per
    radius, neighbourhood samples from ``numpy.random.default_rng(seed)``; 0: the paper's
    method alone) and the best design overall, with the training extreme it is measured
    against (on ``train_index``, the records the VAE was trained on). Every design is judged
    by ``rules`` and labelled with ``mirror_struts``, by default the data's
    (:func:`~trussdesign.vae.decode.data_conventions`), as its training extreme was.
    """
    conv = _conventions(data, rules, mirror_struts)
    t0 = time.perf_counter()
    search = optimize(
        model, scaler, data, name, n_init=n_init, steps=steps, lr=lr, target=target,
        train_index=train_index, record_every=record_every, **conv,
    )  # fmt: skip
    seconds = dict(search.seconds)
    ref, best = None, search.best
    if best is not None and refine_rounds > 0:
        t1 = time.perf_counter()
        d = search.path.shape[-1]
        ref = refine(model, name, search.path.reshape(-1, d), search.path_fe.ravel(),
                     np.random.default_rng(seed), rounds=refine_rounds, target=target,
                     progress=progress, **conv)  # fmt: skip
        seconds["refine"] = time.perf_counter() - t1
        if ref.best.fe < best.fe:
            best = ref.best
    seconds["total"] = time.perf_counter() - t0
    extreme = None if name == "match" else training_extreme(name, data, train_index)
    return InverseDesign(
        objective=name,
        search=search,
        refinement=ref,
        best=best,
        training_extreme=extreme,
        n_training=int(len(train_index)),
        target=None if target is None else np.asarray(target, float),
        seconds=seconds,
        conventions=conv,
    )

"""From latent points to checked designs: decode, repair, validate, homogenize by FE.

Shapes: latent points ``z`` (B, d); adjacency probabilities (B, 378); node features (B, 27).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from scipy.sparse.csgraph import connected_components

from ..core.homogenize import DEFAULT_OPTIONS, homogenize
from ..trusses.generators import DEFAULT_GENERATOR
from ..trusses.octant import MAX_STRUT_LENGTH, Truss

__all__ = [
    "decode",
    "decode_trusses",
    "repair",
    "Decoded",
    "decode_and_homogenize",
    "check_trusses",
    "POST_PROCESS_THRESHOLDS",
    "RULES",
    "rules_for",
    "data_conventions",
    "design_problems",
]

#: adjacency thresholds tried in turn for a decoded point that is not a valid design at 0.5:
#: the paper's "light post-processing step" for a lack of connectivity or a mechanism
#: (main text, latent interpolation), read as adding the decoder's next most likely struts
POST_PROCESS_THRESHOLDS = (0.5, 0.45, 0.4, 0.35, 0.3, 0.25, 0.2, 0.15, 0.1)

#: the design rules a decoded truss is checked and repaired by: name -> (longest strut, or
#: None for no limit; whether crossing struts are allowed). ``"paper-text"``: Supplementary
#: Note 1 (struts up to sqrt(3)/2, none crossing), what every check used so far;
#: ``"authors"``: the authors' generation scripts, which keep neither rule (most of their
#: trusses have a longer strut, many a crossing pair). Both require struts, one connected
#: component, no dangling node, a lattice that spans the cell and no mechanism.
RULES = {"paper-text": (MAX_STRUT_LENGTH, False), "authors": (None, True)}


def rules_for(generator: str) -> str:
    """The :data:`RULES` of the trusses a dataset ``generator`` makes (``"paper"``,
    ``"authors"``, ``"authors-scripts"``; :mod:`trussdesign.trusses.generators`)."""
    if generator == "paper":
        return "paper-text"
    if generator in ("authors", "authors-scripts"):
        return "authors"
    raise ValueError(f"unknown dataset generator {generator!r}")


def data_conventions(data: dict) -> dict:
    """How a dataset's trusses were made and labelled, as keyword arguments of
    :func:`decode_and_homogenize`, :func:`check_trusses` and :func:`repair`-based checks:
    ``{"rules": rules_for(generator), "mirror_struts": ...}`` from the meta of the store at
    ``data["folder"]`` (:func:`~trussdesign.pipelines.trusses.truss_dataset`). Decoded designs
    judged this way are held to the same rules and labelled by the same FE as the data the
    model learnt from. Data without a folder (built in memory) are taken as
    :func:`~trussdesign.trusses.dataset.build_dataset`'s defaults (the paper generator, merged
    struts)."""
    from ..trusses.dataset import dataset_info

    if data.get("folder") is None:
        meta = {}
    else:
        meta = dataset_info(data["folder"])["meta"]
    return {"rules": rules_for(meta.get("generator", DEFAULT_GENERATOR)),
            "mirror_struts": meta.get("mirror_struts", "merged")}  # fmt: skip


def _rules(rules: str) -> tuple:
    if rules not in RULES:
        raise ValueError(f"unknown design rules {rules!r}; expected one of {tuple(RULES)}")
    return RULES[rules]


def design_problems(t: Truss, rules: str = "paper-text") -> list:
    """The design-space violations of truss ``t`` (:meth:`~trussdesign.trusses.octant.Truss.
    problems`) less what ``rules`` (:data:`RULES`) allow; empty when it is a valid design."""
    longest, crossing = _rules(rules)
    found = t.problems(check_crossings=not crossing)
    if longest is None:
        found = [p for p in found if type(p).__name__ != "StrutTooLongError"]
    return found


@torch.no_grad()
def decode(model, z) -> tuple[np.ndarray, np.ndarray]:
    """Latent points (B, d) -> adjacency probabilities (B, 378) and node features (B, 27)."""
    z = torch.as_tensor(z, dtype=torch.float32)
    logits, feats = model.decode(z)
    return torch.sigmoid(logits).numpy(), feats.numpy()


def decode_trusses(model, z, threshold: float = 0.5) -> list[Truss]:
    """Decoded trusses (adjacency thresholded at ``threshold``; diagonal ignored)."""
    p, x = decode(model, z)
    return [Truss.from_vectors(pi, xi, threshold) for pi, xi in zip(p, x, strict=True)]


def repair(t: Truss, rules: str = "paper-text") -> Truss | None:
    """Light post-processing: drop struts longer than the ``rules``' limit (``"paper-text"``:
    sqrt(3)/2, the design space's length limit, broken when decoded offsets stretch a decoded
    strut; :data:`RULES`), then keep the largest connected component and drop dangling struts
    (nodes with fewer than two struts in the mirrored lattice), repeatedly; None if nothing is
    left."""
    longest, _ = _rules(rules)
    A = t.adjacency.astype(np.int8).copy()
    e = t.edges
    if longest is not None:
        L = np.linalg.norm(t.positions[e[:, 1]] - t.positions[e[:, 0]], axis=1)
        long = L > longest
        A[e[long, 0], e[long, 1]] = A[e[long, 1], e[long, 0]] = 0
    for _ in range(30):
        cur = Truss(A, t.offsets)
        used = np.flatnonzero(cur.used)
        if len(used) == 0:
            return None
        _, lab = connected_components(A[np.ix_(used, used)], directed=False)
        big = used[lab == np.bincount(lab).argmax()]
        drop = np.setdiff1d(used, big)
        deg = cur.full_degrees()
        drop = np.union1d(drop, used[deg[used] < 2])
        if len(drop) == 0:
            return cur
        A[drop, :] = 0
        A[:, drop] = 0
    return None


@dataclass
class Decoded:
    """Decoded, repaired and FE-checked latent points (:func:`decode_and_homogenize`).

    Attributes
    ----------
    trusses : list of n repaired trusses, None where invalid
    valid : (n,) bool, valid after repair, spanning the cell and not a mechanism by FE
    C : (n, 6, 6) FE stiffness (units of E_s), NaN where invalid
    radius : (n,) strut radius (octant units), NaN where invalid
    threshold : (n,) the adjacency threshold each valid design was decoded at (0.5 unless
        post-processed, :data:`POST_PROCESS_THRESHOLDS`), NaN where invalid
    """

    trusses: list
    valid: np.ndarray
    C: np.ndarray
    radius: np.ndarray
    threshold: np.ndarray | None = None

    def __post_init__(self):
        if self.threshold is None:
            self.threshold = np.where(self.valid, 0.5, np.nan)

    @property
    def post_processed(self) -> np.ndarray:
        """(n,) bool: valid only at a threshold below 0.5 (the paper's light post-processing)."""
        return self.valid & (self.threshold < 0.5)

    def __len__(self) -> int:
        return len(self.valid)

    def values(self, prop) -> np.ndarray:
        """(n,) ``prop(C)`` of the valid designs (``prop`` maps (m, 6, 6) stiffness to (m,)
        values), NaN where a design is invalid."""
        out = np.full(len(self), np.nan)
        if self.valid.any():
            out[self.valid] = prop(self.C[self.valid])
        return out

    def distinct(self, decimals: int = 3) -> list[int]:
        """Indices of the distinct valid designs, the first of each: the same struts and the
        same offsets to ``decimals`` decimals."""
        first: dict = {}
        for k, t in enumerate(self.trusses):
            if t is not None:
                key = (t.adjacency.tobytes(), np.round(t.offsets, decimals).tobytes())
                first.setdefault(key, k)
        return sorted(first.values())

    def validity_record(self) -> dict:
        """The points' validity before and after the post-processing: ``valid`` (count
        valid at the plain threshold 0.5), ``valid_fraction``, ``post_processed`` (count
        valid only below it), ``valid_fraction_post_processed`` (all valid) and each point's
        ``thresholds`` (None where invalid)."""
        plain = self.valid & ~self.post_processed
        return {
            "valid": int(plain.sum()),
            "valid_fraction": float(plain.mean()),
            "post_processed": int(self.post_processed.sum()),
            "valid_fraction_post_processed": float(self.valid.mean()),
            "thresholds": [None if np.isnan(t) else float(t) for t in self.threshold],
        }

    def path_record(self, values) -> dict:
        """The record of a path through these points: ``roughness``
        (:func:`~trussdesign.vae.latent.path_roughness` of ``values``), the
        :meth:`validity_record` and the ``values`` themselves (None where NaN).

        Parameters
        ----------
        values : (n,) array
            A property at each point, NaN where the design is invalid (:meth:`values`).
        """
        from .latent import path_roughness

        v = np.asarray(values, dtype=float)
        if v.shape != (len(self),):
            raise ValueError(f"values has shape {v.shape}; a path of {len(self)} points "
                             f"needs ({len(self)},)")  # fmt: skip
        return {"roughness": path_roughness(v), **self.validity_record(),
                "values": [None if np.isnan(x) else float(x) for x in v]}  # fmt: skip

    def take(self, index) -> Decoded:
        """The points at ``index`` (a slice or integer array)."""
        idx = np.arange(len(self))[index]
        return Decoded([self.trusses[i] for i in idx], self.valid[idx], self.C[idx],
                       self.radius[idx], self.threshold[idx])  # fmt: skip


def decode_and_homogenize(
    model,
    z,
    relative_density: float = DEFAULT_OPTIONS["relative_density"],
    thresholds=(0.5,),
    rules: str = "paper-text",
    mirror_struts: str = "merged",
) -> Decoded:
    """Decode latent points ``z`` (n, d), repair them (:func:`repair`), keep the valid ones
    that span the cell, and homogenize those by FE; mechanisms count as invalid.

    ``thresholds`` are the adjacency thresholds tried in turn: a point that is not a valid
    design at the first is decoded again at the next (``POST_PROCESS_THRESHOLDS``: the paper's
    light post-processing), and :attr:`Decoded.threshold` says which one each design used.
    ``rules`` (:data:`RULES`) and ``mirror_struts`` (the FE's strut count,
    :func:`~trussdesign.core.homogenize.homogenize`) judge and label the designs; to judge them
    as the model's training data was made, pass the data's (:func:`rules_for` of its generator,
    its ``mirror_struts``).
    """
    z = np.atleast_2d(z)
    thresholds = [float(t) for t in np.atleast_1d(thresholds)]
    if not thresholds or not all(0.0 < t < 1.0 for t in thresholds):
        raise ValueError(f"adjacency thresholds must lie in (0, 1), got {thresholds}")
    kw = {"rules": rules, "mirror_struts": mirror_struts}
    out = _decode_checked(model, z, relative_density, thresholds[0], **kw)
    for t in thresholds[1:]:
        left = np.flatnonzero(~out.valid)
        if len(left) == 0:
            break
        again = _decode_checked(model, z[left], relative_density, t, **kw)
        for k, i in enumerate(left):
            if again.valid[k]:
                out.trusses[i] = again.trusses[k]
        out.valid[left] = again.valid
        out.C[left], out.radius[left] = again.C, again.radius
        out.threshold[left] = again.threshold
    return out


def _decode_checked(model, z, relative_density: float, threshold: float,
                   rules: str = "paper-text",
                   mirror_struts: str = "merged") -> Decoded:  # fmt: skip
    """One pass of :func:`decode_and_homogenize` at one adjacency threshold."""
    decoded = [repair(t, rules) for t in decode_trusses(model, z, threshold)]
    out = check_trusses(decoded, relative_density, rules, mirror_struts)
    out.threshold = np.where(out.valid, threshold, np.nan)
    return out


def check_trusses(
    trusses,
    relative_density: float = DEFAULT_OPTIONS["relative_density"],
    rules: str = "paper-text",
    mirror_struts: str = "merged",
) -> Decoded:
    """The validity and FE stiffness of given trusses (None entries allowed), as
    :func:`decode_and_homogenize` judges decoded ones: valid when the truss has struts, no
    problems (:meth:`~trussdesign.trusses.octant.Truss.problems`, less what ``rules`` allow,
    :data:`RULES`), spans the cell and is no mechanism by FE (with ``mirror_struts``). Repair
    them first (:func:`repair`) where that is meant."""
    fixed = list(trusses)
    ok = np.array([t is not None and t.n_struts > 0 and not design_problems(t, rules)
                   and t.spans_cell() for t in fixed], bool)  # fmt: skip
    C = np.full((len(fixed), 6, 6), np.nan)
    radius = np.full(len(fixed), np.nan)
    if ok.any():
        idx = np.flatnonzero(ok)
        res = homogenize([fixed[i] for i in idx], relative_density, on_mechanism="ignore",
                         mirror_struts=mirror_struts)  # fmt: skip
        C[idx], radius[idx] = res.C, res.radius
        # a mechanism (singular C) is not a design, as in the dataset; spans_cell() already
        # excludes most, this catches the rest
        C[idx[res.mechanism]] = radius[idx[res.mechanism]] = np.nan
        ok[idx[res.mechanism]] = False
    return Decoded([t if v else None for t, v in zip(fixed, ok, strict=True)], ok, C, radius)

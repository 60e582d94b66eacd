"""The JSON structure format shared by the CLI and exporters.

One structure is either an octant truss::

    {"octant": {"nodes": [[x, y, z], ...], "edges": [[i, j], ...]}}

with coordinates in the octant ``[0, 1]^3`` (mirrored into ``[-1, 1]^3``), or a general periodic
lattice::

    {"cell": [[a1x, a1y, a1z], [a2...], [a3...]], "nodes": [[x, y, z], ...],
     "edges": [[i, j, [ox, oy, oz]], ...]}

in Cartesian coordinates, the image offset optional (default ``[0, 0, 0]``). Optional keys:
``relative_density`` (0.15), ``E`` (1), ``nu`` (0.3), ``beam`` (``"timoshenko"`` or
``"euler-bernoulli"``), ``name``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.beams import beam_shear
from ..core.homogenize import DEFAULT_OPTIONS, MIRROR_STRUTS
from ..core.lattice import LatticeError, PeriodicLattice
from .octant import Truss, TrussError, connectivity_problem, trusses_from_positions

__all__ = ["StructureError", "Structure", "parse_structure", "load_structures"]

_GEOMETRY_KEYS = {"octant", "cell", "nodes", "edges"}
_ALLOWED = _GEOMETRY_KEYS | set(DEFAULT_OPTIONS) | {"name", "mirror_struts"}


class StructureError(ValueError):
    """Malformed structure input; the message names the structure and the problem."""


@dataclass
class Structure:
    geometry: Truss | PeriodicLattice
    options: dict
    name: str | None = None


def _array(value, shape_tail, what, dtype=float):
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError):
        raise StructureError(
            f"{what} must be a list of numbers with shape (n, {shape_tail})"
        ) from None
    if arr.ndim != 2 or arr.shape[1] != shape_tail:
        raise StructureError(f"{what} must have shape (n, {shape_tail}), got {arr.shape}")
    return arr


def _options(obj) -> dict:
    """Check a structure's keys and read its FE options (defaults filled in)."""
    if not isinstance(obj, dict):
        raise StructureError(f"expected an object, got {type(obj).__name__}")
    unknown = set(obj) - _ALLOWED
    if unknown:
        raise StructureError(f"unknown key(s) {sorted(unknown)}; allowed: {sorted(_ALLOWED)}")
    options = {**DEFAULT_OPTIONS, "mirror_struts": "merged"}
    for key in options:
        if key in obj:
            options[key] = obj[key]
    if options["mirror_struts"] not in MIRROR_STRUTS:
        raise StructureError(f"mirror_struts must be one of {MIRROR_STRUTS}, got "
                             f"{options['mirror_struts']!r}")  # fmt: skip
    if options["mirror_struts"] != "merged" and "octant" not in obj:
        raise StructureError("mirror_struts 'doubled' is for octant trusses (an explicit cell "
                             "lists its own struts)")  # fmt: skip
    for key in ("relative_density", "E", "nu"):
        if not isinstance(options[key], int | float) or isinstance(options[key], bool):
            raise StructureError(f"{key} must be a number, got {options[key]!r}")
        options[key] = float(options[key])
    if not 0 < options["relative_density"] < 1:
        rho = options["relative_density"]
        raise StructureError(f"relative_density must be in (0, 1), got {rho}")
    if options["E"] <= 0 or not -1 < options["nu"] < 0.5:
        raise StructureError("need E > 0 and -1 < nu < 0.5")
    try:
        beam_shear(options["beam"])
    except ValueError as err:
        raise StructureError(str(err)) from None
    return options


def parse_structure(obj, index: int = 0, check: bool = True) -> Structure:
    """Parse one structure dict; raise :class:`StructureError` naming ``structure <index>``.

    ``check=False`` skips the connectivity check of octant trusses (for callers that check a
    whole batch at once, as :func:`load_structures` does)."""
    where = f"structure {index}"
    try:
        options = _options(obj)
        if "octant" in obj:
            if _GEOMETRY_KEYS - {"octant"} & set(obj):
                raise StructureError("give either 'octant' or 'cell'/'nodes'/'edges', not both")
            oct_ = obj["octant"]
            if not isinstance(oct_, dict) or set(oct_) != {"nodes", "edges"}:
                raise StructureError("'octant' must be an object with keys 'nodes' and 'edges'")
            nodes = _array(oct_["nodes"], 3, "octant nodes")
            edges = _array(oct_["edges"], 2, "octant edges", dtype=float)
            if not np.all(edges == np.round(edges)):
                raise StructureError("octant edges must be integer node indices")
            geometry = Truss.from_positions(nodes, edges.astype(np.int64))
        else:
            missing = {"cell", "nodes", "edges"} - set(obj)
            if missing:
                raise StructureError(
                    f"missing key(s) {sorted(missing)} (or give an 'octant' truss)"
                )
            cell = np.asarray(obj["cell"], dtype=float)
            nodes = _array(obj["nodes"], 3, "nodes")
            pairs, images = [], []
            for k, e in enumerate(obj["edges"]):
                if not isinstance(e, list | tuple) or len(e) not in (2, 3):
                    raise StructureError(f"edge {k} must be [i, j] or [i, j, [ox, oy, oz]]")
                if not all(isinstance(v, int) and not isinstance(v, bool) for v in e[:2]):
                    raise StructureError(f"edge {k}: node indices must be integers")
                im = e[2] if len(e) == 3 else [0, 0, 0]
                if len(im) != 3 or not all(isinstance(v, int) for v in im):
                    raise StructureError(f"edge {k}: image offset must be 3 integers")
                pairs.append(e[:2])
                images.append(im)
            geometry = PeriodicLattice(cell, nodes, pairs, images).canonical()
        if check or not isinstance(geometry, Truss):
            geometry.check_connected()
    except (StructureError, TrussError, LatticeError) as err:
        raise StructureError(f"{where}: {err}") from None
    return Structure(geometry, options, obj.get("name"))


def _octant_lists(obj):
    """The raw ``nodes``, ``edges`` lists of a well-formed octant structure, else None."""
    if "octant" not in obj or (_GEOMETRY_KEYS - {"octant"}) & set(obj):
        return None
    oct_ = obj["octant"]
    if not isinstance(oct_, dict) or set(oct_) != {"nodes", "edges"}:
        return None
    nodes, edges = oct_["nodes"], oct_["edges"]
    if not (isinstance(nodes, list) and isinstance(edges, list) and nodes and edges):
        return None
    return nodes, edges  # shapes and types: checked on the whole batch by np.asarray


def _parse_batch(items) -> list[Structure] | None:
    """The fast path of :func:`load_structures`: octant structures parsed together (one array
    conversion, :func:`~trussdesign.trusses.octant.trusses_from_positions`). None when any
    structure is not a well-formed octant truss; the caller then parses one by one, which
    names the first problem."""
    lists, opts = [], []
    for obj in items:
        try:
            opts.append(_options(obj))
        except StructureError:
            return None
        got = _octant_lists(obj)
        if got is None:
            return None
        lists.append(got)
    try:
        P = np.asarray([v for nodes, _ in lists for v in nodes], dtype=float)
        E = np.asarray([e for _, edges in lists for e in edges], dtype=float)
    except (TypeError, ValueError):
        return None
    if P.ndim != 2 or E.ndim != 2 or P.shape[1] != 3 or E.shape[1] != 2:
        return None  # a ragged or wrong-width list somewhere: parse one by one
    if not np.all(E == np.round(E)):
        return None
    n = np.array([len(nodes) for nodes, _ in lists])
    m = np.array([len(edges) for _, edges in lists])
    try:
        trusses = trusses_from_positions(P, n, E.astype(np.int64), m)
    except TrussError:
        return None
    names = [obj.get("name") for obj in items]
    return [Structure(t, o, nm) for t, o, nm in zip(trusses, opts, names, strict=True)]


def load_structures(path: str | Path) -> list[Structure]:
    """Read a JSON file holding one structure or a list of them.

    Octant trusses are parsed and checked in batches (about 30 us each); any other input, or
    a problem anywhere, falls back to :func:`parse_structure` one by one, so errors name the
    first bad structure exactly as a single parse does."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise StructureError(f"{path}: no such file") from None
    except json.JSONDecodeError as err:
        raise StructureError(f"{path}: malformed JSON ({err})") from None
    items = data if isinstance(data, list) else [data]
    if not items:
        raise StructureError(f"{path}: no structures")
    out = _parse_batch(items)
    if out is None:
        out = [parse_structure(obj, k, check=False) for k, obj in enumerate(items)]
    octants = [k for k, s in enumerate(out) if isinstance(s.geometry, Truss)]
    for start in range(0, len(octants), 4096):  # one vectorized check per block
        block = octants[start : start + 4096]
        found = connectivity_problem([out[k].geometry for k in block])
        if found is not None:
            raise StructureError(f"structure {block[found[0]]}: {found[1]}")
    return out

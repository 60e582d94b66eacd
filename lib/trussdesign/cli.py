"""The ``trussdesign`` command line.

``trussdesign homogenize IN.json [-o OUT.json]``
    Effective stiffness of the structures in IN.json (format: :mod:`trussdesign.structures`).
    OUT.json is a list, one entry per structure: ``C`` (6x6), ``radius``, ``E`` [E1, E2, E3],
    ``G`` [G23, G31, G12], ``nu`` [nu12, nu13, nu23, nu21, nu31, nu32], ``K_V``, ``G_V``,
    ``A_U``, ``mechanism``. Engineering constants are ``null`` for a mechanism (singular C).
    Bad input exits with status 2 and a one-line message naming the structure.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings

import numpy as np

__all__ = ["main", "homogenize_records"]


def homogenize_records(structures) -> list[dict]:
    """Homogenize parsed structures (grouped by options into batched calls) into JSON records."""
    from .elasticity import engineering_constants, universal_anisotropy, voigt_moduli
    from .fem import MechanismWarning, homogenize

    groups: dict[tuple, list[int]] = {}
    for k, s in enumerate(structures):
        groups.setdefault(tuple(sorted(s.options.items())), []).append(k)
    out: list[dict | None] = [None] * len(structures)
    for opts, idx in groups.items():
        o = dict(opts)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", MechanismWarning)
            res = homogenize(
                [structures[k].geometry for k in idx],
                relative_density=o["relative_density"],
                E=o["E"],
                nu=o["nu"],
                beam=o["beam"],
            )
        for pos, k in enumerate(idx):
            C = res.C[pos]
            rec = {"C": C.tolist(), "radius": float(res.radius[pos])}
            if structures[k].name is not None:
                rec = {"name": structures[k].name, **rec}
            mech = bool(res.mechanism[pos])
            if mech:
                rec.update(E=None, G=None, nu=None, A_U=None)
            else:
                ec = engineering_constants(C)
                rec.update(E=ec["E"].tolist(), G=ec["G"].tolist(), nu=ec["nu"].tolist())
                rec["A_U"] = float(universal_anisotropy(C))
            KV, GV = voigt_moduli(C)
            rec.update(K_V=float(KV), G_V=float(GV), mechanism=mech)
            out[k] = rec
    return out


def _cmd_homogenize(args) -> int:
    from .lattice import LatticeError
    from .structures import StructureError, load_structures
    from .truss.octant import TrussError

    try:
        structures = load_structures(args.input)
        records = homogenize_records(structures)
    except (StructureError, TrussError, LatticeError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    text = json.dumps(records, indent=1)
    if args.output:
        from .cache import atomic_write_text

        atomic_write_text(args.output, text + "\n")
    else:
        print(text)
    n_mech = sum(r["mechanism"] for r in records)
    if n_mech:
        print(f"warning: {n_mech} structure(s) are mechanisms", file=sys.stderr)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="trussdesign", description="Truss metamaterial design tools")
    sub = ap.add_subparsers(dest="command", required=True)
    h = sub.add_parser("homogenize", help="effective stiffness of lattices in a JSON file")
    h.add_argument("input", help="JSON file: one structure or a list")
    h.add_argument("-o", "--output", help="write JSON here instead of stdout")
    h.set_defaults(func=_cmd_homogenize)
    args = ap.parse_args(argv)
    np.seterr(all="raise")
    return args.func(args)


if __name__ == "__main__":
    raise SystemExit(main())

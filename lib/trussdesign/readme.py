"""README tables generated from the records, never typed.

``python -m trussdesign.readme [--records DIR] [--bench PATH] [--check]``
    Rewrites the README blocks between ``<!-- NAME:start -->`` and ``<!-- NAME:end -->``
    whose source exists: ``readout-table`` from notebook 07's record at ``default``
    (``build/notebooks/default/07_random_networks.json``), ``loose-places-table`` from the
    same record, ``generator-table`` from notebook 02's record, ``deepdram-table`` from
    notebooks 08 and 09's records, and ``bench-table``
    from ``python -m trussdesign.bench all``'s JSON (``build/bench/all.json``). ``--check``
    only reports whether a block differs (exit 1).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .paths import build_dir, source_root

__all__ = [
    "fill_block",
    "readout_table",
    "loose_places_table",
    "deepdram_table",
    "bench_table",
    "generator_table",
    "main",
]


def fill_block(text: str, name: str, body: str) -> str:
    """``text`` with the block ``<!-- name:start --> ... <!-- name:end -->`` set to ``body``.

    Raises ValueError when the markers are missing."""
    start, end = f"<!-- {name}:start -->", f"<!-- {name}:end -->"
    if start not in text or end not in text:
        raise ValueError(f"README has no block {name!r} ({start} ... {end})")
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    return f"{head}{start}\n{body.strip()}\n{end}{tail}"


def _rng(v, fmt=".2f") -> str:
    return f"({v[0]:{fmt}}, {v[1]:{fmt}})"


def readout_table(rec: dict) -> str:
    """Markdown: the paper's envelopes against each Poisson read-out (notebook 07's record)."""
    from .networks.envelope import PAPER_ENVELOPES, extrapolated_range

    env, ext = rec["envelopes"], rec.get("envelope_extrapolated")
    if ext is None and "envelope_growth" in rec:  # records written before it was recorded
        n = PAPER_ENVELOPES["cells"]["n"]
        ext = {r: extrapolated_range(g, n) for r, g in rec["envelope_growth"].items()}
    readings = [k for k in env["cells"] if k != "published"]
    names = {"paper": "paper's formula, corners counted (default)",
             "paper-free": "paper's formula, free nodes", "two-edge": "two-edge"}  # fmt: skip
    pub = {k: env[k]["published"] for k in ("cells", "tilings")}
    n_c, n_t = env["cells"][readings[0]]["n"], env["tilings"][readings[0]]["n"]
    head = "| | paper | " + " | ".join(names.get(r, r) for r in readings) + " |"
    rows = [head, "|" + "---|" * (len(readings) + 2)]

    def row(label, paper, cells):
        rows.append(f"| {label} | {paper} | " + " | ".join(cells) + " |")

    row("cells: E/E_b range", _rng(pub["cells"]["E"], ".2g"),
        [_rng(env["cells"][r]["E"], ".3g") for r in readings])  # fmt: skip
    row(f"cells: nu range at {n_c:,}", "", [_rng(env["cells"][r]["nu"]) for r in readings])
    if ext:
        row(f"cells: nu range extrapolated to {pub['cells']['n']:.0e}", _rng(pub["cells"]["nu"],
            ".1f"), [_rng(ext[r], ".1f") for r in readings])  # fmt: skip
    row("cells: double-auxetic (both nu < 0)", '"rare"',
        [f"{100 * env['cells'][r]['double_auxetic']:.2f}%" for r in readings])  # fmt: skip
    row("tilings: E/E_b range", _rng(pub["tilings"]["E"], ".2g"),
        [_rng(env["tilings"][r]["E"], ".3g") for r in readings])  # fmt: skip
    published = f"{_rng(pub['tilings']['nu'], '.0f')} at {pub['tilings']['n']:.1e}"
    row(f"tilings: nu range at {n_t:,}", published,
        [_rng(env["tilings"][r]["nu"]) for r in readings])  # fmt: skip
    row("tilings: double-auxetic", "250 per size at (-0.4, -0.4)",
        [f"{100 * env['tilings'][r]['double_auxetic']:.2f}%" for r in readings])  # fmt: skip
    return "\n".join(rows)


def loose_places_table(rec: dict) -> str:
    """Markdown: the same specimens under each reading of the paper's loose places."""
    eff = rec["loose_places"]["effects"]
    rows = ["| specimens | reading | N | E/E_b range | nu range | median abs(dE)/E | "
            "median / max abs(d nu) |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for kind, variants in eff.items():
        for name, e in variants.items():
            rows.append(f"| {kind} | {name} | {e['n']:,} | {_rng(e['E'], '.3f')} | "
                        f"{_rng(e['nu'])} | {100 * e['E_change']:.1f}% | "
                        f"{e['nu_change']:.3f} / {e['nu_change_max']:.2f} |")  # fmt: skip
    return "\n".join(rows)


def deepdram_table(r08: dict, r09: dict) -> str:
    """Markdown: the Deep-DRAM models' test accuracy (notebooks 08 and 09's records)."""

    def r2(v) -> str:
        return ", ".join(f"{x:.3f}" for x in v)

    ft, cv = r08["forward_trainings"], r08["cvae"]
    a, b = ft["all_cells"], ft["balanced"]
    rows = ["| model | our R^2 (E11, E22, nu12, nu21) | paper |", "|---|---|---|"]
    rows.append(f"| unit-cell forward model, all cells ({a['n_train']:,} train) | {r2(a['r2'])} "
                "| > 0.999 moduli, > 0.993 Poisson's ratios |")  # fmt: skip
    rows.append(
        f"| the same trained as in the paper, on the balanced undersample "
        f"({b['n_train']:,} train) | {r2(b['r2'])} | (the paper's 81,569 balanced cells) |"
    )
    rows.append(f"| both on the {ft['common_cells']:,} test cells neither saw: all cells / "
                f"balanced | {r2(a['r2_common'])} / {r2(b['r2_common'])} | |")  # fmt: skip
    rows.append(f"| CVAE, one design per test target / best of 100 | {cv['r2_one_shot']:.2f} / "
                f"{cv['r2_best_of_100']:.2f} (overall) | 0.865 / 0.977 |")  # fmt: skip
    rows.append(f"| forward model vs FE on the CVAE's best designs | {r2(cv['r2_forward_vs_fe'])} "
                "| 0.99, 0.99, 0.98, 0.98 |")  # fmt: skip
    rows.append(f"| size-agnostic model ({r09['n_tilings']:,} tilings + the cells as 1 x 1) | "
                f"{r2(r09['size_agnostic_r2'])} | 0.995 overall |")  # fmt: skip
    fe = r09["fe_check"]
    rows.append(f"| heat maps' accepted best designs, by FE: MSE < 0.1 / within the tolerances "
                f"({fe['n']} checked) | {100 * fe['fe_accepted_fraction']:.0f}% / "
                f"{100 * fe['fe_within_tolerance_fraction']:.1f}% | |")  # fmt: skip
    rows.append(f"| double-auxetic requests (Fig. 2b): best designs double-auxetic by FE | "
                f"{100 * r08['double_auxetic_fraction_fe']:.0f}% | |")  # fmt: skip
    rows.append(f"| requested and generated class agree (Fig. S9) | "
                f"{100 * r08['class_accuracy']:.0f}% | |")  # fmt: skip
    return "\n".join(rows)


def generator_table(rec: dict) -> str:
    """Markdown: the two truss generators against the paper's stated numbers (notebook 02's
    record), with the 965,736-truss builds where the record has them, and each build's wall
    time as its manifest recorded it."""
    from .trusses.population import summary_rows

    names = {"paper": "paper's text", "authors": "authors' scripts"}
    pops, times = {}, []
    big = rec.get("paper_size", {})
    for g in (g for g in names if g in rec["generators"]):  # the paper's text first
        p = rec["generators"][g]
        pops[f"{names[g]}, {p['n']:,}"] = p
        times.append(rec.get("build_seconds", {}).get(g))
    for g in (g for g in names if g in big):
        pops[f"{names[g]}, {big[g]['n']:,}"] = big[g]
        times.append(big[g].get("build_seconds"))
    rows = ["| | " + " | ".join(pops) + " | paper states |", "|---" * (len(pops) + 2) + "|"]
    for label, cells, paper in summary_rows(pops):
        rows.append(f"| {label} | " + " | ".join(cells) + f" | {paper} |")
    cells = ["" if t is None else f"{t / 60:.1f} min" for t in times]
    label = "build wall time, 2 cores (generation + FE labels)"
    rows.append(f"| {label} | " + " | ".join(cells) + " | |")
    return "\n".join(rows)


def bench_table(r: dict) -> str:
    """Markdown: every rate of ``bench all``, quiet and with a busy core."""
    from .bench import all_rows

    rows = ["| what | quiet | one core busy | busy / quiet | unit | paper |",
            "|---|---|---|---|---|---|"]  # fmt: skip
    for label, q, z, ratio, unit, paper in all_rows(r):
        rows.append(f"| {label.strip()} | {q:,.1f} | {z:,.1f} | {ratio:.2f} | {unit} | {paper} |")
    f = r["flops"]
    rows.append(f"| octant FLOP bound ({f['flops_per_truss'] / 1e6:.2f} MFLOP per truss at "
                f"{f['gemm_flops_per_s'] / 1e9:.1f} GFLOP/s) | {f['bound_trusses_per_s']:,.0f} | "
                f"| {100 * f['fraction']:.1f}% reached | trusses/s | |")  # fmt: skip
    for row in r["dataset_scaling"]["rows"]:
        rows.append(f"| dataset shard, library of a {row['N']:,}-truss set ({row['library']:,}) "
                    f"| {row['ms_per_truss']:.2f} | | | ms per truss | |")  # fmt: skip
    return "\n".join(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m trussdesign.readme", description=__doc__)
    ap.add_argument("--records", default=None, help="default: build/notebooks/default")
    ap.add_argument("--bench", default=None, help="default: build/bench/all.json")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    records = Path(args.records) if args.records else build_dir() / "notebooks" / "default"
    bench = Path(args.bench) if args.bench else build_dir() / "bench" / "all.json"
    readme = source_root() / "README.md"
    text = new = readme.read_text()
    rec07 = records / "07_random_networks.json"
    if rec07.is_file():
        r = json.loads(rec07.read_text())
        new = fill_block(new, "readout-table", readout_table(r))
        if "loose_places" in r:
            new = fill_block(new, "loose-places-table", loose_places_table(r))
    r08, r09 = records / "08_deepdram_generative.json", records / "09_deepdram_heatmaps.json"
    if r08.is_file() and r09.is_file():
        table = deepdram_table(json.loads(r08.read_text()), json.loads(r09.read_text()))
        new = fill_block(new, "deepdram-table", table)
    rec02 = records / "02_design_space.json"
    if rec02.is_file() and "generators" in (r02 := json.loads(rec02.read_text())):
        new = fill_block(new, "generator-table", generator_table(r02))
    if bench.is_file():
        new = fill_block(new, "bench-table", bench_table(json.loads(bench.read_text())))
    if args.check:
        print("README up to date" if new == text else "README differs from the records")
        return int(new != text)
    readme.write_text(new)
    print(f"README: {'updated' if new != text else 'unchanged'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

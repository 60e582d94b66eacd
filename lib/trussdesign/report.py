"""The README's results tables, generated from the recorded runs, never typed.

``python -m trussdesign.report [--records DIR] [--bench PATH] [--check] [--floors]``
    Rewrites the README blocks between ``<!-- NAME:start -->`` and ``<!-- NAME:end -->`` from
    the notebooks' records of the latest published ``default`` run (``results/default/``,
    tracked; the notebook runner writes it) and the paper's values in the results ledger
    (:data:`trussdesign.ledger.PAPER`): :data:`TABLES` names each block and the records it
    needs (a block whose records are missing is left as it is). ``bench-table`` comes from
    ``python -m trussdesign.bench all``'s JSON (``results/bench/all.json`` if tracked, else
    ``build/bench/all.json``). ``--check`` only reports whether a block differs (exit 1);
    ``--floors`` checks the ledger's floors at the records' scale and exits 1 naming every
    number below its floor (``make figures`` runs both: ``make report``).
"""

# ruff: noqa: E501  (markdown rows read best one per line)
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import ledger
from . import records as schema
from .networks.features import PEAK_READINGS
from .paths import build_dir, results_dir, source_root
from .presets import preset

__all__ = [
    "TABLES",
    "fill_block",
    "load_records",
    "render",
    "check_floors",
    "notebook_runtimes",
    "run_wall",
    "status_table",
    "comparison_table",
    "verdict",
    "STATUS",
    "Claim",
    "recipe_distance",
    "data_distance",
    "closest_recipe",
    "least_distance_recipe",
    "not_one_run",
    "compare_records",
    "compare_runs",
    "load_ci_timings",
    "vae_table",
    "latent_splits_table",
    "design_table",
    "supp_table3_table",
    "readout_table",
    "loose_places_table",
    "deepdram_table",
    "stress_table",
    "scaling_table",
    "paper_run_table",
    "augmentation_table",
    "floors_table",
    "bench_table",
    "generator_table",
    "recipe_table",
    "recipe_differences_table",
    "extremes_table",
    "designs_study_table",
    "readout_study_table",
    "sizesplit_study_table",
    "cell_count_study_table",
    "adopted_recipe",
    "load_studies",
    "study_records",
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
    """``(lo, hi)`` formatted; "too few to tell" for None."""
    return "too few to tell" if v is None else f"({v[0]:{fmt}}, {v[1]:{fmt}})"


def readout_table(rec: dict) -> str:
    """Markdown: the paper's envelopes against each Poisson read-out (notebook 07's record)."""
    from .networks.envelope import PAPER_ENVELOPES, extrapolated_range

    env, ext = rec["envelopes"], rec.get("envelope_extrapolated")
    if ext is None and "envelope_growth" in rec:  # records written before it was recorded
        n = PAPER_ENVELOPES["cells"]["n"]
        ext = {r: extrapolated_range(g, n) for r, g in rec["envelope_growth"].items()}
    readings = [k for k in env["cells"] if k != "published"]
    names = {"paper": "paper's formula, corners counted (default)",
             "paper-free": "paper's formula, free nodes", "two-edge": "two-edge",
             "two-edge-all": "two-edge, corners counted"}  # fmt: skip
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
    row("tilings: double-auxetic", f"{_v('pahlavani2023.feature_designs')} per size at (-0.4, -0.4)",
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


def _v(key: str):
    return ledger.paper(key).value


def _r2(v) -> str:
    return ", ".join(f"{x:.3f}" for x in v)


def _pct(v, digits=0) -> str:
    return "" if v is None else f"{100 * v:.{digits}f}%"


def _span(v) -> str:
    return f"{min(v):.3f} to {max(v):.3f}"


def _num(v, fmt: str) -> str:
    return "" if v is None else f"{v:{fmt}}"


def _brief(v) -> str:
    """A recorded value for a table cell: long lists as their range."""
    flat = ledger._flat(v) if isinstance(v, (list, tuple)) else [v]
    if len(flat) > 4 and all(isinstance(x, (int, float)) for x in flat):
        return f"{min(flat):.4g} to {max(flat):.4g} ({len(flat)} values)"
    return ledger._short(v)


def deepdram_table(r08: dict, r09: dict) -> str:
    """Markdown: the Deep-DRAM models' test accuracy (notebooks 08 and 09's records) against
    the paper and the trivial baselines of the same run."""
    ft, cv = r08["forward_trainings"], r08["cvae"]
    a, b = ft["all_cells"], ft["balanced"]
    rows = ["| model | our R^2 (E11, E22, nu12, nu21) | trivial baseline, same test set | paper |",
            "|---|---|---|---|"]  # fmt: skip
    mean = (
        "training mean: " + _r2(r08["forward_r2_baseline"]) if "forward_r2_baseline" in r08 else ""
    )
    rows.append(f"| unit-cell forward model, all cells ({a['n_train']:,} train) | {_r2(a['r2'])} "
                f"| {mean} | > {_v('pahlavani2023.forward_r2_moduli')} moduli, > "
                f"{_v('pahlavani2023.forward_r2_poisson')} Poisson's ratios |")  # fmt: skip
    epochs = f", {b['epochs']} epochs" if "epochs" in b else ""
    rows.append(f"| the paper's protocol: the balanced undersample ({b['n_train']:,} train"
                f"{epochs}, 1e-4, ReLU output), on its own test split | {_r2(b['r2'])} | | (the "
                f"paper's {_v('pahlavani2023.balanced_cells'):,} balanced cells) |")  # fmt: skip
    rows.append(f"| both on the {ft['common_cells']:,} test cells neither saw: all cells / "
                f"balanced | {_r2(a['r2_common'])} / {_r2(b['r2_common'])} | | |")  # fmt: skip
    rand = cv.get("r2_best_of_100_random")
    rand = "" if rand is None else f"best of 100 random valid designs: {rand:.2f}"
    rows.append(f"| CVAE, one design per test target / best of 100 (overall) | "
                f"{cv['r2_one_shot']:.2f} / {cv['r2_best_of_100']:.2f} | {rand} | "
                f"{_v('pahlavani2023.cvae_r2_one_shot')} / "
                f"{_v('pahlavani2023.cvae_r2_best_of_100')} |")  # fmt: skip
    pp = r08.get("cvae_paper_protocol")
    if pp:

        def r(x):
            return "none valid" if x is None else f"{x:.2f}"

        rows.append(f"| CVAE by the paper's protocol ({pp['epochs']} epochs on the balanced cells), "
                    f"one design / best of 100; valid, distinct per 100 | {r(pp['r2_one_shot'])} / "
                    f"{r(pp['r2_best_of_100'])}; {_pct(pp['valid_fraction'])}, "
                    f"{pp['distinct_per_target']:.0f} | | |")  # fmt: skip
    fe_paper = ", ".join(str(x) for x in _v("pahlavani2023.forward_vs_fe_r2"))
    rows.append(f"| forward model vs FE on the CVAE's best designs | "
                f"{_r2(cv['r2_forward_vs_fe'])} | | {fe_paper} |")  # fmt: skip
    base = r09.get("size_agnostic_r2_baseline")
    base = "" if base is None else "training mean: " + _r2(base)
    rows.append(f"| size-agnostic model ({r09['n_tilings']:,} tilings + the cells as 1 x 1) | "
                f"{_r2(r09['size_agnostic_r2'])} | {base} | "
                f"{_v('pahlavani2023.size_agnostic_r2_overall')} overall |")  # fmt: skip
    seen = r09.get("size_agnostic_seen_cells_fraction")
    if seen is not None:
        by = r09["size_agnostic_r2_by_cell"]
        rows.append(f"| the same on test tilings whose cell was seen in training ({_pct(seen)}) / "
                    f"never seen | {_r2(by['seen']) if by['seen'] else 'none'} / "
                    f"{_r2(by['unseen']) if by['unseen'] else 'none'} | | |")  # fmt: skip
    ps = r09.get("size_agnostic_paper_split")
    if ps:
        rows.append(f"| size-agnostic model, the paper's split ({ps['cells']:,} cells x "
                    f"{ps['sizes']} sizes, a tenth of the tilings held out; tilings only, "
                    f"{ps['epochs']} epochs at {ps['lr']:g}): per property; overall "
                    f"(variance-weighted / uniform) | {_r2(ps['r2'])}; {ps['r2_overall']:.3f} / "
                    f"{ps['r2_uniform']:.3f} | the same cell at its nearest training size: "
                    f"{_r2(ps['lookup']['r2'])}; {ps['lookup']['r2_overall']:.3f} | "
                    f"{_v('pahlavani2023.size_agnostic_r2_overall')} overall |")  # fmt: skip
    fe = r09["fe_check"]
    rows.append(f"| heat maps' accepted best designs, by FE: MSE < 0.1 / within the tolerances "
                f"({fe['n']} checked) | {_pct(fe['fe_accepted_fraction'])} / "
                f"{_pct(fe['fe_within_tolerance_fraction'], 1)} | | |")  # fmt: skip
    rows.append(f"| double-auxetic requests (Fig. 2b): best designs double-auxetic by FE | "
                f"{_pct(r08['double_auxetic_fraction_fe'])} | | |")  # fmt: skip
    rows.append(f"| requested and generated class agree (Fig. S9) | "
                f"{_pct(r08['class_accuracy'])} | | |")  # fmt: skip
    rows.append(f"| 10^5 CVAE candidates for one target | {r09['generate_1e5_seconds']:.1f} s | | "
                f"{_v('pahlavani2023.generate_1e5_seconds')} s |")  # fmt: skip
    return "\n".join(rows)


def vae_table(r03: dict, r04: dict | None = None) -> str:
    """Markdown: the VAE's test-set accuracy (notebook 03) and prior validity (notebook 04)
    against the paper and the trivial baselines on the same test set."""
    m = r03["test_metrics"]
    n = r03.get("n_test")
    rows = [f"| metric (test set{f', {n:,} trusses' if n else ''}) | ours | trivial baseline, "
            "same test set | paper |", "|---|---|---|---|"]  # fmt: skip
    rows.append(f"| links correct, all pairs | {_pct(m['adjacency_accuracy_all_pairs'], 1)} | "
                f"no strut anywhere: {_pct(m.get('baseline_adjacency_accuracy_all_pairs'), 1)} "
                f"| {_pct(_v('zheng2023.adjacency_accuracy'), 1)} |")  # fmt: skip
    rows.append(f"| links correct, strut pairs (a strut in truth or reconstruction) | "
                f"{_pct(m['adjacency_accuracy_strut_pairs'], 1)} | | not reported |")  # fmt: skip
    rows.append(f"| node-position R^2 (x, y, z) | {_r2(m['r2_positions'])} | | "
                f">= {_v('zheng2023.r2_positions')} |")  # fmt: skip
    base = m.get("baseline_r2_offsets")
    rows.append(f"| free-offset R^2 (x, y, z) | {_r2(m['r2_offsets'])} | "
                f"{'' if base is None else 'training mean: ' + _r2(base)} | not reported |")  # fmt: skip
    base = m.get("baseline_r2_stiffness")
    rows.append(f"| stiffness R^2 (9 components) | {_span(m['r2_stiffness'])} | "
                f"{'' if base is None else 'training mean: ' + _span(base)} | "
                f">= {_v('zheng2023.r2_stiffness_min')} |")  # fmt: skip
    src = r04 if r04 and "validity_raw" in r04 else m
    if "validity_connected" in src:
        rows.append(f"| validity of prior samples, the paper's measure (one connected component) "
                    f"| {_pct(src['validity_connected'])} | | "
                    f"{_pct(_v('zheng2023.validity'), 1)} |")  # fmt: skip
    rows.append(f"| validity of prior samples, every constraint as decoded / after repair | "
                f"{_pct(src['validity_raw'])} / {_pct(src['validity_repaired'])} | | "
                "not reported |")  # fmt: skip
    if "train_seconds" in r03:
        rows.append(f"| training time, 8/32/8 | {r03['train_seconds'] / 60:.1f} min at "
                    f"{r03['samples_per_s']:,.0f} samples/s | | |")  # fmt: skip
    return "\n".join(rows)


def recipe_table(study: dict, adopted: tuple | None = None) -> str:
    """Markdown: the truss VAE's data x recipe study (``python -m trussdesign.studies recipe``)
    against the paper's 8/32/8 row of Supp. Table 2, its validity score and training extremes.
    ``adopted``: the ``(data, recipe)`` the presets use (default: :func:`adopted_recipe`),
    marked."""
    adopted = adopted or adopted_recipe()
    rows = ["| data | recipe | links, all pairs | positions R^2 (mean) | stiffness R^2 (9) | "
            "validity: one component / every constraint / repaired | training max E22 / "
            "min nu21 / max K_V/G_V | designed by FE (median over search seeds, range): max E22 "
            "/ min nu21 / max K_V/G_V | "
            "training | distance to the paper |", "|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    p = _v("zheng2023.table2.8/32/8")
    rows.append(f"| paper (965,736 trusses) | theirs | {p[0]:.3f} | {p[1]:.3f} | {_span(p[2:])} | "
                f"{_pct(_v('zheng2023.validity'), 1)} / not reported / not reported | "
                f"{_v('zheng2023.max_E22')} / {_v('zheng2023.min_nu21')} / "
                f"{_v('zheng2023.max_KV_over_GV'):g} | "
                f"{_v('zheng2023.design.maximize-E22'):.3f} / "
                f"{_v('zheng2023.design.minimize-nu21'):.3f} / "
                f"{_v('zheng2023.design.maximize-KV/GV'):.1f} | 200 epochs | 0 |")  # fmt: skip
    run = study.get("_run", {})
    for r in study["rows"]:
        m, x = r["metrics"], r["extremes"]
        mark = " (adopted)" if (r["data"], r["recipe"]) == tuple(adopted) else ""
        rows.append(f"| {r['data']}{mark} ({r['n_train']:,} training) | {r['recipe']} | "
                    f"{m['adjacency_accuracy_all_pairs']:.3f} | "
                    f"{sum(m['r2_positions']) / 3:.3f} | {_span(m['r2_stiffness'])} | "
                    f"{_pct(m['validity_connected'], 1)} / {_pct(m['validity_raw'], 1)} / "
                    f"{_pct(m['validity_repaired'], 1)} | {x['max_E22']:.3f} / "
                    f"{x['min_nu21']:.3f} / {x['max_KV_over_GV']:.1f} | {_designs(r)} | "
                    f"{r['train_seconds'] / 60:.1f} min | {_pct(recipe_distance(r), 1)} |")  # fmt: skip
    judged = {}
    for r in study["rows"]:  # rows scored before the conventions were recorded used these
        c = r.get("conventions", {"rules": "paper-text", "mirror_struts": "merged"})
        judged.setdefault((c["rules"], c["mirror_struts"]), []).append(r["data"])
    rows.append("\nValidity (every constraint, repaired) and the designs by FE: judged by "
                + "; ".join(f"the `{k[0]}` rules with the {k[1]} strut count "
                            f"({', '.join(dict.fromkeys(v))})" for k, v in judged.items())
                + " (`trussdesign.vae.decode.data_conventions`).")  # fmt: skip
    best, least = closest_recipe(study), least_distance_recipe(study)
    data_d = {r["data"]: data_distance(r) for r in study["rows"]}
    rows.append("Distance: the mean relative deviation from the paper's numbers of the row "
                "(`trussdesign.report.recipe_distance`); least: "
                f"{least[0]} with the {least[1]} recipe. Adopted "
                "(`trussdesign.report.closest_recipe`): the data whose training extremes are "
                "closest to the paper's ("
                + ", ".join(f"{k} {_pct(v, 1)}" for k, v in data_d.items())
                + f"), then its recipe of least distance: {best[0]} with the {best[1]} "
                "recipe.")  # fmt: skip
    if run:
        seeds = study["rows"][0].get("design_seeds") if study["rows"] else None
        searches = f", design searches by seeds {', '.join(map(str, seeds))}" if seeds else ""
        rows.append(f"Scale `{run['scale']}`, seed {run['seed']}{searches}, commit "
                    f"`{run['commit']}`.")  # fmt: skip
    return "\n".join(rows)


def _designs(row: dict) -> str:
    """``E22 / nu21 / KV/GV`` of a recipe-study row's best designs by FE ("none" where no
    valid design; empty without a design run)."""
    if "design" not in row:
        return ""
    fmt = {"maximize-E22": ".3f", "minimize-nu21": ".3f", "maximize-KV/GV": ".1f"}
    by_seed = row.get("design_by_seed")
    if not by_seed:
        vals = [row["design"][t]["best_fe"] for t in fmt]
        return " / ".join("none" if v is None else format(v, f)
                          for v, f in zip(vals, fmt.values(), strict=True))  # fmt: skip

    def span(t, f):  # the median over the search seeds, then the range
        v = sorted(b for b in by_seed[t] if b is not None)
        if not v:
            return "none"
        mid = v[len(v) // 2] if len(v) % 2 else 0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2])
        return f"{mid:{f}}" + (f" ({v[0]:{f}} to {v[-1]:{f}})" if len(v) > 1 else "")

    return " / ".join(span(t, f) for t, f in fmt.items())


def recipe_differences_table() -> str:
    """Markdown: the two VAE recipes row by row, read from the code (``VAEOptions``,
    ``VAEConfig``, the loss constants), so the docs cannot drift from what trains."""
    from .vae.model import VAEConfig
    from .vae.training import (
        AUTHORS_C_WEIGHT,
        AUTHORS_STIFFNESS_WEIGHTS,
        AUTHORS_X_WEIGHT,
        KL_WARMUP,
        LAMBDA_X,
        VAEOptions,
    )

    ours, theirs = VAEConfig(), VAEConfig.authors()
    o = VAEOptions()
    w = ", ".join(f"{v:g}" for v in AUTHORS_STIFFNESS_WEIGHTS)

    def dims(c, name):
        return " -> ".join(str(v) for v in getattr(c, name))

    rows = [
        ("encoders", f"A: 378 -> {dims(ours, 'enc_a')} -> 2 d_A; x: 27 -> {dims(ours, 'enc_x')} -> 2 d_x",
         f"A: 378 -> {dims(theirs, 'enc_a')} -> d_A, then two linear heads (mean, log-variance); "
         f"x likewise through {dims(theirs, 'enc_x')}"),
        ("decoders", f"A: {dims(ours, 'dec_a')} -> 378 logits; x: {dims(ours, 'dec_x')} -> 27, tanh/2",
         f"A: {dims(theirs, 'dec_a')} -> 378 sigmoid; x: {dims(theirs, 'dec_x')} -> 27, sigmoid - 0.5"),
        ("predictor (on the latent mean)", f"d -> {dims(ours, 'predictor')} -> 9, with biases",
         f"d -> d -> {dims(theirs, 'predictor')} -> 9, no biases"),
        ("reparameterization", "z = mu + eps * exp(logvar / 2), one eps per dimension",
         "z = mu + eps * exp(logvar), one eps per truss for every dimension"),
        ("initialization", "torch's default", "Xavier-uniform weights, zero biases"),
        ("adjacency loss", "binary cross entropy of the logits, summed over 378, batch mean",
         "squared error of the sigmoid, plus the squared error of the per-truss strut count, "
         "summed over the batch"),
        ("node-offset loss", f"squared error over the nodes with struts, x {LAMBDA_X:g}",
         f"squared error of all 27 features (zero where a node has no strut), x {AUTHORS_X_WEIGHT:g}"),
        ("stiffness loss", "squared error of the standardized components, batch mean",
         f"squared error of the raw components x {AUTHORS_C_WEIGHT:g}, per component x ({w})"),
        ("KL weight", f"cyclical (4 cycles), zero for the first {KL_WARMUP:.0%} of the epochs",
         "1 throughout (their cyclical schedule is defined but not used)"),
        ("optimizer", "Adam, constant learning rate", "Adam, learning rate halved every tenth "
         "of the epochs (their StepLR(20, 0.5) over 200 epochs)"),
        ("batch, learning rate, epochs", f"the preset's (paper: {o.batch_size}, {o.lr:g}, 200)",
         "the same as ours at each preset"),
        ("split", "fixed per dataset: 2,000 test, 2,000 validation (the paper's test size)",
         "the same split (the authors hold out a random 3%), so both are scored alike"),
        ("model kept", "best validation loss", "best validation loss (theirs: best stiffness "
         "test error, checked every 10 epochs)"),
    ]  # fmt: skip
    out = ["| | ours (`recipe=\"ours\"`) | the authors' code (`recipe=\"authors\"`) |",
           "|---|---|---|"]  # fmt: skip
    out += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    return "\n".join(out)


def designs_study_table(study: dict) -> str:
    """Markdown: Fig. 4's inverse design per search seed (``python -m trussdesign.studies
    designs``): each target's best by FE, its spread over the seeds, the training extreme,
    the read-back through ``trussdesign homogenize`` and the paper's value."""
    paper = {n: _v(f"zheng2023.design.{n}") for n in
             ("maximize-E22", "minimize-nu21", "maximize-KV/GV")}  # fmt: skip
    rows = ["| target | FE-guided rounds per radius (FE solves) | best by FE per seed | mean (min "
            "to max) | beyond the training extreme | smallest / largest eigenvalue of C | read "
            "back by `trussdesign homogenize`: largest difference | paper |",
            "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    budgets = sorted({r.get("refine_rounds") for r in study["rows"]}, key=lambda b: b or 0)
    for name, rounds in ((n, b) for n in paper for b in budgets):
        want = paper[name]
        rs = [r for r in study["rows"] if r["objective"] == name
              and r.get("refine_rounds") == rounds]  # fmt: skip
        got = [r["best"] for r in rs if r["best"] is not None]
        solves = [r["refine_evaluated"] for r in rs if "refine_evaluated" in r]
        budget = ("the preset's" if rounds is None else
                  f"{rounds} ({max(solves):,})" if solves else f"{rounds}")  # fmt: skip
        if not got:
            rows.append(f"| {name} | {budget} | no valid design | | | | | {want:.4g} |")
            continue
        per = ", ".join(f"{r['seed']}: {r['best']:.4g}" for r in rs if r["best"] is not None)
        beyond = ", ".join(f"{r['beyond_percent']:+.0f}%" for r in rs
                           if r.get("beyond_percent") is not None)  # fmt: skip
        ev = min(r.get("best_eigenvalue_ratio", float("nan")) for r in rs)
        back = max(abs(r["read_back"] - r["best"]) for r in rs if "read_back" in r)
        rows.append(f"| {name} | {budget} | {per} | {np.mean(got):.4g} ({min(got):.4g} to "
                    f"{max(got):.4g}) | {beyond} (extreme {rs[0]['training_extreme']:.4g}) | "
                    f"at least {ev:.1e} | {back:.0e} | {want:.4g} |")  # fmt: skip
    run = study.get("_run", {})
    if run:
        budget = ("" if not run.get("refine_rounds") else
                  f", rounds per radius {run['refine_rounds']}")  # fmt: skip
        rows.append(f"\nScale `{run['scale']}`, seeds {run['seeds']}{budget}, commit "
                    f"`{run['commit']}`, {run['seconds'] / 60:.0f} min.")  # fmt: skip
    return "\n".join(rows)


def columns_table(study: dict) -> str:
    """Markdown: the stiffest column trusses along y (:func:`trussdesign.trusses.columns.
    stiffest_columns`) per number of columns, E22 by FE under both strut counts, against the
    paper's max E22 and the designs study's optima (``python -m trussdesign.studies
    designs``), each as a share of ``rho E_s``."""
    from .core.homogenize import DEFAULT_OPTIONS, homogenize
    from .trusses.columns import stiffest_columns

    rho = DEFAULT_OPTIONS["relative_density"]
    found = {}
    for ms in ("merged", "doubled"):
        rows = stiffest_columns(axis=1, mirror_struts=ms)
        C = homogenize([r["truss"] for r in rows], relative_density=rho, mirror_struts=ms,
                       on_mechanism="raise").C  # fmt: skip
        found[ms] = {r["columns"]: (r, float(1 / np.linalg.inv(c)[1, 1]))
                     for r, c in zip(rows, C, strict=True)}  # fmt: skip
    out = ["| columns | merged count: E22 by FE (share of rho), joints in the layer at y = | "
           "doubled count: E22 by FE (share of rho), joints in the layer at y = |",
           "|---|---|---|"]  # fmt: skip
    for n in sorted(set(found["merged"]) | set(found["doubled"])):
        cells = []
        for ms in ("merged", "doubled"):
            r, e = found[ms].get(n, (None, None))
            cells.append("none" if r is None else f"{e:.4g} ({e / rho:.4f}), {r['layer']:g}")
        out.append(f"| {n} | {cells[0]} | {cells[1]} |")
    best = {ms: max(v.items(), key=lambda kv: kv[1][1]) for ms, v in found.items()}
    out.append("\nStiffest: " + "; ".join(f"{ms} count {e:.4g} ({n} columns)"
                                          for ms, (n, (_, e)) in best.items())  # fmt: skip
               + f"; the paper's max E22 by FE (Fig. 4a) {_v('zheng2023.design.maximize-E22'):.4g}"
               f" ({_v('zheng2023.design.maximize-E22') / rho:.4f} of rho), its training data's "
               f"{_v('zheng2023.max_E22'):.4g}.")  # fmt: skip
    run = study.get("_run", {})
    rs = [r for r in study.get("rows", []) if r["objective"] == "maximize-E22"
          and r["best"] is not None]  # fmt: skip
    if rs:
        ms = preset(run.get("scale", "default")).dataset_mirror_struts
        shares = {n: e / rho for n, (_, e) in found[ms].items()}
        top = max(r.get("refine_rounds") or 0 for r in rs)
        seen = []
        for r in sorted((r for r in rs if (r.get("refine_rounds") or 0) == top),
                        key=lambda r: r["seed"]):  # fmt: skip
            v = r["best"]
            same = [n for n, sh in shares.items() if abs(v / rho - sh) < 1e-6]
            what = f" (the {same[0]}-column truss's, to 1e-6)" if same else ""
            seen.append(f"seed {r['seed']}: {v:.4g} = {v / rho:.4f} of rho{what}")
        out.append(f"The designs study's max E22 by FE at its largest budget "
                   f"(`{run.get('scale', 'default')}`, data labelled with the {ms} count): "
                   + ", ".join(seen) + ".")  # fmt: skip
    return "\n".join(out)


def columns_study_table(study: dict) -> str:
    """Markdown: the stiffest column trusses and the training set's stiffest trusses, encoded
    and decoded by the preset's truss VAE (``python -m trussdesign.studies columns``)."""
    out = [
        "| truss | struts | E22 by FE | encoded and decoded: wrong links (of 351 pairs) | "
        "decoded truss a valid design | its E22 by FE |",
        "|---|---|---|---|---|---|",
    ]
    for r in study["columns"]:
        dec = "" if r["decoded_E22"] is None else f"{r['decoded_E22']:.4g}"
        n = r["columns"]
        out.append(
            f"| {n} column{'s' if n > 1 else ''} | {r['struts']} | {r['E22']:.4g} | "
            f"{r['wrong_links']} | {'yes' if r['decoded_valid'] else 'no'} | {dec} |"
        )
    tr = study["training"]
    if tr:
        e = [r["E22"] for r in tr]
        w = [r["wrong_links"] for r in tr]
        d = [r["decoded_E22"] for r in tr if r["decoded_E22"] is not None]
        dec = "" if not d else f"{min(d):.4g} to {max(d):.4g}"
        out.append(
            f"| the {len(tr)} stiffest training trusses | {min(r['struts'] for r in tr)} "
            f"to {max(r['struts'] for r in tr)} | {min(e):.4g} to {max(e):.4g} | "
            f"{min(w)} to {max(w)} (mean {np.mean(w):.1f}) | "
            f"{sum(r['decoded_valid'] for r in tr)} of {len(tr)} | {dec} |"
        )
    conv, run = study.get("conventions", {}), study.get("_run", {})
    if run:
        out.append(
            f"\nScale `{run['scale']}` (the preset's seed-0 model), rules "
            f"`{conv.get('rules')}`, {conv.get('mirror_struts')} strut count, commit "
            f"`{run['commit']}`, {run['seconds']:.0f} s."
        )
    return "\n".join(out)


def extremes_table(study: dict) -> str:
    """Markdown: the dataset's extremes per generator, strut count and seed
    (``python -m trussdesign.studies extremes``) against the paper's stated numbers."""
    rows = ["| generator | struts in mirror planes | seed | trusses | max E22 | min nu21 | "
            "nu21 < -0.4 | max K_V/G_V | E_ii range | crossing struts (sample) | build |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    rows.append(f"| paper | | | {_v('zheng2023.dataset_size'):,} | {_v('zheng2023.max_E22')} | "
                f"{_v('zheng2023.min_nu21')} | | {_v('zheng2023.max_KV_over_GV'):g} | "
                f"{_v('zheng2023.E_min'):.0e} to {_v('zheng2023.E_max'):.0e} | | |")  # fmt: skip
    for r in study["rows"]:
        m = r["summary"]
        cross = m.get("crossing_fraction")
        build = r.get("build_seconds")
        rows.append(f"| {r['generator']} | {r['mirror_struts']} | {r['seed']} | {m['n']:,} | "
                    f"{m['max_E22']:.3f} | {m['min_nu21']:.2f} | {m['nu21_below_-0.4']:,} | "
                    f"{m['max_KV_over_GV']:.1f} | {m['E_min']:.1e} to {m['E_max']:.1e} | "
                    f"{'' if cross is None else _pct(cross, 1)} | "
                    f"{'' if build is None else f'{build / 60:.1f} min'} |")  # fmt: skip
    run = study.get("_run", {})
    if run:
        commits = run.get("commits") or [run["commit"]]
        rows.append(f"\nScale `{run['scale']}`, commit{'s' if len(commits) > 1 else ''} "
                    + ", ".join(f"`{c}`" for c in commits) + ".")  # fmt: skip
    return "\n".join(rows)


def readout_study_table(study: dict) -> str:
    """Markdown: every Poisson read-out at the paper's sizes (``python -m trussdesign.studies
    readout``) against the paper's envelopes and Fig. 7's window."""
    from .networks.envelope import PAPER_ENVELOPES

    names = {
        "paper": "paper's formula, corners counted",
        "paper-free": "paper's formula, free nodes",
        "two-edge": "two-edge",
        "two-edge-all": "two-edge, corners counted",
    }
    readings = list(study["cells"])
    c0, t0 = study["cells"][readings[0]], study["tilings"][readings[0]]
    lo, hi = study["window"][0] - study["window"][1], study["window"][0] + study["window"][1]
    pub = PAPER_ENVELOPES
    rows = ["| | paper | " + " | ".join(names.get(r, r) for r in readings) + " |",
            "|" + "---|" * (len(readings) + 2)]  # fmt: skip

    def line(label, paper, cells):
        rows.append(f"| {label} | {paper} | " + " | ".join(cells) + " |")

    line(f"cells: nu range at {c0['n']:,}", _rng(pub["cells"]["nu"], ".1f"),
         [_rng(study["cells"][r]["nu"]) for r in readings])  # fmt: skip
    line("cells: double-auxetic", '"rare"',
         [f"{100 * study['cells'][r]['double_auxetic']:.2f}%" for r in readings])  # fmt: skip
    line(f"tilings: nu range at {t0['n']:,}", "",
         [_rng(study["tilings"][r]["nu"]) for r in readings])  # fmt: skip
    line(f"tilings: nu range extrapolated to {pub['tilings']['n']:,}",
         _rng(pub["tilings"]["nu"], ".0f"),
         [_rng(study["tilings"][r]["extrapolated"], ".1f") for r in readings])  # fmt: skip
    line("tilings: double-auxetic", "",
         [f"{100 * study['tilings'][r]['double_auxetic']:.2f}%" for r in readings])  # fmt: skip
    line(f"tilings in the Fig. 7 window (both nu in [{lo:.1f}, {hi:.1f}])",
         f"{_v('pahlavani2023.feature_designs')} per size",
         [f"{study['tilings'][r]['window_count']:,}" for r in readings])  # fmt: skip

    def inward(res):  # Fig. 3b's shape: < 1 where the cloud curves inwards between its arms
        q = res.get("quadrants")
        if q is None:
            return "-"
        return " / ".join("-" if q[k]["inward"] is None else f"{q[k]['inward']:.2f}"
                          for k in ("I", "II", "III", "IV"))  # fmt: skip

    if "quadrants" in t0:
        line("tilings: inward, quadrants I / II / III / IV (< 1: curved inwards as a hyperbola)",
             "two hyperbolas", [inward(study["tilings"][r]) for r in readings])  # fmt: skip
    by_flip = dict(study.get("tilings_by_flip", {}))
    if study.get("flip_tilings") == t0["n"]:  # the mirror's own rows are the ones above
        by_flip.pop("mirror", None)
    for flip, res in by_flip.items():
        line(f"tilings, {flip}: nu range at {study['flip_tilings']:,}", "",
             [_rng(res[r]["nu"]) for r in readings])  # fmt: skip
        line(f"tilings, {flip}: extrapolated to {pub['tilings']['n']:,}",
             _rng(pub["tilings"]["nu"], ".0f"),
             [_rng(res[r]["extrapolated"], ".1f") for r in readings])  # fmt: skip
        line(f"tilings, {flip}: double-auxetic / in the Fig. 7 window", "",
             [f"{100 * res[r]['double_auxetic']:.2f}% / {res[r]['window_count']:,}"
              for r in readings])  # fmt: skip
        if "quadrants" in res[readings[0]]:
            line(f"tilings, {flip}: inward, quadrants I / II / III / IV", "",
                 [inward(res[r]) for r in readings])  # fmt: skip
    run = study.get("_run", {})
    if run:
        subset = (
            "the same tilings"
            if study.get("flip_tilings") == t0["n"]
            else f"{study.get('flip_tilings', 0):,} of the same tilings drawn at random"
        )
        conv = ("mirrored" if not by_flip else f"mirrored (the first rows; the rows named by a "
                f"convention: {subset} under `tile(flip=...)`)")  # fmt: skip
        rows.append(f"\nCells: the `{run['scale']}` preset's, {study['balanced']:,} of them "
                    f"balanced; tilings: {conv}, drawn from the balanced cells at the "
                    f"{study['sizes']} even sizes. Commit `{run['commit']}`.")  # fmt: skip
    return "\n".join(rows)


def sizesplit_study_table(study: dict) -> str:
    """Markdown: the size-agnostic model under the paper's split per tiling convention and
    count of cells (``python -m trussdesign.studies sizesplit``): its R^2 beside the
    nearest-size look-up's, where its Poisson error lies over the tilings' widths, and how
    much of the Poisson variance is one cell's size dependence."""
    rows = ["| tiling convention | cells x sizes (train / test tilings) | test R^2 (E11, E22, "
            "nu12, nu21); overall | nearest-size look-up R^2; overall | share of the model's "
            "nu12 / nu21 squared error at width 2 (its share of the tilings) | model's rms nu12 "
            "/ nu21 error at width 2 and at 10+ | variance of nu12 / nu21 within one cell's "
            "sizes | training |", "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    rows.append(f"| paper (Fig. S12) | {_v('pahlavani2023.balanced_cells'):,} x 100 | "
                f"{_v('pahlavani2023.size_agnostic_r2_overall')} | | | | | |")  # fmt: skip
    for r in study["rows"]:
        w = {b["width"]: b for b in r["by_width"]["model"]}
        two = w["2"]
        rms = "; ".join("-" if w[c]["rms"] is None else
                        " / ".join(f"{x:.3f}" for x in w[c]["rms"][2:])
                        for c in ("2", "10+"))  # fmt: skip
        rows.append(
            f"| {r['flip']} | {r['cells']:,} x {r['sizes']} ({r['tilings'][0]:,} / "
            f"{r['tilings'][-1]:,}) | {_r2(r['r2'])}; {r['r2_overall']:.3f} | "
            f"{_r2(r['lookup']['r2'])}; {r['lookup']['r2_overall']:.3f} | "
            f"{_pct(two['sse_share'][2])} / {_pct(two['sse_share'][3])} "
            f"({_pct(two['fraction'])}) | {rms} | "
            f"{_pct(r['within_cell_fraction'][2])} / {_pct(r['within_cell_fraction'][3])} | "
            f"{r['train_seconds'] / 60:.1f} min |"
        )  # fmt: skip
    return "\n".join(rows)


def _cvae_cells(cv: dict) -> str:
    """A CVAE evaluation's table cells: one design / best of 100 (variance-weighted), the same
    uniform, best of 100 by FE, valid fraction; distinct designs per 100."""
    f = {k: "none" if cv[k] is None else f"{cv[k]:.3f}" for k in
         ("r2_one_shot", "r2_best_of_100", "r2_one_shot_uniform", "r2_best_of_100_uniform",
          "r2_target_vs_fe")}  # fmt: skip
    return (
        f"{f['r2_one_shot']} / {f['r2_best_of_100']} | {f['r2_one_shot_uniform']} / "
        f"{f['r2_best_of_100_uniform']} | {f['r2_target_vs_fe']} | "
        f"{_pct(cv['valid_fraction'])}; {cv['distinct_per_target']:.0f}"
    )


def protocol_study_table(study: dict) -> str:
    """Markdown: Deep-DRAM's unit-cell models by the paper's protocol and by our recipe at the
    preset's size (``python -m trussdesign.studies protocol``) against the paper's numbers."""
    names = {"paper": "the paper's protocol (1e-4, ReLU output, no symmetry images)",
             "ours": "our recipe (1e-3, linear output, symmetry images)"}  # fmt: skip
    rows = ["| forward model, trained on the balanced cells | train / epochs (best) | test R^2 "
            "(E11, E22, nu12, nu21) | overall: variance-weighted / uniform / flattened on "
            "scaled targets | R^2 on its training split | R^2 on cells of the natural "
            "distribution | training |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    rows.append(f"| paper | {_v('pahlavani2023.balanced_cells'):,} balanced cells, 200 epochs | "
                f"> {_v('pahlavani2023.forward_r2_moduli')} moduli, > "
                f"{_v('pahlavani2023.forward_r2_poisson')} Poisson's ratios | "
                f"{_v('pahlavani2023.forward_r2_overall')} (undefined) | | | |")  # fmt: skip
    for name, r in study["forward"].items():
        label = names.get(r.get("recipe", name), name)
        label += ", continued" if name.endswith("-long") else ""
        rows.append(f"| {label} | {r['n_train']:,} / {r['epochs']} "
                    f"({r['best_epoch']}) | {_r2(r['r2'])} | {r['r2_overall']:.3f} / "
                    f"{r['r2_uniform']:.3f} / {r['r2_flattened']:.3f} | {_r2(r['train_r2'])} | "
                    f"{_r2(r['natural_r2'])} | {r['train_seconds'] / 60:.0f} min |")  # fmt: skip
    cvs = [(k, study[k]) for k in ("cvae", "cvae_ours_forward") if study.get(k)]
    if cvs:
        rows += ["", "| CVAE by the paper's protocol (the balanced cells, 1e-4, eq. 5's unit "
                 "weights), paired with | train / epochs | one design per target / best of 100 "
                 "(overall R^2 by its forward model) | uniform | best of 100 by FE | valid; "
                 "distinct per 100 | training |", "|---|---|---|---|---|---|---|"]  # fmt: skip
        rows.append(f"| paper | | {_v('pahlavani2023.cvae_r2_one_shot')} / "
                    f"{_v('pahlavani2023.cvae_r2_best_of_100')} | | | | |")  # fmt: skip
    for _, cv in cvs:
        which = "the paper's protocol" if cv.get("forward", "paper") == "paper" else "our recipe"
        rows.append(f"| the forward model of {which} ({cv['targets']:,} balanced test "
                    f"targets) | {cv['n_train']:,} / {cv['epochs']} | {_cvae_cells(cv)} | "
                    f"{cv['train_seconds'] / 60:.0f} min |")  # fmt: skip
    rows += _pool_footer(study, " (a tenth held out for test, as the paper)",
                         "outside the balanced set")  # fmt: skip
    return "\n".join(rows)


def _pool_footer(study: dict, balanced: str, natural: str) -> list[str]:
    """The closing line of a table of a Deep-DRAM study on the preset's pool of cells: the
    pool, its balanced cells (with ``balanced`` said of them), the natural-distribution
    cells (``natural``: where in the pool they are), the commit and the wall time; none
    without ``_run``."""
    run = study.get("_run", {})
    if not run:
        return []
    return [f"\nCells: the `{run['scale']}` preset's pool of {study['pool']:,}, of them "
            f"{study['balanced']:,} balanced{balanced}; natural distribution: "
            f"{study['natural_cells']:,} cells of the pool {natural}. Commit "
            f"`{run['commit']}`, {run['seconds'] / 60:.0f} min on 2 cores."]  # fmt: skip


def metrics_study_table(study: dict, protocol: dict | None = None) -> str:
    """Markdown: which readings of Deep-DRAM's overall R^2 and MSE admit the pairs the paper
    states (``python -m trussdesign.studies metrics``), and, given the protocol study's record,
    our forward models' MSE in the units the readings leave (MinMax-scaled by the study's
    ranges, the mean over the four properties) beside the paper's."""
    from .deepdram.analysis import PAPER_METRIC_PAIRS

    heads = []
    for name, kr, km, kcols in PAPER_METRIC_PAIRS:
        cols = ""
        if kcols is not None:
            cols = "; per property > " + " / > ".join(f"{_v(k)}" for k in dict.fromkeys(kcols))
        heads.append(f"{name} (paper: R^2 {_v(kr)}, MSE {_v(km):.1e}{cols})")
    rows = [
        "| R^2 reading | MSE units | MSE / (1 - R^2) on these targets | "
        + " | ".join(heads)
        + " | admits all |",
        "|---|---|---|" + "---|" * len(heads) + "---|",
    ]
    for r in study["rows"]:
        cells = [f"{c['ratio'][0]:.3g}-{c['ratio'][1]:.3g}: {'yes' if c['consistent'] else 'no'}"
                 for c in r["pairs"]]  # fmt: skip
        lo, hi = r["bounds"]
        span = f"{lo:.3g}" if abs(hi - lo) <= 1e-9 * hi else f"{lo:.3g}-{hi:.3g}"
        rows.append(f"| {r['r2']} | {r['mse']} | {span} | " + " | ".join(cells)
                    + f" | {'**yes**' if r['consistent'] else 'no'} |")  # fmt: skip
    run = study.get("_run", {})
    rows.append(f"\nTargets: the `{run.get('scale', '?')}` preset's {study['n']:,} balanced unit "
                f"cells (of {study['pool']:,}); variance of E11, E22, nu12, nu21: raw "
                f"{', '.join(f'{v:.3g}' for v in study['variance'])}, MinMax-scaled "
                f"{', '.join(f'{v:.3g}' for v in study['variance_scaled'])}. Admitting every "
                f"pair: {'; '.join(f'`{c}`' for c in study['consistent']) or 'no reading'}. "
                f"Commit `{run.get('commit', '?')}`.")  # fmt: skip
    if protocol and protocol.get("forward"):
        r = np.asarray(study["data_range"], float)
        rows += ["", "| forward model at the paper's size (study `protocol`) | test MSE, "
                 "MinMax-scaled, mean of the four | per property (E11, E22, nu12, nu21) |",
                 "|---|---|---|"]  # fmt: skip
        rows.append(f"| paper | {_v('pahlavani2023.forward_mse_overall'):.1e} | |")
        names = {"paper": "the paper's protocol", "ours": "our recipe"}
        for name, f in protocol["forward"].items():
            label = names.get(f.get("recipe", name), name) + (
                ", continued" if name.endswith("-long") else ""
            )
            m = np.asarray(f["mse"], float) / r**2
            rows.append(f"| {label} | {m.mean():.1e} | {', '.join(f'{x:.1e}' for x in m)} |")
    return "\n".join(rows)


def cvae_loss_study_table(study: dict) -> str:
    """Markdown: the CVAE of the paper's protocol under readings of eq. 5 (``python -m
    trussdesign.studies cvaeloss``) against the paper's one design and best of 100."""
    rows = ["| eq. 5's terms, per record | property weight | one design per target / best of "
            "100 (overall R^2 by its forward model) | uniform | best of 100 by FE | valid; "
            "distinct per 100 | last epoch (validation): reconstruction, KL, property | "
            "training |", "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    rows.append(f"| paper (eq. 5: unit weights) | 1 | {_v('pahlavani2023.cvae_r2_one_shot')} / "
                f"{_v('pahlavani2023.cvae_r2_best_of_100')} | | | | | |")  # fmt: skip
    for r in study["rows"]:
        how = "summed" if r["reduction"] == "sum" else "averaged"
        rows.append(f"| {how} | {r['lambda_prop']:g} | {_cvae_cells(r)} | "
                    f"{r['recon']:.3g}, {r['kl']:.3g}, {r['property']:.3g} | "
                    f"{r['train_seconds'] / 60:.1f} min |")  # fmt: skip
    run = study.get("_run", {})
    if run:
        rows.append(f"\nThe `{run['scale']}` preset's {study['balanced']:,} balanced cells (a "
                    f"tenth held out for test), {study['rows'][0]['epochs']} epochs at 1e-4; "
                    "forward model of the paper's protocol, R^2 "
                    f"{_r2(study['forward']['r2'])}. Commit `{run['commit']}`.")  # fmt: skip
    return "\n".join(rows)


def cell_count_study_table(study: dict) -> str:
    """Markdown: our forward model against the count of cells it trains on (``python -m
    trussdesign.studies cells``): test R^2 per training set, then each property's power law
    and the cells it predicts for the paper's R^2."""
    rows = ["| training cells (x the balanced training split) | train / epochs (best) | test "
            "R^2 (E11, E22, nu12, nu21) | overall: variance-weighted / uniform | R^2 on cells "
            "of the natural distribution | training |", "|---|---|---|---|---|---|"]  # fmt: skip
    rows.append(f"| paper: {_v('pahlavani2023.balanced_cells'):,} balanced cells | 200 epochs | "
                f"> {_v('pahlavani2023.forward_r2_moduli')} moduli, > "
                f"{_v('pahlavani2023.forward_r2_poisson')} Poisson's ratios | | | |")  # fmt: skip
    for r in study["rows"]:
        what = {-1: "a subset of it", 0: "the balanced training split",
                1: "the paper's undersampling at a larger target"}[int(np.sign(r["factor"] - 1))]  # fmt: skip
        if r["factor"] > 1 and r.get("budget") == "epochs":
            what += ", for the paper's epochs"
        rows.append(f"| {what} (x{r['factor']:g}) | {r['n_train']:,} / {r['epochs']} "
                    f"({r['best_epoch']}) | {_r2(r['r2'])} | {r['r2_overall']:.3f} / "
                    f"{r['r2_uniform']:.3f} | {_r2(r['natural_r2'])} | "
                    f"{r['train_seconds'] / 60:.1f} min |")  # fmt: skip
    if study.get("fits"):
        rows += ["", "| property | error 1 - R^2 ~ a N^-b: b (fit R^2 in log-log) | paper's R^2 "
                 "| cells N that the fit predicts for it (decades beyond the largest set) |",
                 "|---|---|---|---|"]  # fmt: skip
        for name, f in study["fits"].items():
            need = ("never (the error does not fall)" if f["n_for_paper"] is None else
                    f"{f['n_for_paper']:,.0f} ({f['decades']:.1f})")  # fmt: skip
            rows.append(f"| {name} | {f['b']:.2f} ({f['r2_log']:.2f}) | {f['paper']} | "
                        f"{need} |")  # fmt: skip
    rows += _pool_footer(study, ", every training scored on their one test split",
                         "in no training set")  # fmt: skip
    return "\n".join(rows)


def data_distance(row: dict) -> float:
    """How far a recipe-study row's training data is from the paper's: the mean relative
    deviation of its training extremes (max E22, min nu21, max K_V/G_V), the numbers the paper
    gives for its data rather than for its model (the same for every recipe on one data)."""
    x = row["extremes"]
    ks = ("max_E22", "min_nu21", "max_KV_over_GV")
    return float(sum(abs(x[k] - _v(f"zheng2023.{k}")) / abs(_v(f"zheng2023.{k}"))
                     for k in ks) / len(ks))  # fmt: skip


def recipe_distance(row: dict) -> float:
    """How far a recipe-study row is from the paper: the mean relative deviation
    ``|ours - paper| / |paper|`` over every number the paper gives for its model, data and
    designs: links (all pairs), positions R^2 (mean of x, y, z), the nine stiffness R^2 (each
    against its own), validity (the paper's measure), the training extremes (max E22,
    min nu21, max K_V/G_V) and, where the row has them, the three designs by FE (each the mean
    deviation over the row's search seeds, ``design_by_seed``; a search without a valid design
    scores 1). :func:`closest_recipe` chooses the data by :func:`data_distance` first."""
    p = _v("zheng2023.table2.8/32/8")
    m, x = row["metrics"], row["extremes"]
    pairs = [(m["adjacency_accuracy_all_pairs"], p[0]), (sum(m["r2_positions"]) / 3, p[1])]
    pairs += list(zip(m["r2_stiffness"], p[2:], strict=True))
    pairs += [(m["validity_connected"], _v("zheng2023.validity"))]
    pairs += [(x[k], _v(f"zheng2023.{k}")) for k in ("max_E22", "min_nu21", "max_KV_over_GV")]
    dev = [abs(a - b) / abs(b) for a, b in pairs]
    by_seed = row.get("design_by_seed") or {
        t: [b["best_fe"]] for t, b in (row.get("design") or {}).items()}  # fmt: skip
    for target, bests in by_seed.items():
        paper = _v(f"zheng2023.design.{target}")
        d = [1.0 if b is None else abs(b - paper) / abs(paper) for b in bests]
        dev.append(sum(d) / len(d))
    return float(sum(dev) / len(dev))


def closest_recipe(study: dict) -> tuple:
    """``(data, recipe)`` the presets adopt from a recipe study: the data of least
    :func:`data_distance` (which data set reproduces the paper's is a question of the data's
    own numbers, not of 12 model scores), then, on that data, the recipe of least
    :func:`recipe_distance` (its model scores and designs; its extremes are the data's)."""
    data = min(study["rows"], key=data_distance)["data"]
    best = min((r for r in study["rows"] if r["data"] == data), key=recipe_distance)
    return best["data"], best["recipe"]


def least_distance_recipe(study: dict) -> tuple:
    """``(data, recipe)`` of the study row of least :func:`recipe_distance` over all rows (one
    number for data, model and designs together), shown beside :func:`closest_recipe`."""
    best = min(study["rows"], key=recipe_distance)
    return best["data"], best["recipe"]


def adopted_recipe(scale: str = "default") -> tuple:
    """``(data, recipe)`` of the recipe study that the preset of ``scale`` trains its VAE on."""
    P = preset(scale)
    data = "authors, doubled" if P.dataset_generator == "authors" else "paper-text, merged"
    return data, P.vae_recipe


def load_studies(folder: str | Path | None = None) -> dict:
    """``{name: record}`` of the published studies (``results/studies/*.json``)."""
    folder = Path(folder) if folder else results_dir("studies")
    return {p.stem: json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))}


def _study_flip_range(r: dict):
    """The readout study's extrapolated tiling range under the package's convention
    (:data:`~trussdesign.networks.network.FLIP`) and the paper's read-out; None when the study
    did not tile by it."""
    from .networks.network import FLIP

    res = r.get("tilings_by_flip", {}).get(FLIP)
    return None if res is None else res["paper"]["extrapolated"]


def _study_designs_best(target: str):
    """The designs study's best property by FE for ``target`` over its search seeds at its
    largest FE-guided budget (rounds per radius); None without a valid design."""
    from .vae.inverse import split_objective

    def get(r: dict):
        rows = [x for x in (r or {}).get("rows", []) if x["objective"] == target]
        top = max((x.get("refine_rounds") or 0 for x in rows), default=None)
        got = [x["best"] for x in rows if (x.get("refine_rounds") or 0) == top
               and x["best"] is not None]  # fmt: skip
        if not got:
            return None
        return (min if split_objective(target)[1] > 0 else max)(got)

    return get


def _study_sizesplit_best(r: dict):
    """The sizesplit study's overall R^2 at its largest count of cells under the package's
    tiling convention (:data:`~trussdesign.networks.network.FLIP`); None without such a row."""
    from .networks.network import FLIP

    rows = [x for x in (r or {}).get("rows", []) if x["flip"] == FLIP]
    return max(rows, key=lambda x: x["cells"])["r2_overall"] if rows else None


def study_records(studies: dict, scale: str = "default") -> dict:
    """The published studies at ``scale`` as floor records: ``{"study:<name>": record}`` (the
    ledger's floors and the status table's claims name a study so,
    :data:`trussdesign.ledger.FLOORS`); a study published only at ``paper`` size stands in
    where there is none at ``scale`` (its record's own scale selects its floors), and every
    study published at ``paper`` is also ``"study:<name>@paper"``."""
    tail = f"-{scale}"
    out = {f"study:{k[: -len(tail)]}": v for k, v in studies.items() if k.endswith(tail)}
    for k, v in studies.items():  # a study run only at the paper's size stands for itself
        if k.endswith("-paper") and f"study:{k[: -len('-paper')]}" not in out:
            out[f"study:{k[: -len('-paper')]}"] = v
        if k.endswith("-paper"):  # and every paper-size study under its own name
            out[f"study:{k[: -len('-paper')]}@paper"] = v
    if "study:recipe" in out:  # its adopted row: the one the presets train now
        rec = out["study:recipe"]
        rows = [r for r in rec["rows"] if (r["data"], r["recipe"]) == adopted_recipe(scale)]
        out["study:recipe"] = {**rec, "adopted": rows[0]} if rows else rec
    if "study:designs" in out:  # each target's best over the seeds at the largest budget
        rec = out["study:designs"]
        best = {t: _study_designs_best(t)(rec) for t in
                ("maximize-E22", "minimize-nu21", "maximize-KV/GV")}  # fmt: skip
        out["study:designs"] = {**rec, "best_at_largest_budget": best}
    for name in [k for k in out if k.split("@")[0] == "study:cells"]:
        out[name] = _cells_extremes(out[name])
    return out


def _cells_extremes(rec: dict) -> dict:
    """The cells study's record with ``smallest`` (its smallest training set) and
    ``largest_full`` (its largest set trained for the paper's epochs), the rows that the
    status table and the floors read."""
    rows = sorted(rec["rows"], key=lambda r: r["n_train"])
    full = [r for r in rows if r.get("budget", "epochs") == "epochs"]
    return {**rec, "smallest": rows[0] if rows else None,
            "largest_full": full[-1] if full else None}  # fmt: skip


def latent_splits_table(r03: dict) -> str:
    """Markdown: Supplementary Table 2 (the latent splits) against ours (notebook 03)."""
    splits = r03["latent_splits"]
    rows = ["| topology / shared / geometry | links, all pairs: ours / paper | positions R^2 "
            "(mean of x, y, z): ours / paper | stiffness R^2, 9 components: ours / paper | "
            "strut pairs, ours | free offsets R^2, ours |", "|---|---|---|---|---|---|"]  # fmt: skip
    for name in ("20/8/20", "16/16/16", "8/32/8", "4/40/4"):
        p = _v(f"zheng2023.table2.{name}")
        m = splits.get(name)
        if m is None:
            rows.append(f"| {name} | not trained / {p[0]:.3f} | / {p[1]:.3f} | / "
                        f"{_span(p[2:])} | | |")  # fmt: skip
            continue
        pos = sum(m["r2_positions"]) / 3
        rows.append(f"| {name} | {m['adjacency_accuracy_all_pairs']:.3f} / {p[0]:.3f} | "
                    f"{pos:.3f} / {p[1]:.3f} | {_span(m['r2_stiffness'])} / {_span(p[2:])} | "
                    f"{_pct(m['adjacency_accuracy_strut_pairs'], 1)} | "
                    f"{_span(m['r2_offsets'])} |")  # fmt: skip
    return "\n".join(rows) + _ablation_note(r03)


def _ablation_note(r03: dict) -> str:
    """The training length of notebook 03's ablations, below their tables."""
    if "ablation_epochs" not in r03:
        return ""
    return (
        f"\n\nOurs: each row trained for {r03['ablation_epochs']} epochs at this scale "
        "(the 8/32/8 row as long as the others); the paper's: "
        f"{_v('zheng2023.epochs')} epochs on {_v('zheng2023.dataset_size'):,} trusses."
    )


def supp_table3_table(r03: dict) -> str:
    """Markdown: Supplementary Table 3 (notebook 03): node-position and stiffness R^2 at
    reconstruction weights 1 and 5, ours beside the paper's."""
    rows = ["| lambda_recon | positions R^2 (x, y, z): ours / paper | stiffness R^2, 9 "
            "components: ours / paper | free offsets R^2, ours |", "|---|---|---|---|"]  # fmt: skip
    if "supp_table3" not in r03:  # a record of a run before notebook 03 trained it
        return "\n".join([*rows, "| not in the record: rerun notebook 03 | | | |"])
    for w, m in r03["supp_table3"].items():
        p = _v(f"zheng2023.table3.{w}")
        rows.append(f"| {w} | {_r2(m['r2_positions'])} / {_r2(p[:3])} | "
                    f"{_span(m['r2_stiffness'])} / {_span(p[3:])} | {_r2(m['r2_offsets'])} |")  # fmt: skip
    return "\n".join(rows) + _ablation_note(r03)


def design_table(r06: dict) -> str:
    """Markdown: the inverse design of Fig. 4 (notebook 06) against the paper."""
    d = r06["designs"]
    ext = {"maximize-E22": "max_E22", "minimize-nu21": "min_nu21",
           "maximize-KV/GV": "max_KV_over_GV"}  # fmt: skip
    first = next(iter(d.values()))
    rows = [f"| target | training extreme (N = {first['n_training']:,}) | end of the paths "
            "(paper's reading) | best on any path | after FE-guided refinement | predictor vs FE "
            "along the paths, r | optimum's smallest / largest stiffness eigenvalue | paper: "
            "training extreme -> design |", "|---|---|---|---|---|---|---|---|"]  # fmt: skip

    def cell(v, pct):
        if v is None:
            return "no valid design"
        return f"{v:.3g}" + ("" if pct is None else f" ({pct:+.1f}%)")

    for name, e in d.items():
        pe, pd = _v(f"zheng2023.{ext[name]}"), _v(f"zheng2023.design.{name}")
        sign = 1 if name.startswith("maximize") else -1
        paper_pct = 100 * sign * (pd - pe) / abs(pe)
        rows.append(
            f"| {name} | {e['training_extreme']:.3g} | "
            f"{cell(e['final_step_best_fe'], e['final_step_best_improvement_percent'])} | "
            f"{cell(e['gradient_best_fe'], e['gradient_best_improvement_percent'])} | "
            f"{cell(e['refined_best_fe'], e['refined_best_improvement_percent'])} | "
            f"{_num(e.get('predictor_fe_correlation'), '.2f')} | "
            f"{_num(e.get('best_eigenvalue_ratio'), '.1e')} | "
            f"{pe:.4g} -> {pd:.4g} ({paper_pct:+.1f}%) |"
        )
    return "\n".join(rows)


def peak_reading_distances(r10: dict) -> dict:
    """How far each reading of the paper's Fig. 6 "difference"
    (:data:`~trussdesign.networks.features.PEAK_READINGS`) lies from the paper's three
    numbers: reading -> mean over the groups of ``|ln(ours / paper)|`` (0: all three equal;
    0.1: about 10% off on average), nearest first. Only readings recorded for every group."""
    paper = _v("pahlavani2023.peak_stress_difference_percent")
    groups = r10["stress"]
    if len(groups) != len(paper):
        raise ValueError(f"the paper has {len(paper)} Fig. 6 groups, the record {len(groups)}")
    out = {}
    for name in PEAK_READINGS:
        ours = [g.get("readings", {}).get(name) for g in groups]
        if all(v is not None and v > 0 for v in ours):
            out[name] = float(np.mean([abs(np.log(o / p)) for o, p in zip(ours, paper)]))  # noqa: B905
    return dict(sorted(out.items(), key=lambda kv: kv[1]))


def _group_order(values, sizes) -> str:
    return " > ".join(f"{sizes[k][0]} x {sizes[k][1]}" for k in np.argsort(values)[::-1])


def stress_table(r10: dict) -> str:
    """Markdown: peak-stress filtering (Fig. 6) and the double-auxetic designs behind the
    probability maps (Fig. 7), notebook 10, against the paper."""
    paper = _v("pahlavani2023.peak_stress_difference_percent")
    rows = ["| study | ours | paper |", "|---|---|---|"]
    for g, p in zip(r10["stress"], paper):  # noqa: B905 (the paper's three groups)
        D1, D2 = g["size"]
        cand = f" of {g['candidates']:,} candidates" if "candidates" in g else ""
        readings = g.get("readings", {})  # the package's reading first, then the others
        other = "".join(f"; {k}: {readings[k]:.0f}%" for k in list(PEAK_READINGS)[1:]
                        if k in readings)  # fmt: skip
        rows.append(f"| Fig. 6, {D1} x {D2}: peak von Mises difference at similar MSE "
                    f"({g['analysed']} of {g['accepted']} accepted designs{cand} analysed; FE: "
                    f"{g.get('fe_accepted', '?')} with MSE < 0.1, {g['fe_within_tolerance']} "
                    f"within the tolerances) | {g['difference_percent']:.0f}%{other} | "
                    f"{p:.0f}% |")  # fmt: skip
    distances = peak_reading_distances(r10) if len(r10["stress"]) == len(paper) else {}
    if distances:
        sizes = [g["size"] for g in r10["stress"]]
        near = "; ".join(f"{k}: {v:.2f}" for k, v in distances.items())
        ours = _group_order([g["difference_percent"] for g in r10["stress"]], sizes)
        rows.append(f"| Fig. 6: each reading against the paper's three numbers, mean "
                    f"\\|ln(ours / paper)\\| (nearest first); the groups ranked by the "
                    f"package's reading | {near}; {ours} | {_group_order(paper, sizes)} |")  # fmt: skip
    want = _v("pahlavani2023.feature_designs")
    for size, f in r10["features"].items():
        lo, hi = f["max_nu_range"] or (float("nan"), float("nan"))
        by_cvae = f.get("confirmed_by_cvae")
        how = ("" if by_cvae is None else f"; {by_cvae} of them CVAE candidates, the rest from "
               f"{f.get('refine_checks', 0):,} FE runs of the guided search")  # fmt: skip
        rows.append(f"| Fig. 7, {size}: designs in the window nu = -0.4 +- 0.1 by FE "
                    f"({f['checked']:,} CVAE candidates checked of {f['candidates']:,}{how}) / "
                    f"maps drawn from / double-auxetic among them (max(nu12, nu21) from "
                    f"{lo:.2f} to {hi:.2f}) | {f['confirmed_in_window']} / {f['used']} / "
                    f"{f['double_auxetic_used']} | {want} designs |")  # fmt: skip
    return "\n".join(rows)


#: (record group, metric, label) of the learning-curve table, in order
_SCALING_ROWS = (
    ("vae", "r2_stiffness_min", "truss VAE: stiffness R^2, smallest of 9"),
    ("vae", "validity_raw", "truss VAE: prior validity, raw"),
    ("vae", "link_accuracy", "truss VAE: links correct, strut pairs"),
    ("vae", "r2_offsets", "truss VAE: free-offset R^2"),
    ("deepdram", "r2_moduli", "Deep-DRAM forward: moduli R^2"),
    ("deepdram", "r2_poisson", "Deep-DRAM forward: Poisson's ratios R^2"),
    ("deepdram", "r2_overall", "Deep-DRAM forward: overall R^2"),
    ("deepdram", "r2_best_of_100", "CVAE best of 100, by the forward model"),
    ("deepdram", "r2_best_of_100_fe", "CVAE best of 100, by FE"),
)


def scaling_table(r11: dict) -> str:
    """Markdown: per metric of notebook 11, the best measured value, what the power-law trend
    of its error gives at the paper's training-set size and at its steps (epochs), and the
    paper's value."""
    v, d = r11["vae"], r11["deepdram"]
    rows = [
        f"| metric | best measured | trend at the paper's size ({v['paper_n_train']:,} trusses, "
        f"{d['paper_cells']:,} cells) | trend at the paper's steps ({v['paper_steps']:,} steps, "
        f"{d['paper_epochs']} epochs) | paper | closes with scale |",
        "|---|---|---|---|---|---|",
    ]
    closes = r11.get("closes_with_scale", {})

    def fmt(x, exponent):
        if exponent is None:
            return ""
        value = "no gain" if x is None else f"{x:.3f}"  # None: the error does not fall
        return f"{value} (error ~ x^{-exponent:.2f})"

    for group, name, label in _SCALING_ROWS:
        m = r11[group][name]
        size = "size" if group == "vae" else "cells"
        steps = "steps" if group == "vae" else "epochs"
        verdict = closes.get(f"{group}.{name}")
        verdict = "" if verdict is None else ("yes" if verdict else "no")
        paper = "" if m["paper"] is None else m["paper"]
        rows.append(f"| {label} | {m['measured_best']:.3f} | "
                    f"{fmt(m.get(f'at_paper_{size}'), m.get(f'exponent_{size}'))} | "
                    f"{fmt(m.get(f'at_paper_{steps}'), m.get(f'exponent_{steps}'))} | {paper} | "
                    f"{verdict} |")  # fmt: skip
    if "train_seconds_total" in r11:
        rows.append(f"| the trainings behind this table (wall time on this machine, first run; "
                    f"a rerun loads them) | {r11['train_seconds_total'] / 60:.0f} min | | | | |")  # fmt: skip
    b = r11.get("forward_balanced_test")
    if b is not None:  # the paper's test set is drawn from its balanced cells
        rows.append(f"| Deep-DRAM forward after {b['epochs']} epochs on {b['n_train']:,} cells, "
                    f"Poisson's ratios R^2 on the {b['cells']:,} balanced test cells / on all "
                    f"test cells | {_r2(b['r2'][2:])} / {_r2(b['r2_all_cells'][2:])} | | | "
                    f"{_v('pahlavani2023.forward_r2_poisson')} | |")  # fmt: skip
    return "\n".join(rows)


def augmentation_table(r11: dict) -> str:
    """Markdown: the truss VAE plain against trained on the six axis permutations, at the same
    optimizer steps (notebook 11's ``augmentation`` record), per training-set size."""
    names = {"r2_stiffness_min": "stiffness R^2, smallest of 9", "link_accuracy":
             "links correct, strut pairs", "r2_offsets": "free-offset R^2",
             "validity_raw": "prior validity, raw"}  # fmt: skip
    rows = ["| training trusses | " + " | ".join(f"{v}: plain / augmented" for v in names.values())
            + " |", "|---" * (len(names) + 1) + "|"]  # fmt: skip
    for r in r11["augmentation"]:
        cells = [f"{r[m + '_plain']:.3f} / {r[m + '_augmented']:.3f}" for m in names]
        rows.append(f"| {r['n_train']:,} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def _hours(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.0f} s"
    if seconds < 3600:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def dataset_build_row(build: dict) -> str:
    """The paper table's row of a whole dataset build, timed by
    ``python -m trussdesign.bench dataset-build --publish`` (``results/bench/dataset_build.json``)."""
    return (f"| truss dataset, the whole build measured | {build['size']:,} trusses | "
            f"`trussdesign dataset build` on {build['workers']} workers, library streams "
            f"{build['library_streams']}: library stage {_hours(build['library_seconds'])}, "
            f"shards {_hours(build['shard_seconds'])} ({build['trusses_per_s']:,.0f} trusses/s)"
            f" | {_hours(build['build_seconds'])} | |")  # fmt: skip


def paper_run_table(r11: dict, bench: dict, build: dict | None = None) -> str:
    """Markdown: what the ``paper`` preset computes beyond ``default``, each stage's rate
    measured here (notebook 11's trainings and ``bench all``) and the time it gives at the
    paper's size on this machine; stated assumptions where the rate is extrapolated."""
    v, d = r11["vae"], r11["deepdram"]
    rows = ["| stage of the `paper` preset | the paper's size | measured here | estimate on this "
            "machine (2 CPU cores) | per 100 cores |", "|---|---|---|---|---|"]  # fmt: skip
    q = bench["quiet"]
    shard = bench["dataset_scaling"]["rows"][-1]["ms_per_truss"] / 1e3
    n_trusses = _v("zheng2023.dataset_size")
    from .trusses.generators import library_size

    chains = library_size("paper", n_trusses)
    lib_s = chains / bench["dataset_scaling"]["library_chains_per_s"]  # one process, sequential
    # the measured 2-worker build (older records: two shard processes at the per-shard rate)
    two_cores = q.get("dataset_build", {}).get("trusses_per_s", 2 / shard)
    rows.append(f"| truss dataset, generation + FE labels (paper's text) | {n_trusses:,} trusses "
                f"| {1e3 * shard:.2f} ms per truss and process in a shard at N = 10^6, library "
                f"stage {bench['dataset_scaling']['library_chains_per_s']:.0f} chains/s in one "
                f"process, a build on 2 workers {two_cores:,.0f} trusses/s (`bench all`) | "
                f"{_hours(n_trusses / two_cores)} + {_hours(lib_s)} "
                f"library stage ({chains:,} chains, one process) | "
                f"{_hours(n_trusses * shard / 100)} + {_hours(lib_s)} library stage |")  # fmt: skip
    if build is not None:
        rows.append(dataset_build_row(build))
    cells = _v("pahlavani2023.cells")
    rate = q["specimen"]["cells_per_s"]
    rows.append(f"| Deep-DRAM unit cells | {cells:,} cells | {rate:,.0f} cells/s on 2 cores "
                f"(`bench all`) | {_hours(cells / rate)} | {_hours(cells / rate * 2 / 100)} |")  # fmt: skip
    if "tiling_set" in bench:
        t = bench["tiling_set"]
        rows.append(f"| Deep-DRAM tilings, sizes 2..20 | {t['paper_tilings']:,} tilings | "
                    f"{1e3 * t['seconds_per_tiling']:.1f} ms per tiling and process, sampled "
                    f"over the 100 sizes (`bench all`) | {t['hours_this_machine']:.1f} h | "
                    f"{t['hours_per_100_cores']:.1f} h |")  # fmt: skip
    trained = q.get("training", {}).get("rows")
    if trained:  # bench all's training rows: samples per second on this machine's CPU
        rows += _training_estimates(trained, v, d)
        return "\n".join(rows)
    full = max(v["by_steps"], key=lambda r: r["steps"])
    per_step = full["train_seconds"] / full["steps"]
    # per step, the paper's batch has 512 / batch the samples, and its full width about
    # (1 / width)^2 the weights of the preset's model, so about that much more work per sample
    P = preset(r11.get("_run", {}).get("scale", "default"))
    factor = _v("zheng2023.batch_size") / P.vae_batch_size / P.vae_width**2
    rows.append(f"| truss VAE, {v['paper_steps']:,} steps at batch 512, full width | "
                f"{v['paper_n_train']:,} trusses | {1e3 * per_step:.0f} ms per step at batch "
                f"{P.vae_batch_size}, width {P.vae_width} (notebook 11, {full['steps']:,} steps) "
                f"| {_hours(per_step * factor * v['paper_steps'])} ({factor:.0f}x per step: the "
                f"batch and about the weights) | a GPU: not measured |")  # fmt: skip
    chain = max(d["forward_by_epochs"], key=lambda r: r["epochs"])
    per_epoch_cell = chain["train_seconds"] / chain["epochs"] / chain["n_train"]
    n_cells = d["paper_cells"]
    rows.append(f"| Deep-DRAM forward model, {d['paper_epochs']} epochs | {n_cells:,} training "
                f"cells | {_hours(chain['train_seconds'])} for {chain['epochs']} epochs on "
                f"{chain['n_train']:,} cells (notebook 11) | "
                f"{_hours(per_epoch_cell * n_cells * d['paper_epochs'])} | |")  # fmt: skip
    return "\n".join(rows)


def _training_estimates(trained: dict, v: dict, d: dict) -> list[str]:
    """Rows of :func:`paper_run_table`: each training of the ``paper`` preset at the rate
    ``bench all`` measured for it (quiet, CPU), for the paper's epochs and training set."""
    from .bench import DEEPDRAM_TRAINING_CASES, TRAINING_CASES

    vae_label = next(k for k, c in TRAINING_CASES.items() if c == ("ours", 1.0, 512))
    fwd, cvae, size = DEEPDRAM_TRAINING_CASES
    n_tilings = int(round(0.8 * _v("pahlavani2023.tilings")))  # the paper's 80% training share
    stages = (
        (f"truss VAE (ours), {_v('zheng2023.epochs')} epochs, batch 512, full width",
         v["paper_n_train"], "trusses", _v("zheng2023.epochs"), vae_label),
        (f"Deep-DRAM forward model, {d['paper_epochs']} epochs", d["paper_cells"], "cells",
         d["paper_epochs"], fwd),
        (f"Deep-DRAM CVAE, {d['paper_epochs']} epochs", d["paper_cells"], "cells",
         d["paper_epochs"], cvae),
        (f"Deep-DRAM size-agnostic model, {_v('pahlavani2023.epochs')} epochs", n_tilings,
         "tilings", _v("pahlavani2023.epochs"), size),
    )  # fmt: skip
    out = []
    for label, n, unit, epochs, case in stages:
        rate = trained[case]["samples_per_s"]
        out.append(f"| {label} | {n:,} training {unit} | {rate:,.0f} samples/s (`bench all`: "
                   f"{case}) | {_hours(n * epochs / rate)} | a GPU: not measured |")  # fmt: skip
    return out


def floors_table(records: dict, scale: str = "default") -> str:
    """Markdown: every floor of the ledger at ``scale`` with our recorded value and the
    paper's value beside it."""
    rows = ["| notebook | number | floor | ours | holds | paper |", "|---|---|---|---|---|---|"]
    for f in ledger.floors_for(scale=scale):
        rec = records.get(f.notebook)
        if rec is None:
            continue
        try:
            got = _brief(ledger.resolve(rec, f.key))
            ref = _brief(ledger.resolve(rec, f.ref) if isinstance(f.ref, str) else f.ref)
        except (KeyError, IndexError):
            got, ref = "not recorded", f.ref
        label = f"{f.ref} = {ref}" if isinstance(f.ref, str) else ref
        ok = "yes" if ledger.check(f, rec) is None else "**no**"
        paper = "" if f.paper is None else _brief(ledger.paper(f.paper).value)
        where = f.notebook[:2] if f.notebook[:2].isdigit() else f.notebook
        rows.append(f"| {where} | `{f.key}` | {f.op} {label} | {got} | {ok} | {paper} |")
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
    """Markdown: every rate of ``bench all``, quiet and with a busy core, and whether it meets
    its goal (:data:`trussdesign.bench.GOALS`)."""
    from .bench import all_rows

    rows = ["| what | quiet | one core busy | busy / quiet | unit | paper | goal |",
            "|---|---|---|---|---|---|---|"]  # fmt: skip
    for label, q, z, ratio, unit, paper, goal in all_rows(r):
        rows.append(f"| {label.strip()} | {q:,.1f} | {z:,.1f} | {ratio:.2f} | {unit} | {paper} "
                    f"| {goal} |")  # fmt: skip
    f = r["flops"]
    rows.append(f"| octant FLOP bound ({f['flops_per_truss'] / 1e6:.2f} MFLOP per truss at "
                f"{f['gemm_flops_per_s'] / 1e9:.1f} GFLOP/s) | {f['bound_trusses_per_s']:,.0f} | "
                f"| {100 * f['fraction']:.1f}% reached | trusses/s | | |")  # fmt: skip
    if "tiling_set" in r:
        t = r["tiling_set"]
        rows.append(f"| the paper's {t['paper_tilings']:,} tilings (sizes 2..20), sampled: "
                    f"{1e3 * t['seconds_per_tiling']:.1f} +- {1e3 * t['standard_error']:.1f} ms "
                    f"per tiling | {t['hours_this_machine']:.1f} | | | hours on {t['cores']} cores "
                    f"| | {t['hours_per_100_cores']:.2f} h per 100 cores |")  # fmt: skip
    for row in r["dataset_scaling"]["rows"]:
        rows.append(f"| dataset shard, library of a {row['N']:,}-truss set ({row['library']:,}) "
                    f"| {row['ms_per_truss']:.2f} | | | ms per truss | | |")  # fmt: skip
    return "\n".join(rows)


def _runtime(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 600 else f"{seconds / 60:.0f} min"


def notebook_runtimes(block: str, records: dict, ci: dict | None = None) -> str:
    """The README's notebook table (``block``: notebook | reproduces | figures | ci | default;
    an older block without the ``ci`` column is read too) with the ``default`` column set from
    each record's ``_run.seconds``, the ``ci`` column from ``ci`` (``{stem: {"seconds": s}}``,
    ``results/ci/timings.json``) and a total row."""
    lines = [ln for ln in block.strip().splitlines() if ln.strip()]
    ci = ci or {}
    why = not_one_run(records)
    if why:  # refuse to publish the times of mixed or cached runs as runtimes
        records = {}
    out = ["| notebook | reproduces | figures | ci | default |", "|---|---|---|---|---|"]
    total = total_ci = 0.0
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        name = cells[0].strip("`")
        if name.startswith("total"):
            continue
        seconds = records.get(name, {}).get("_run", {}).get("seconds")
        fast = ci.get(name, {}).get("seconds")
        total += seconds or 0.0
        total_ci += fast or 0.0
        out.append(f"| {cells[0]} | {cells[1]} | {cells[2]} | "
                   f"{'' if fast is None else f'{fast:.0f} s'} | "
                   f"{'' if seconds is None else _runtime(seconds)} |")  # fmt: skip
    if why:
        out.append(f"| total | | | {_runtime(total_ci)} | not published: {why} |")
    else:
        wall = run_wall(records)
        at_once = "" if wall is None else (f"; wall {_runtime(wall[0])}, {wall[1]} notebooks "
                                           "at a time")  # fmt: skip
        out.append(f"| total | | | {_runtime(total_ci)} | {_runtime(total)} ({total:,.0f} s)"
                   f"{at_once} |")  # fmt: skip
    return "\n".join(out)


def run_wall(records: dict) -> tuple[float, int] | None:
    """``(seconds, jobs)``: the wall time of a run of several notebooks at once, from the
    first start to the last finish of its records (``_run.started``, ``_run.finished``), and
    how many ran at once; None for a run of one at a time or records without those times."""
    runs = [r.get("_run", {}) for r in records.values()]
    jobs = {r.get("jobs", 1) for r in runs}
    if not runs or jobs == {1} or any(r.get("started") is None or r.get("finished") is None
                                      for r in runs):  # fmt: skip
        return None
    return max(r["finished"] for r in runs) - min(r["started"] for r in runs), max(jobs)


def not_one_run(records: dict) -> str | None:
    """Why the records' ``_run.seconds`` are not the runtimes of one from-scratch run (records
    of more than one commit, a commit with uncommitted changes, or a run that did not start
    from an empty data cache), or None when they are."""
    runs = [r.get("_run", {}) for r in records.values()]
    commits = sorted({str(r.get("commit")) for r in runs})
    if len(commits) > 1:
        return f"the records come from {len(commits)} commits ({', '.join(commits)})"
    if any(str(r.get("commit")).endswith("+modified") or r.get("commit") is None for r in runs):
        return "the records come from uncommitted sources"
    if not all(r.get("from_scratch") for r in runs):
        return "the records are not all of one run from an empty data cache"
    return None


def _get(record: dict, path: str):
    """The value at dotted ``path`` of ``record`` (None where absent)."""
    v = record
    for part in path.split("."):
        if not isinstance(v, dict) or part not in v:
            return None
        v = v[part]
    return v


@dataclass(frozen=True)
class Claim:
    """One row of the status table: a paper number (``paper``, a ledger key) against ours
    (``get`` of the records of ``notebook``), judged by ``mode``: ``"rel"`` (relative
    deviation, the largest over a tuple's components), ``"abs"`` (absolute deviation, for
    scores such as R^2), ``"max"`` / ``"min"`` (a record to beat: reproduced when ours is at
    least as far; otherwise judged by the relative deviation). ``tol``: the deviations up to
    which the verdict is "reproduced" and "partly"."""

    label: str
    paper: str
    notebook: str
    get: object
    mode: str = "rel"
    tol: tuple = (0.05, 0.25)
    more: str = ""
    #: a row of the README's status table (else only of the notebook's own comparison)
    status: bool = True


def _min_of(path, start=None, stop=None):
    """The smallest of the list at ``path`` (its ``start:stop`` slice; None where absent)."""
    return lambda r: None if _get(r, path) is None else min(_get(r, path)[start:stop])


def _paper_data(key: str):
    """``key`` of the extremes study's row for the ``paper`` preset's own dataset (its
    generator and strut count, seed 0: the data a paper-size VAE trains on); None where the
    study has no such row."""

    def get(record):
        from .presets import preset

        P = preset("paper")
        rows = [r for r in record.get("rows", ()) if r.get("seed") == 0
                and (r.get("generator"), r.get("mirror_struts"))
                == (P.dataset_generator, P.dataset_mirror_struts)]  # fmt: skip
        return rows[0]["summary"].get(key) if rows else None

    return get


#: the status table of the README: every headline number of the two papers
STATUS: tuple[Claim, ...] = (
    Claim("training data: max E22", "zheng2023.max_E22", "02_design_space",
          lambda r: _get(r, "ranges.max_E22"), more="docs/datasets.md"),
    Claim("training data: min nu21", "zheng2023.min_nu21", "02_design_space",
          lambda r: _get(r, "ranges.min_nu21"), more="docs/datasets.md"),
    Claim("training data: max K_V/G_V", "zheng2023.max_KV_over_GV", "02_design_space",
          lambda r: _get(r, "ranges.max_KV_over_GV"), more="docs/datasets.md"),
    Claim("training data at the paper's size (965,736 by the `paper` preset's generator and "
          "strut count, seed 0): max E22", "zheng2023.max_E22", "study:extremes@paper",
          _paper_data("max_E22"), more="docs/datasets.md"),
    Claim("training data at the paper's size: min nu21", "zheng2023.min_nu21",
          "study:extremes@paper", _paper_data("min_nu21"), more="docs/datasets.md"),
    Claim("training data at the paper's size: max K_V/G_V", "zheng2023.max_KV_over_GV",
          "study:extremes@paper", _paper_data("max_KV_over_GV"), more="docs/datasets.md"),
    Claim("VAE: links correct (all pairs)", "zheng2023.adjacency_accuracy", "03_vae_training",
          lambda r: _get(r, "test_metrics.adjacency_accuracy_all_pairs"), "abs", (0.005, 0.02),
          "docs/truss_vae.md"),
    Claim("VAE: node positions R^2 (smallest of x, y, z)", "zheng2023.r2_positions",
          "03_vae_training", _min_of("test_metrics.r2_positions"), "abs", (0.005, 0.02),
          "docs/truss_vae.md"),
    Claim("VAE: stiffness R^2 (smallest of 9)", "zheng2023.r2_stiffness_min", "03_vae_training",
          _min_of("test_metrics.r2_stiffness"), "abs", (0.01, 0.05), "docs/truss_vae.md"),
    Claim("VAE: valid prior samples (one connected component)", "zheng2023.validity",
          "04_latent_space", lambda r: _get(r, "validity_connected"), "abs", (0.03, 0.10),
          "docs/truss_vae.md"),
    Claim("inverse design: max E22 by FE", "zheng2023.design.maximize-E22", "06_inverse_design",
          lambda r: _get(r, "designs.maximize-E22.best_fe"), "max", more="docs/truss_vae.md"),
    Claim("inverse design: min nu21 by FE", "zheng2023.design.minimize-nu21",
          "06_inverse_design", lambda r: _get(r, "designs.minimize-nu21.best_fe"), "min",
          more="docs/truss_vae.md"),
    Claim("inverse design: max K_V/G_V by FE", "zheng2023.design.maximize-KV/GV",
          "06_inverse_design", lambda r: _get(r, "designs.maximize-KV/GV.best_fe"), "max",
          more="docs/truss_vae.md"),
    *(Claim(f"inverse design: {label} by FE, best of the designs study's search seeds at its "
            "largest FE-guided budget", f"zheng2023.design.{target}", "study:designs",
            lambda r, t=target: _get(r, f"best_at_largest_budget.{t}"),
            "min" if target.startswith("min") else "max",
            more="docs/truss_vae.md")
      for target, label in (("maximize-E22", "max E22"), ("minimize-nu21", "min nu21"),
                            ("maximize-KV/GV", "max K_V/G_V"))),  # fmt: skip
    *(Claim(f"inverse design: {label} by FE, beyond its training extreme (%)",
            f"zheng2023.design_beyond.{target}", "06_inverse_design",
            lambda r, t=target: _get(r, f"designs.{t}.best_improvement_percent"), "max",
            more="docs/truss_vae.md")
      for target, label in (("maximize-E22", "max E22"), ("minimize-nu21", "min nu21"),
                            ("maximize-KV/GV", "max K_V/G_V"))),  # fmt: skip
    Claim("unit cells: nu range", "pahlavani2023.cells_nu", "07_random_networks",
          lambda r: _get(r, "envelopes.cells.paper.nu"), tol=(0.1, 0.3),
          more="docs/deepdram.md"),
    Claim("unit cells at the paper's count (6,000,000): nu range", "pahlavani2023.cells_nu",
          "study:readout@paper", lambda r: _get(r, "cells.paper.nu"), tol=(0.1, 0.3),
          more="docs/deepdram.md"),
    Claim("tilings: nu range at the preset's sample", "pahlavani2023.tilings_nu",
          "07_random_networks", lambda r: _get(r, "envelopes.tilings.paper.nu"), tol=(0.1, 0.3),
          more="docs/deepdram.md"),
    Claim("tilings at the paper's sizes (100,000 of the balanced cells' tilings, the package's "
          "convention), extrapolated to the paper's 8,156,900: nu range",
          "pahlavani2023.tilings_nu", "study:readout@paper", _study_flip_range, tol=(0.1, 0.3),
          more="docs/deepdram.md"),
    Claim("forward model: R^2 of the moduli (smaller)", "pahlavani2023.forward_r2_moduli",
          "08_deepdram_generative", lambda r: None if r.get("forward_r2") is None else
          min(r["forward_r2"][:2]), "abs", (0.005, 0.02), "docs/deepdram.md"),
    Claim("forward model: R^2 of the Poisson's ratios (smaller)",
          "pahlavani2023.forward_r2_poisson", "08_deepdram_generative",
          lambda r: None if r.get("forward_r2") is None else min(r["forward_r2"][2:]), "abs",
          (0.01, 0.05), "docs/deepdram.md"),
    Claim("forward model by the paper's protocol: R^2 of the moduli (smaller; its own test)",
          "pahlavani2023.forward_r2_moduli", "08_deepdram_generative",
          lambda r: None if _get(r, "forward_trainings.balanced.r2") is None else
          min(r["forward_trainings"]["balanced"]["r2"][:2]), "abs", (0.005, 0.02),
          "docs/deepdram.md"),
    Claim("forward model by the paper's protocol: R^2 of the Poisson's ratios (smaller)",
          "pahlavani2023.forward_r2_poisson", "08_deepdram_generative",
          lambda r: None if _get(r, "forward_trainings.balanced.r2") is None else
          min(r["forward_trainings"]["balanced"]["r2"][2:]), "abs", (0.01, 0.05),
          "docs/deepdram.md"),
    Claim("forward model by the paper's protocol: overall R^2 (variance-weighted)",
          "pahlavani2023.forward_r2_overall", "08_deepdram_generative",
          lambda r: _get(r, "forward_trainings.balanced.r2_overall"), "abs", (0.005, 0.02),
          "docs/deepdram.md"),
    Claim("forward model by the paper's protocol at the paper's size (balanced cells of 6 "
          "million): R^2 of the moduli (smaller)", "pahlavani2023.forward_r2_moduli",
          "study:protocol", _min_of("forward.paper.r2", 0, 2), "abs",
          (0.005, 0.02), "docs/deepdram.md"),
    Claim("forward model by the paper's protocol at the paper's size: R^2 of the Poisson's "
          "ratios (smaller)", "pahlavani2023.forward_r2_poisson", "study:protocol",
          _min_of("forward.paper.r2", 2), "abs", (0.01, 0.05),
          "docs/deepdram.md"),
    Claim("forward model, our recipe on the paper's balanced cells (400 epochs): R^2 of the "
          "moduli (smaller)", "pahlavani2023.forward_r2_moduli", "study:protocol",
          _min_of("forward.ours-long.r2", 0, 2), "abs", (0.005, 0.02),
          "docs/deepdram.md"),
    Claim("forward model, our recipe on the paper's balanced cells (400 epochs): R^2 of the "
          "Poisson's ratios (smaller)", "pahlavani2023.forward_r2_poisson", "study:protocol",
          _min_of("forward.ours-long.r2", 2), "abs", (0.01, 0.05),
          "docs/deepdram.md"),
    Claim("forward model, our recipe on more cells of the paper's pool (the cells study's "
          "largest set for the paper's epochs): R^2 of the moduli (smaller)",
          "pahlavani2023.forward_r2_moduli", "study:cells", _min_of("largest_full.r2", 0, 2),
          "abs", (0.005, 0.02), "docs/deepdram.md"),
    Claim("forward model, our recipe on more cells of the paper's pool (the cells study's "
          "largest set for the paper's epochs): R^2 of the Poisson's ratios (smaller)",
          "pahlavani2023.forward_r2_poisson", "study:cells", _min_of("largest_full.r2", 2),
          "abs", (0.01, 0.05), "docs/deepdram.md"),
    Claim("CVAE by the paper's protocol at the paper's size: R^2, one design per target",
          "pahlavani2023.cvae_r2_one_shot", "study:protocol",
          lambda r: _get(r, "cvae.r2_one_shot"), "abs", (0.02, 0.1), "docs/deepdram.md"),
    Claim("CVAE by the paper's protocol at the paper's size: R^2, best of 100",
          "pahlavani2023.cvae_r2_best_of_100", "study:protocol",
          lambda r: _get(r, "cvae.r2_best_of_100"), "abs", (0.02, 0.1), "docs/deepdram.md"),
    Claim("CVAE: R^2, one design per target", "pahlavani2023.cvae_r2_one_shot",
          "08_deepdram_generative", lambda r: _get(r, "cvae.r2_one_shot"), "abs", (0.02, 0.10),
          "docs/deepdram.md"),
    Claim("CVAE: R^2, best of 100", "pahlavani2023.cvae_r2_best_of_100",
          "08_deepdram_generative", lambda r: _get(r, "cvae.r2_best_of_100"), "abs",
          (0.02, 0.10), "docs/deepdram.md"),
    Claim("CVAE by the paper's protocol: R^2, one design per target",
          "pahlavani2023.cvae_r2_one_shot", "08_deepdram_generative",
          lambda r: _get(r, "cvae_paper_protocol.r2_one_shot"), "abs", (0.02, 0.10),
          "docs/deepdram.md"),
    Claim("CVAE by the paper's protocol: R^2, best of 100",
          "pahlavani2023.cvae_r2_best_of_100", "08_deepdram_generative",
          lambda r: _get(r, "cvae_paper_protocol.r2_best_of_100"), "abs", (0.02, 0.10),
          "docs/deepdram.md"),
    Claim("size-agnostic model, our split (mostly unseen cells): overall R^2 (variance-weighted)",
          "pahlavani2023.size_agnostic_r2_overall", "09_deepdram_heatmaps",
          lambda r: _get(r, "size_agnostic_r2_overall"), "abs", (0.01, 0.05),
          "docs/deepdram.md"),
    Claim("size-agnostic model, the paper's split (seen cells, unseen sizes): overall R^2 "
          "(variance-weighted)", "pahlavani2023.size_agnostic_r2_overall",
          "09_deepdram_heatmaps", lambda r: _get(r, "size_agnostic_paper_split.r2_overall"),
          "abs", (0.01, 0.05), "docs/deepdram.md"),
    Claim("size-agnostic model, the paper's split with the most cells studied (the package's "
          "convention): overall R^2", "pahlavani2023.size_agnostic_r2_overall",
          "study:sizesplit", _study_sizesplit_best, "abs", (0.01, 0.05), "docs/deepdram.md"),
    Claim("peak stress: max / min difference at similar MSE (%)",
          "pahlavani2023.peak_stress_difference_percent", "10_deepdram_stress_and_features",
          lambda r: None if not r.get("stress") else
          tuple(g["difference_percent"] for g in r["stress"]), tol=(0.1, 0.3),
          more="docs/deepdram.md"),
    Claim("Fig. 7: FE-confirmed designs in the window (4 x 4; CVAE + FE-guided search)",
          "pahlavani2023.feature_designs", "10_deepdram_stress_and_features",
          lambda r: _get(r, "features.4x4.confirmed_in_window"), "max", more="docs/deepdram.md"),
    Claim("Fig. 7: FE-confirmed designs in the window (10 x 10; CVAE + FE-guided search)",
          "pahlavani2023.feature_designs", "10_deepdram_stress_and_features",
          lambda r: _get(r, "features.10x10.confirmed_in_window"), "max",
          more="docs/deepdram.md"),
    Claim("Fig. 7: FE-confirmed designs in the window, CVAE candidates alone (4 x 4)",
          "pahlavani2023.feature_designs", "10_deepdram_stress_and_features",
          lambda r: _get(r, "features.4x4.confirmed_by_cvae"), "max", more="docs/deepdram.md"),
    # rows of a notebook's own comparison only
    Claim("FE: seconds per truss and core (octant solver)", "zheng2023.fe_seconds_per_truss_core",
          "01_homogenization", lambda r: None if _get(r, "bench.per_core") is None else
          1 / r["bench"]["per_core"], "min", status=False),
    Claim("10^5 designs generated (seconds)", "pahlavani2023.generate_1e5_seconds",
          "09_deepdram_heatmaps", lambda r: _get(r, "generate_1e5_seconds"), "min", status=False),
    *(
        Claim(f"{what}, trend at the paper's {axis}", paper, "11_scaling",
              lambda r, path=path: _get(r, path), "abs", tol, "docs/scaling.md", status=False)
        for what, axis, paper, path, tol in (
            ("VAE stiffness R^2 (smallest)", "optimizer steps", "zheng2023.r2_stiffness_min",
             "vae.r2_stiffness_min.at_paper_steps", (0.01, 0.05)),
            ("VAE stiffness R^2 (smallest)", "dataset size", "zheng2023.r2_stiffness_min",
             "vae.r2_stiffness_min.at_paper_size", (0.01, 0.05)),
            ("forward model: Poisson R^2", "cells", "pahlavani2023.forward_r2_poisson",
             "deepdram.r2_poisson.at_paper_cells", (0.01, 0.05)),
            ("forward model: Poisson R^2", "epochs", "pahlavani2023.forward_r2_poisson",
             "deepdram.r2_poisson.at_paper_epochs", (0.01, 0.05)),
            ("CVAE best of 100", "cells", "pahlavani2023.cvae_r2_best_of_100",
             "deepdram.r2_best_of_100.at_paper_cells", (0.02, 0.10)),
        )
    ),
)  # fmt: skip


def verdict(claim: Claim, ours) -> tuple[str, float]:
    """``(verdict, deviation)`` of ``ours`` against the claim's paper value: "reproduced",
    "partly" or "not" (see :class:`Claim`)."""
    p = ledger.paper(claim.paper).value
    a, b = np.atleast_1d(np.asarray(ours, float)), np.atleast_1d(np.asarray(p, float))
    if a.shape != b.shape:
        raise ValueError(f"{claim.label}: ours has shape {a.shape}, the paper's {b.shape}")
    if claim.mode in ("max", "min") and (a >= b if claim.mode == "max" else a <= b).all():
        return "reproduced (beyond)", 0.0
    dev = np.abs(a - b) if claim.mode == "abs" else np.abs(a - b) / np.maximum(np.abs(b), 1e-12)
    d = float(dev.max())
    return ("reproduced" if d <= claim.tol[0] else "partly" if d <= claim.tol[1] else "not"), d


def _fmt(v) -> str:
    if isinstance(v, (tuple, list)):
        return "(" + ", ".join(_fmt(x) for x in v) + ")"
    if isinstance(v, (int, np.integer)) or float(v).is_integer() and abs(v) >= 10:
        return f"{int(v):,}"
    return f"{v:.4g}"


def _claim_cells(c: Claim, record: dict | None) -> tuple[str, str, str]:
    """``(paper, ours, verdict)`` cells of one claim against one notebook's record."""
    p = ledger.paper(c.paper).value
    ours = c.get(record) if record is not None else None
    if ours is None:
        return _fmt(p), "not in the record", ""
    v, d = verdict(c, ours)
    if v.endswith("(beyond)"):
        return _fmt(p), _fmt(ours), "reproduced: beyond the paper"
    if c.mode == "abs":
        dev, tol = f"{d:.3f}", f"{c.tol[0]:g} / {c.tol[1]:g}"
    else:
        dev, tol = f"{100 * d:.0f}%", f"{100 * c.tol[0]:g}% / {100 * c.tol[1]:g}%"
    return _fmt(p), _fmt(ours), f"{v} ({dev}; {tol})"


def status_table(records: dict) -> str:
    """Markdown: every claim of :data:`STATUS` marked ``status``: the paper's number, ours at
    this scale (the records), the verdict with its tolerance, the notebook, and where to read
    more."""
    rows = ["| claim | paper | ours | verdict (deviation; reproduced / partly up to) | "
            "notebook | more |", "|---|---|---|---|---|---|"]  # fmt: skip
    for c in STATUS:
        if not c.status:
            continue
        p, ours, v = _claim_cells(c, records.get(c.notebook))
        if c.notebook.startswith("study:"):  # make studies; its table is in the `more` page
            name, _, at = c.notebook.removeprefix("study:").partition("@")
            nb = f"study `{name}`" + (f" at `{at}`" if at else "")
        else:
            nb = f"[`{c.notebook[:2]}`](notebooks/{c.notebook}.py)"
        more = f"[{c.more.removeprefix('docs/')}]({c.more})" if c.more else ""
        rows.append(f"| {c.label} | {p} | {ours} | {v} | {nb} | {more} |")
    return "\n".join(rows)


def comparison_table(notebook: str, record, scale: str | None = None) -> str:
    """Markdown: the paper against ours for the claims of :data:`STATUS` that ``notebook``
    measures, from its ``record`` (a dict, or a notebook's
    :class:`~trussdesign.notebooks.Recorder`), each with the paper's place and a verdict by
    the claim's tolerance; the last section of every notebook."""
    record = getattr(record, "data", record)
    claims = [c for c in STATUS if c.notebook == notebook]
    at = f" at `{scale}`" if scale else ""
    if not claims:
        return (f"The papers state no number that notebook {notebook[:2]} measures; its "
                "figures are compared by eye with the paper's.")  # fmt: skip
    rows = [f"| claim | paper | ours{at} | verdict (deviation; reproduced / partly up to) | "
            "where in the paper |", "|---|---|---|---|---|"]  # fmt: skip
    for c in claims:
        p, ours, v = _claim_cells(c, record)
        rows.append(f"| {c.label} | {p} | {ours} | {v} | {ledger.paper(c.paper).where} |")
    return "\n".join(rows)


#: README block -> the study record it is generated from (``results/studies/<name>.json``)
STUDY_TABLES = {"recipe-table": ("recipe-default", recipe_table),
                "extremes-table": ("extremes-paper", extremes_table),
                "generators-table": ("extremes-default", extremes_table),
                "readout-study-table": ("readout-paper", readout_study_table),
                "designs-study-table": ("designs-default", designs_study_table),
                "columns-table": ("designs-default", columns_table),
                "columns-study-table": ("columns-default", columns_study_table),
                "protocol-study-table": ("protocol-paper", protocol_study_table),
                "sizesplit-study-table": ("sizesplit-default", sizesplit_study_table),
                "cvaeloss-study-table": ("cvaeloss-default", cvae_loss_study_table),
                "cvaeloss-paper-study-table": ("cvaeloss-paper", cvae_loss_study_table),
                "cells-study-table": ("cells-paper", cell_count_study_table)}  # fmt: skip


def records_table() -> str:
    """``docs/records.md``'s table: every notebook's recorded keys and what they hold, from
    :data:`trussdesign.records.RECORDS`."""
    lines = ["| notebook | key | what it holds |", "|---|---|---|"]
    for nb, keys in schema.RECORDS.items():
        for key, f in keys.items():
            doc = f.doc.replace("|", "/") + (f" (optional: {f.optional})" if f.optional else "")
            lines.append(f"| {nb} | `{key}` | {doc} |")
    return "\n".join(lines)


#: docs/ block -> the function that generates it from the code alone
DOC_TABLES = {"recipe-differences": recipe_differences_table, "records-table": records_table}

#: README block -> (the notebooks whose records it needs, the function of those records)
TABLES = {
    "readout-table": (("07_random_networks",), lambda r: readout_table(r[0])),
    "loose-places-table": (("07_random_networks",), lambda r: loose_places_table(r[0])),
    "generator-table": (("02_design_space",), lambda r: generator_table(r[0])),
    "vae-table": (("03_vae_training", "04_latent_space"), lambda r: vae_table(*r)),
    "latent-splits-table": (("03_vae_training",), lambda r: latent_splits_table(r[0])),
    "supp-table3": (("03_vae_training",), lambda r: supp_table3_table(r[0])),
    "design-table": (("06_inverse_design",), lambda r: design_table(r[0])),
    "deepdram-table": (("08_deepdram_generative", "09_deepdram_heatmaps"),
                       lambda r: deepdram_table(*r)),
    "stress-table": (("10_deepdram_stress_and_features",), lambda r: stress_table(r[0])),
    "scaling-table": (("11_scaling",), lambda r: scaling_table(r[0])),
    "augmentation-table": (("11_scaling",), lambda r: augmentation_table(r[0])),
}  # fmt: skip


def load_records(folder: str | Path | None = None) -> dict:
    """``{notebook stem: record}`` of every ``NN_topic.json`` in ``folder`` (default
    ``results/default``). A malformed file, or one with a key that its notebook's schema
    (:data:`trussdesign.records.RECORDS`) does not define, raises ValueError naming it."""
    folder = Path(folder) if folder else results_dir("default")
    out = {}
    for path in sorted(folder.glob("[0-9][0-9]_*.json")):
        try:
            out[path.stem] = json.loads(path.read_text())
        except json.JSONDecodeError as err:
            raise ValueError(f"{path}: not valid JSON ({err})") from None
        if path.stem in schema.RECORDS:
            wrong = schema.problems(path.stem, out[path.stem], complete=False)
            if wrong:
                raise ValueError(f"{path}: not a record of its notebook's schema: "
                                 f"{'; '.join(wrong)}")  # fmt: skip
    return out


def load_ci_timings(path: str | Path | None = None) -> dict | None:
    """``results/ci/timings.json`` (the latest ``ci`` time of each notebook), or None."""
    path = Path(path) if path else results_dir("ci") / "timings.json"
    return json.loads(path.read_text()) if path.is_file() else None


def render(text: str, records: dict, bench: dict | None = None, ci: dict | None = None,
           build: dict | None = None, studies: dict | None = None) -> str:  # fmt: skip
    """``text`` (the README or a ``docs/`` page) with every block it holds regenerated from
    what is present: the notebooks' ``records``, ``ci`` (:func:`load_ci_timings`, the notebook
    table's ``ci`` column), ``bench`` and ``build`` (``results/bench/``), the published
    ``studies`` (:func:`load_studies`) and the code (:data:`DOC_TABLES`). A block whose inputs
    are missing is left as it is."""

    def fill(name, make):
        nonlocal text
        if f"<!-- {name}:start -->" in text:
            text = fill_block(text, name, make())

    studies = studies or {}
    if records:
        fill("status-table", lambda: status_table({**records, **study_records(studies)}))
    for name, (needs, fn) in TABLES.items():
        if all(n in records for n in needs):
            fill(name, lambda: fn([records[n] for n in needs]))  # noqa: B023 (called at once)
    for name, (study, fn) in STUDY_TABLES.items():
        if study in studies:
            fill(name, lambda: fn(studies[study]))  # noqa: B023
    if "metrics-paper" in studies:  # with the protocol study's MSEs in the paper's units
        fill(
            "metrics-study-table",
            lambda: metrics_study_table(studies["metrics-paper"], studies.get("protocol-paper")),
        )
    for name, fn in DOC_TABLES.items():
        fill(name, fn)
    if records:
        fill("floors-table", lambda: floors_table({**records, **study_records(studies)}))
        start, end = "<!-- notebook-table:start -->", "<!-- notebook-table:end -->"
        if start in text:
            block = text.split(start, 1)[1].split(end, 1)[0]
            fill("notebook-table", lambda: notebook_runtimes(block, records, ci))
    if bench is not None:
        fill("bench-table", lambda: bench_table(bench))
        if "11_scaling" in records:
            fill("paper-run-table", lambda: paper_run_table(records["11_scaling"], bench, build))
    return text


def check_floors(records: dict, scale: str | None = None) -> list[str]:
    """Messages for every floor of the ledger that the records miss (none: all hold). The
    scale is each record's own (``_run.scale``) unless given."""
    failed = []
    for name, rec in records.items():
        at = scale or rec.get("_run", {}).get("scale", "default")
        failed += [m for f in ledger.floors_for(name, at) if (m := ledger.check(f, rec))]
    return failed


#: record keys that hold times or rates: they differ between any two runs
_TIMING_WORDS = ("seconds", "per_s", "_s", "wall", "time", "bench", "finished", "started")


def _numbers(record, prefix: str = "") -> dict:
    """The numbers of a record as ``{dotted key: value}`` (``_run`` and booleans left out)."""
    out = {}
    if isinstance(record, dict):
        for k, v in record.items():
            if not prefix and k == "_run":
                continue
            out.update(_numbers(v, f"{prefix}.{k}" if prefix else str(k)))
    elif isinstance(record, list):
        for i, v in enumerate(record):
            out.update(_numbers(v, f"{prefix}[{i}]"))
    elif isinstance(record, (int, float)) and not isinstance(record, bool):
        out[prefix] = record
    return out


def compare_records(a: dict, b: dict) -> dict:
    """How two runs' records of one notebook agree: of the numbers both hold (times and rates
    left out), ``identical`` are bitwise equal, ``differing`` lists the others' keys, and
    ``only_in_one`` counts the numbers one of them lacks."""
    A, B = _numbers(a), _numbers(b)
    keys = [k for k in A if k in B and not any(w in k.lower() for w in _TIMING_WORDS)]
    differing = [k for k in keys if A[k] != B[k]]
    return {"compared": len(keys), "identical": len(keys) - len(differing),
            "differing": differing, "only_in_one": len(set(A) ^ set(B))}  # fmt: skip


def compare_runs(rev_a: str, rev_b: str, scale: str = "default") -> dict:
    """:func:`compare_records` for every notebook's published record at two git revisions
    (``results/<scale>/``): notebook -> comparison, for notebooks recorded at both."""
    import subprocess

    out = {}
    for path in sorted(results_dir(scale).glob("[0-9][0-9]_*.json")):
        rel = path.relative_to(source_root()).as_posix()
        try:
            a, b = (json.loads(subprocess.check_output(["git", "show", f"{rev}:{rel}"],
                                                       cwd=source_root(),
                                                       stderr=subprocess.DEVNULL))
                    for rev in (rev_a, rev_b))  # fmt: skip
        except subprocess.CalledProcessError:
            continue
        out[path.stem] = compare_records(a, b)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m trussdesign.report", description=__doc__)
    ap.add_argument("--records", default=None, help="default: results/default")
    ap.add_argument("--bench", default=None,
                    help="default: results/bench/all.json, else build/bench/all.json")  # fmt: skip
    ap.add_argument("--check", action="store_true", help="only report whether README differs")
    ap.add_argument("--floors", action="store_true", help="check the ledger's floors")
    ap.add_argument(
        "--compare",
        nargs=2,
        metavar=("REV_A", "REV_B"),
        default=None,
        help="how the published records of two commits agree (repeatability)",
    )
    args = ap.parse_args(argv)
    if args.compare:
        for name, c in compare_runs(*args.compare).items():
            print(
                f"{name}: {c['identical']}/{c['compared']} numbers identical"
                + (
                    f"; differing: {', '.join(c['differing'][:3])}"
                    + (" ..." if len(c["differing"]) > 3 else "")
                    if c["differing"]
                    else ""
                )
            )
        return 0
    records = load_records(args.records)
    if not records:
        print(f"no records in {args.records or results_dir('default')}", file=sys.stderr)
        return 1
    if args.bench:
        bench_path = Path(args.bench)
    else:
        bench_path = results_dir("bench") / "all.json"
        bench_path = bench_path if bench_path.is_file() else build_dir() / "bench" / "all.json"
    bench = json.loads(bench_path.read_text()) if bench_path.is_file() else None
    readme = source_root() / "README.md"
    build_path = results_dir("bench") / "dataset_build.json"
    build = json.loads(build_path.read_text()) if build_path.is_file() else None
    inputs = (records, bench, load_ci_timings(), build, load_studies())
    pages = []
    for page in [readme, *sorted((source_root() / "docs").glob("*.md"))]:
        old = page.read_text()
        pages.append((page, old, render(old, *inputs)))
    status = 0
    for path, old, updated in pages:
        name = path.relative_to(source_root())
        if args.check:
            print(f"{name}: {'up to date' if updated == old else 'differs from the records'}")
            status = status or int(updated != old)
        else:
            path.write_text(updated)
            print(f"{name}: {'updated' if updated != old else 'unchanged'}")
    if args.floors:
        failed = check_floors({**records, **study_records(load_studies())})
        for m in failed:
            print(f"BELOW FLOOR: {m}", file=sys.stderr)
        print(f"floors: {len(ledger.floors_for())} in the ledger, "
              f"{'all met' if not failed else f'{len(failed)} not met'}")  # fmt: skip
        status = status or int(bool(failed))
    return status


if __name__ == "__main__":
    sys.exit(main())

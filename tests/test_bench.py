"""The benchmarks run and report what they claim to measure (never how fast: speed is reported
by ``python -m trussdesign.bench``, never asserted)."""

import json

import pytest

from trussdesign import bench


def test_busy_core_starts_and_stops_its_load():
    with bench.busy_core(seconds=30) as load:
        assert load.proc.poll() is None  # running
    assert load.proc.poll() is not None  # stopped on exit, well before its 30 s


def test_small_benchmarks_report_their_fields():
    t = bench.bench_tilings(size=4, count=3, full=2)
    assert t["size"] == 4 and t["tilings_per_s"] > 0 and t["full_solve_per_s"] > 0
    assert t["sparse_kernel_per_s"] > 0 and t["specimen_test_per_s"] > 0 and t["setup_seconds"] > 0
    f = bench.bench_flops(count=20)
    # reduced octant systems have at most 4 x 52 free DOFs: 4 * 52^3 / 3 + solves
    assert 1e3 < f["flops_per_truss"] < 4 * (52**3 / 3 + 2 * 52**2 * 3)
    assert 0 < f["fraction"] < 1 and f["bound_trusses_per_s"] > f["trusses_per_s"]
    for generator in ("paper", "authors"):
        g = bench.bench_dataset(count=20, chains=20, generator=generator)
        assert g["count"] == 20 and g["generator"] == generator and g["label_per_s"] > 0
    b = bench.bench_dataset_build(size=60, workers=2)
    assert b["size"] == 60 and b["trusses_per_s"] > 0 and b["library_seconds"] > 0
    d = bench.bench_dataset_scaling(shard=20, sizes=(1000, 5000))
    assert [r["N"] for r in d["rows"]] == [1000, 5000]
    assert d["rows"][1]["library"] == 1000 and all(r["ms_per_truss"] > 0 for r in d["rows"])
    t = bench.bench_tiling_set(samples=3)
    assert t["samples"] == 3 and t["paper_tilings"] == 8_156_900 and t["seconds_per_tiling"] > 0
    assert t["hours_per_100_cores"] == pytest.approx(
        (8_156_900 * t["seconds_per_tiling"] / 100 + t["setup_seconds_all_sizes"]) / 3600
    )
    assert 0 < t["setup_seconds_all_sizes"] < 600


def test_cli_benchmark_and_the_readme_table(tmp_path):
    from trussdesign.report import bench_table, fill_block

    c = bench.bench_cli(count=20)
    assert c["count"] == 20 and c["seconds"] >= c["startup_seconds"] * 0.5
    fields = ("trusses_per_s", "startup_seconds", "cells_per_s", "tilings_per_s",
              "sparse_kernel_per_s", "specimen_test_per_s", "full_solve_per_s",
              "generate_and_label_per_s")  # fmt: skip
    row = dict.fromkeys(fields, 1.0)
    fake = {k: dict(row) for k in ("homogenize", "cli", "specimen", "tilings", "dataset",
                                   "dataset_build", "dataset_authors")}  # fmt: skip
    fake["training"] = {"rows": {k: {"samples_per_s": 1.0} for k in (
        *bench.TRAINING_CASES, *bench.DEEPDRAM_TRAINING_CASES)}}  # fmt: skip
    r = {"quiet": fake, "busy": json.loads(json.dumps(fake)),
         "flops": {"flops_per_truss": 1e5, "gemm_flops_per_s": 1e10,
                   "bound_trusses_per_s": 1e5, "fraction": 0.01},
         "dataset_scaling": {"rows": [{"N": 10, "library": 2, "ms_per_truss": 1.0}]}}  # fmt: skip
    table = bench_table(r)
    assert table.count("\n") == len(bench._ALL_ROWS) + 3 and "| 1.00 |" in table
    assert table.count("not met") == len(bench.GOALS)  # 1/s everywhere, a 1.0 s start-up
    r["quiet"]["cli"]["trusses_per_s"] = 1500.0  # the goal met, but now 0.001x when busy
    goals = {row[0].strip(): row[-1] for row in bench.all_rows(r)}
    assert goals["trussdesign homogenize, 3,000 end to end"] == (
        f">= 1,000/s (aim 2,000/s): met; busy / quiet under {bench.BUSY_GOAL}"
    )
    r["quiet"]["tilings"]["tilings_per_s"] = 5.0  # 5x the full solve's 1.0
    assert bench_table(r).count("5x the full solve: met") == 1
    text = "a\n<!-- bench-table:start -->\nold\n<!-- bench-table:end -->\nb\n"
    assert fill_block(text, "bench-table", table).count("old") == 0
    with pytest.raises(ValueError, match="no block"):
        fill_block("plain", "bench-table", table)


def test_a_timed_build_is_read_back_and_reaches_the_paper_table(tmp_path):
    """bench dataset-build on a finished folder reads its recorded times (no rebuild), and the
    README's paper table has a row for a published whole build."""
    from trussdesign import report

    first = bench.bench_dataset_build(60, 2, library_streams="per-chain", out=tmp_path / "b")
    again = bench.bench_dataset_build(60, 2, library_streams="per-chain", out=tmp_path / "b")
    assert again["build_seconds"] == first["build_seconds"] > 0
    assert first["library_streams"] == "per-chain" and first["unique"] <= 60
    row = report.dataset_build_row({**first, "size": 965_736, "library_seconds": 157.0,
                                    "shard_seconds": 322.0, "build_seconds": 479.0,
                                    "trusses_per_s": 2997.0})  # fmt: skip
    assert row == ("| truss dataset, the whole build measured | 965,736 trusses | `trussdesign "
                   "dataset build` on 2 workers, library streams per-chain: library stage 3 min, "
                   "shards 5 min (2,997 trusses/s) | 8 min | |")  # fmt: skip


def test_training_throughput_rows_run_for_both_recipes():
    from trussdesign.bench import TRAINING_CASES, bench_training

    assert {c[0] for c in TRAINING_CASES.values()} == {"ours", "authors"}
    from trussdesign.bench import _ALL_ROWS, DEEPDRAM_TRAINING_CASES, all_rows

    cases = {"ours": ("ours", 0.05, 16), "authors": ("authors", 0.05, 16)}
    dd = {k: (kind, 8) for k, (kind, _) in DEEPDRAM_TRAINING_CASES.items()}
    r = bench_training(steps=1, cases=cases, deepdram=dd)
    assert set(r["rows"]) == set(cases) | set(dd)
    assert {row.get("recipe") for row in r["rows"].values()} == {"ours", "authors", None}
    assert {row.get("model") for row in r["rows"].values()} == {"forward", "cvae", "size", None}
    assert all(row["samples_per_s"] > 0 for row in r["rows"].values())
    # bench all's table has one row per training case (quiet and busy)
    labels = [row[0] for row in _ALL_ROWS if row[1][0] == "training"]
    assert len(labels) == len(TRAINING_CASES) + len(DEEPDRAM_TRAINING_CASES)
    full = {"rows": {k: {"samples_per_s": 10.0} for k in (*TRAINING_CASES,
                                                         *DEEPDRAM_TRAINING_CASES)}}  # fmt: skip
    fake = {"quiet": {"training": full}, "busy": {"training": full}}
    assert [row[0] for row in all_rows(fake)] == labels


def test_bench_training_cli_times_each_thread_count(capsys):
    import torch

    from trussdesign.bench import main

    before = torch.get_num_threads()
    assert main(["training", "--steps", "1", "--threads", "1", "--device", "cpu"]) == 0
    out = capsys.readouterr().out
    assert "1 torch threads" in out and "Deep-DRAM forward model" in out and "busy" in out
    assert torch.get_num_threads() == before  # restored

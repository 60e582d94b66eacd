"""Sharded store and scale-out: atomic shards, resume after interruption, same data on a
process pool, in-process and on a Dask LocalCluster."""

import functools
import json

import numpy as np
import pytest

from trussdesign.io import ShardedStore, StoreError, run_shards
from trussdesign.networks.datasets import balanced_undersample, build_unit_cells


def _task(shard, fail_on=None):
    if shard == fail_on:
        raise KeyboardInterrupt
    rng = np.random.default_rng([0, shard])
    return {"x": rng.normal(size=(5, 3)), "k": np.full(5, shard)}, {"shard": shard}


def test_store_round_trip_checksums_and_meta_guard(tmp_path):
    store = ShardedStore(tmp_path / "ds", {"kind": "demo", "seed": 1})
    run_shards(_task, range(3), store, workers=1, progress=False)
    data = ShardedStore(tmp_path / "ds").read(verify=True)
    assert data["x"].shape == (15, 3) and data["k"].tolist() == sorted([0, 1, 2] * 5)
    with pytest.raises(StoreError, match="different dataset"):
        ShardedStore(tmp_path / "ds", {"kind": "demo", "seed": 2})
    with pytest.raises(StoreError, match="no dataset"):
        ShardedStore(tmp_path / "nothing")
    # corrupt a shard: verification names it
    man = json.loads((tmp_path / "ds" / "manifest.json").read_text())
    man["shards"]["1"]["sha256"] = "0" * 64
    (tmp_path / "ds" / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(StoreError, match="shard 1 .* corrupt"):
        ShardedStore(tmp_path / "ds").read(verify=True)


def test_interrupted_run_resumes_without_recomputing(tmp_path):
    meta = {"kind": "demo"}
    store = ShardedStore(tmp_path / "ds", meta)
    with pytest.raises(KeyboardInterrupt):
        run_shards(functools.partial(_task, fail_on=2), range(5), store, workers=1, progress=False)
    assert store.done() == {0, 1}
    assert not list((tmp_path / "ds" / "shards").glob(".tmp-*"))
    ran = run_shards(
        _task, range(5), ShardedStore(tmp_path / "ds", meta), workers=1, progress=False
    )
    assert ran == 3
    ref = ShardedStore(tmp_path / "ref", meta)
    run_shards(_task, range(5), ref, workers=1, progress=False)
    a, b = ShardedStore(tmp_path / "ds").read(), ref.read()
    np.testing.assert_array_equal(a["x"], b["x"])


def _shifted_task(shard, offset=0.0):
    arrays, info = _task(shard)
    return {**arrays, "x": arrays["x"] + offset}, info


def test_build_sharded_prepares_under_the_lock_binds_its_keywords_and_finishes(tmp_path):
    """The one build helper of every dataset: ``prepare`` runs first and its keywords reach
    every shard, ``finish`` gets the number of shards this call ran (0 when resumed done)."""
    from trussdesign.io.parallel import build_sharded

    calls = []

    def prepare(store):
        calls.append(("prepare", store.root.name))
        return {"offset": 10.0}

    def finish(store, ran):
        calls.append(("finish", ran))

    kw = dict(workers=1, progress=False, prepare=prepare, finish=finish)
    store = build_sharded(tmp_path / "ds", {"kind": "demo"}, _shifted_task, 3, **kw)
    data = store.read()
    assert data["x"].min() > 5  # the prepared offset reached every shard
    assert calls == [("prepare", "ds"), ("finish", 3)]
    build_sharded(tmp_path / "ds", {"kind": "demo"}, _shifted_task, 3, **kw)
    assert calls[-1] == ("finish", 0)
    with pytest.raises(StoreError, match="different dataset"):
        build_sharded(tmp_path / "ds", {"kind": "other"}, _shifted_task, 3, workers=1,
                      progress=False)  # fmt: skip


def test_unit_cells_same_on_pool_inprocess_and_dask(tmp_path):
    kw = dict(per_group=60, seed=3, shard_size=30, progress=False)
    pool = build_unit_cells(tmp_path / "pool", workers=2, **kw).read()
    serial = build_unit_cells(tmp_path / "serial", workers=1, **kw).read()
    dask = build_unit_cells(tmp_path / "dask", scheduler="local-cluster", workers=2, **kw).read()
    for k in pool:
        np.testing.assert_array_equal(pool[k], serial[k])
        np.testing.assert_array_equal(pool[k], dask[k])
    assert len(pool["design"]) == 300 and set(pool["z_group"]) == {2.5, 3.0, 3.5, 4.0, 4.5}


def test_balanced_undersample_flattens_and_keeps_rare_records():
    rng = np.random.default_rng(0)
    crowd = rng.normal(0.5, 0.02, size=(5000, 2))
    rare = rng.uniform(0, 1, size=(50, 2))
    props = np.concatenate([crowd, rare])
    idx = balanced_undersample(props, 500, np.random.default_rng(1), bins=8)
    assert 400 <= len(idx) <= 500 and len(np.unique(idx)) == len(idx)
    kept_rare = np.isin(np.arange(5000, 5050), idx).mean()
    assert kept_rare > 0.8  # the sparse tails survive, the crowd is thinned
    again = balanced_undersample(props, 500, np.random.default_rng(1), bins=8)
    np.testing.assert_array_equal(idx, again)


def test_model_cache_keys_follow_every_option_and_the_code(tmp_path, monkeypatch):
    """A changed learning rate, read-out, batch size or device gives another artifact folder;
    so does another version of the producing code."""
    import dataclasses

    from trussdesign.io.cache import code_version
    from trussdesign.pipelines import artifacts
    from trussdesign.pipelines.deepdram import _version, deepdram_params
    from trussdesign.pipelines.vae import vae_run_dir
    from trussdesign.presets import preset
    from trussdesign.vae.training import VAEOptions

    P = preset("ci")

    def folder(p, readout="paper", cells="u1"):
        params = deepdram_params(p, 0, readout, cells)[0]
        return artifacts.artifact_folder("ci", "deepdram", "deepdram", params, _version("x"))

    base = folder(P)
    assert folder(P) == base  # stable
    assert folder(dataclasses.replace(P, cvae_lr=P.cvae_lr * 2)) != base
    assert folder(dataclasses.replace(P, cvae_epochs=P.cvae_epochs + 1)) != base
    assert folder(dataclasses.replace(P, forward_paper_epochs=P.forward_paper_epochs + 1)) != base
    assert folder(P, readout="two-edge") != base and folder(P, cells="u2") != base
    monkeypatch.setenv("TRUSSDESIGN_DEVICE", "meta")
    assert folder(P) != base  # the device the models train on
    monkeypatch.delenv("TRUSSDESIGN_DEVICE")
    opts = VAEOptions(epochs=30, width=0.25, lr=1e-3, batch_size=128)
    run = vae_run_dir(tmp_path, opts, "ci")
    assert run == vae_run_dir(tmp_path, VAEOptions(**dataclasses.asdict(opts)), "ci")
    assert run != vae_run_dir(tmp_path, opts.replace(lr=2e-3), "ci")
    assert run != vae_run_dir(tmp_path, opts.replace(batch_size=64), "ci")
    assert run != vae_run_dir(tmp_path, opts.replace(recipe="authors"), "ci")
    assert run != vae_run_dir(tmp_path, opts, "default")
    assert "recipe" not in opts.key() and opts.replace(recipe="authors").key()["recipe"]
    # the code hash: stable, and different for different code
    assert code_version("trussdesign.ml.nn") == code_version("trussdesign.ml.nn")
    assert code_version("trussdesign.ml.nn") != code_version("trussdesign.ml.data")
    with pytest.raises(ValueError, match="no source"):
        code_version("trussdesign.no_such_module")


def _build_in_process(folder, queue):
    from trussdesign.trusses.dataset import build_dataset

    try:
        build_dataset(folder, 120, seed=2, chains=10, shard_size=20, workers=1, progress=False)
        queue.put("ok")
    except BaseException as err:  # reported to the test
        queue.put(repr(err))


def test_two_processes_building_one_dataset_wait_for_each_other(tmp_path, capfd):
    """Two builds of one folder at once (two notebooks opened together on a fresh clone): the
    second waits for the first's writer lock, says so, and finds the shards done; both succeed
    and the data equal a build alone."""
    import multiprocessing as mp

    from trussdesign.trusses.dataset import build_dataset, load_dataset

    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    procs = [ctx.Process(target=_build_in_process, args=(tmp_path / "ds", queue))
             for _ in range(2)]  # fmt: skip
    for p in procs:
        p.start()
    for p in procs:
        p.join(timeout=300)
    assert sorted(queue.get(timeout=5) for _ in procs) == ["ok", "ok"]
    build_dataset(tmp_path / "alone", 120, seed=2, chains=10, shard_size=20, workers=1,
                  progress=False)  # fmt: skip
    np.testing.assert_array_equal(load_dataset(tmp_path / "ds")["key_hash"],
                                  load_dataset(tmp_path / "alone")["key_hash"])  # fmt: skip
    # a held lock makes the next writer say why it waits
    store = ShardedStore(tmp_path / "locked", {"kind": "demo"})
    ctx.Process(target=lambda: ShardedStore(tmp_path / "locked", {"kind": "demo"}).close()).start()
    import time

    time.sleep(1.0)
    store.close()
    time.sleep(0.5)
    assert "waiting: another process is building" in capfd.readouterr().err


def test_two_builds_writing_one_shard_at_once_keep_the_data(tmp_path, monkeypatch):
    """Two builds of one folder (two notebooks opened together): when the other build renames
    the same shard into place first, ours keeps theirs if it holds the same data, and names
    the shard if it does not."""
    import os

    from trussdesign.io import store as store_module

    meta = {"kind": "demo"}
    ours, theirs = ShardedStore(tmp_path / "ds", meta), ShardedStore(tmp_path / "ds", meta)
    arrays, _ = _task(0)
    real_rename = os.rename

    def racing(other_arrays):
        def rename(src, dst):  # the other build finishes the same shard first
            monkeypatch.setattr(store_module.os, "rename", real_rename)
            theirs.write_shard(0, other_arrays)
            real_rename(src, dst)  # raises: the folder exists and is not empty

        return rename

    monkeypatch.setattr(store_module.os, "rename", racing(arrays))
    ours.write_shard(0, arrays)
    assert ShardedStore(tmp_path / "ds").read(verify=True)["x"].shape == (5, 3)
    assert ours.done() == {0} and not list((tmp_path / "ds" / "shards").glob(".tmp-*"))
    other, _ = _task(1)
    monkeypatch.setattr(store_module.os, "rename", racing(other))
    with pytest.raises(StoreError, match="shard 0 .* another build, with different data"):
        ours.write_shard(0, arrays)

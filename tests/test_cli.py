"""The `trussdesign homogenize` command line: formats, results, one-line errors."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from trussdesign.cli import main
from trussdesign.core.homogenize import homogenize
from trussdesign.trusses import elementary

SC = {
    "cell": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
    "nodes": [[0, 0, 0]],
    "edges": [[0, 0, [1, 0, 0]], [0, 0, [0, 1, 0]], [0, 0, [0, 0, 1]]],
}


def run(tmp_path, payload, capsys, raw=None):
    src = tmp_path / "in.json"
    src.write_text(raw if raw is not None else json.dumps(payload))
    out = tmp_path / "out.json"
    rc = main(["homogenize", str(src), "-o", str(out)])
    err = capsys.readouterr().err
    return rc, (json.loads(out.read_text()) if rc == 0 else None), err


def test_octant_and_cell_structures(tmp_path, capsys):
    bcc = elementary("bcc").to_dict()
    payload = [bcc, dict(SC, relative_density=0.1, beam="euler-bernoulli")]
    rc, recs, _ = run(tmp_path, payload, capsys)
    assert rc == 0 and len(recs) == 2
    np.testing.assert_allclose(recs[0]["C"], homogenize(elementary("bcc")).C, rtol=1e-12)
    sc = recs[1]
    assert sc["C"][0][0] == pytest.approx(0.1 / 3)
    assert sc["E"] == pytest.approx([0.1 / 3] * 3) and sc["nu"] == pytest.approx([0] * 6, abs=1e-12)
    assert set(sc) == {"C", "radius", "E", "G", "nu", "K_V", "G_V", "A_U", "mechanism"}
    assert sc["mechanism"] is False and sc["A_U"] > 0


def test_single_structure_and_mechanism(tmp_path, capsys):
    rods = {"cell": SC["cell"], "nodes": [[0, 0, 0]], "edges": [[0, 0, [0, 0, 1]]]}
    rc, recs, err = run(tmp_path, rods, capsys)
    assert rc == 0 and recs[0]["mechanism"] is True and recs[0]["E"] is None
    assert "mechanism" in err


@pytest.mark.parametrize(
    "payload,raw,message",
    [
        (None, '{"cell": [1,', "malformed JSON"),
        ({"octant": {"nodes": [[0, 0, 0]], "edges": [[0, 0]]}, "colour": 1}, None, "unknown key"),
        ({**SC, "edges": [[0, 3, [1, 0, 0]]]}, None, "structure 0: strut 0 references node 3"),
        (
            [
                SC,
                {
                    "cell": SC["cell"],
                    "nodes": [[0, 0, 0], [0.5, 0.5, 0.5]],
                    "edges": [[0, 0, [1, 0, 0]], [1, 1, [0, 1, 0]]],
                },
            ],
            None,
            "structure 1",
        ),
        ({"octant": {"nodes": [[0, 0, 0], [2, 0, 0]], "edges": [[0, 1]]}}, None, "outside"),
        ({**SC, "beam": "cosserat"}, None, "beam must be"),
    ],
)
def test_bad_input_exits_nonzero_with_one_line(tmp_path, capsys, payload, raw, message):
    rc, _, err = run(tmp_path, payload, capsys, raw)
    assert rc == 2
    assert message in err and err.count("\n") == 1


def test_console_script_is_installed(tmp_path):
    """The ``trussdesign`` entry point installed beside this interpreter runs the CLI."""
    src = tmp_path / "in.json"
    src.write_text(json.dumps(SC))
    script = Path(sys.executable).parent / "trussdesign"
    assert script.is_file(), f"no console script at {script} (pip install -e . installs it)"
    exe = [str(script), "homogenize", str(src)]
    out = subprocess.run(exe, capture_output=True, text=True, check=True).stdout
    assert json.loads(out)[0]["C"][0][0] == pytest.approx(0.05)


def test_batched_parse_equals_one_by_one_and_names_the_bad_structure(tmp_path, capsys):
    """The batched octant parse builds the same trusses as :func:`parse_structure`, and a bad
    structure anywhere in a batch is named by its place in the file with the single-parse
    message (each check of ``Truss.from_positions`` and the connectivity check)."""
    from trussdesign.trusses import random_trusses
    from trussdesign.trusses.structures import load_structures, parse_structure

    items = [t.to_dict() for t in random_trusses(seed=5, count=40)]
    items[3]["relative_density"] = 0.1
    src = tmp_path / "in.json"
    src.write_text(json.dumps(items))
    batch = load_structures(src)
    for k, s in enumerate(batch):
        one = parse_structure(items[k], k)
        assert (s.geometry.adjacency == one.geometry.adjacency).all()
        assert (s.geometry.offsets == one.geometry.offsets).all() and s.options == one.options
        assert not s.geometry.adjacency.flags.writeable
    nodes = items[9]["octant"]["nodes"]
    breaks = {
        "outside the octant": lambda o: o["nodes"].__setitem__(0, [1.5, 0, 0]),
        "all map to candidate": lambda o: o["nodes"].__setitem__(1, list(o["nodes"][0])),
        f"edge references node {len(nodes) + 2}": lambda o: o["edges"].append([0, len(nodes) + 2]),
        "joins a node to itself": lambda o: o["edges"].append([1, 1]),
        "shape (n, 3)": lambda o: o["nodes"].__setitem__(2, [0.5, 0.5]),
        "shape (n, 2)": lambda o: o["edges"].append([0, 1, 2]),
        "must be a list of numbers": lambda o: o["nodes"].__setitem__(2, [0.5, "x", 0.5]),
        "integer node indices": lambda o: o["edges"].append([0, 1.5]),
        "connected components": lambda o: (
            o["nodes"].extend(free_pair),
            o["edges"].append([len(o["nodes"]) - 2, len(o["nodes"]) - 1]),
        ),
    }
    from trussdesign.trusses.octant import NODES

    free_pair = NODES[np.flatnonzero(~batch[9].geometry.used)[:2]].tolist()
    for message, damage in breaks.items():
        bad = json.loads(json.dumps(items))
        damage(bad[9]["octant"])
        src.write_text(json.dumps(bad))
        assert main(["homogenize", str(src)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: structure 9: ") and message in err, (message, err)


def test_homogenize_in_worker_processes_equals_one_process(tmp_path, monkeypatch):
    """Large inputs are split over forked workers; the records are the same as in one
    process, and a bad structure in a worker's part still names itself."""
    import trussdesign.cli as cli
    from trussdesign.trusses import random_trusses
    from trussdesign.trusses.structures import load_structures

    monkeypatch.setattr(cli, "PARALLEL_MIN", 10)
    src = tmp_path / "in.json"
    src.write_text(json.dumps([t.to_dict() for t in random_trusses(seed=2, count=40)]))
    structures = load_structures(src)
    one = cli.homogenize_records(structures, workers=1)
    two = cli.homogenize_records(structures, workers=2)
    assert [r.keys() for r in one] == [r.keys() for r in two]
    for a, b in zip(one, two, strict=True):
        np.testing.assert_allclose(a["C"], b["C"], rtol=1e-12, atol=1e-14)
        assert a["mechanism"] == b["mechanism"]


def test_mirror_struts_option(tmp_path, capsys):
    """--mirror-struts doubled (or the per-structure key) labels octant trusses with the struts
    in mirror planes counted once per image; an explicit cell refuses it"""
    octet = elementary("octet")
    src = tmp_path / "in.json"
    src.write_text(json.dumps([octet.to_dict(), {**octet.to_dict(), "mirror_struts": "doubled"}]))
    out = tmp_path / "out.json"
    assert main(["homogenize", str(src), "-o", str(out)]) == 0
    merged, doubled = json.loads(out.read_text())
    np.testing.assert_allclose(merged["C"], homogenize(octet).C, rtol=1e-12)
    np.testing.assert_allclose(doubled["C"], homogenize(octet, mirror_struts="doubled").C,
                               rtol=1e-12)  # fmt: skip
    assert main(["homogenize", str(src), "-o", str(out), "--mirror-struts", "doubled"]) == 0
    both = json.loads(out.read_text())
    np.testing.assert_allclose(both[0]["C"], doubled["C"], rtol=1e-12)
    src.write_text(json.dumps(SC))
    assert main(["homogenize", str(src), "--mirror-struts", "doubled"]) == 2
    assert "octant trusses" in capsys.readouterr().err
    src.write_text(json.dumps({**SC, "mirror_struts": "doubled"}))
    assert main(["homogenize", str(src)]) == 2
    assert "octant trusses" in capsys.readouterr().err


def test_a_closed_pipe_ends_the_command_quietly(tmp_path):
    """`trussdesign homogenize big.json | head -2`: no BrokenPipeError traceback"""
    src = tmp_path / "in.json"
    src.write_text(json.dumps([elementary("bcc").to_dict()] * 2000))
    cmd = f"{sys.executable} -m trussdesign.cli homogenize {src} --workers 1 | head -2"
    res = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=300)
    assert res.stdout.count("\n") == 2
    assert "Traceback" not in res.stderr and "BrokenPipe" not in res.stderr, res.stderr

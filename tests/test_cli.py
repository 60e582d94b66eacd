"""The `trussdesign homogenize` command line: formats, results, one-line errors."""

import json
import subprocess
import sys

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
    src = tmp_path / "in.json"
    src.write_text(json.dumps(SC))
    exe = [sys.executable, "-m", "trussdesign.cli", "homogenize", str(src)]
    out = subprocess.run(exe, capture_output=True, text=True, check=True).stdout
    assert json.loads(out)[0]["C"][0][0] == pytest.approx(0.05)

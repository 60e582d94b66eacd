"""The studies of ``make studies`` at ``ci`` size: each runs, writes its record under build/
(never results/ without --publish) and prints the table the docs are generated with."""

import json

import numpy as np

from trussdesign import studies
from trussdesign.networks.specimen import READOUTS


def test_extremes_study_relabels_the_same_trusses(capsys):
    assert studies.main(["extremes", "--scale", "ci", "--seeds", "0", "--workers", "1"]) == 0
    path = studies.study_path("extremes", "ci")
    rec = json.loads(path.read_text())
    assert not studies.study_path("extremes", "ci", published=True).is_file()
    assert [(r["mirror_struts"], r["seed"]) for r in rec["rows"]] == [("merged", 0), ("doubled", 0)]
    merged, doubled = (r["summary"] for r in rec["rows"])
    assert merged["n"] == doubled["n"] and merged["struts_median"] == doubled["struts_median"]
    assert merged["max_E22"] != doubled["max_E22"]  # the labels differ, not the trusses
    assert "| paper | doubled | 0 |" in capsys.readouterr().out


def test_readout_study_reads_every_readout_of_the_same_fe(capsys):
    assert studies.main(["readout", "--scale", "ci", "--tilings", "60"]) == 0
    rec = json.loads(studies.study_path("readout", "ci").read_text())
    assert set(rec["cells"]) == set(rec["tilings"]) == set(READOUTS)
    assert rec["tilings"]["paper"]["n"] == 60 and rec["_run"]["tilings"] == 60
    cells = rec["cells"]
    # a cell edge has 2 free of 4 nodes: the corner-counted two-edge range is half the two-edge
    np.testing.assert_allclose(
        cells["two-edge-all"]["nu"], np.multiply(0.5, cells["two-edge"]["nu"])
    )
    assert all(v["window_count"] >= 0 for v in rec["tilings"].values())
    assert "tilings in the Fig. 7 window" in capsys.readouterr().out

import atexit
import os
import shutil
import tempfile

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
# every figure a notebook saves must pass plot.figures.figure_problems (labels, colour bars,
# no blank axes): savefig raises, so the notebook test fails naming the figure
os.environ.setdefault("TRUSSDESIGN_FIGURE_CHECK", "raise")
# every notebook's controls (plot.widgets) run once with their initial values in batch runs
os.environ.setdefault("TRUSSDESIGN_CHECK_CONTROLS", "1")
# Isolation: the suite writes its data, build outputs and figures under a temporary root (set
# TRUSSDESIGN_ROOT to keep a cache between runs); the checkout stays as it was.
if "TRUSSDESIGN_ROOT" not in os.environ:
    _root = tempfile.mkdtemp(prefix="trussdesign-tests-")
    os.environ["TRUSSDESIGN_ROOT"] = _root
    atexit.register(shutil.rmtree, _root, ignore_errors=True)


import numpy as np
import pytest


@pytest.fixture(scope="session")
def cells():
    """60 random valid Deep-DRAM unit cells per Z_g group with their FE properties."""
    from trussdesign.networks import Z_GROUPS, random_designs, unit_cell_properties

    rng = np.random.default_rng(0)
    d = np.concatenate([random_designs(rng, e, 60) for e in Z_GROUPS.values()])
    return {"design": d, **unit_cell_properties(d)}

import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")


import numpy as np
import pytest


@pytest.fixture(scope="session")
def cells():
    """60 random valid Deep-DRAM unit cells per Z_g group with their FE properties."""
    from trussdesign.networks import Z_GROUPS, random_designs, unit_cell_properties

    rng = np.random.default_rng(0)
    d = np.concatenate([random_designs(rng, e, 60) for e in Z_GROUPS.values()])
    return {"design": d, **unit_cell_properties(d)}

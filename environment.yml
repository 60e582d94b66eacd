# Conda environment for users who prefer conda over the Makefile's venv.
# Same packages as pyproject.toml (a test checks this); versions as in constraints.txt.
name: trussdesign
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - numpy=2.4.6
  - scipy=1.17.1
  - scikit-learn=1.9.1
  - matplotlib=3.11.2
  - pyvista=0.49.3
  - manifold3d=4.0.0
  - jupytext=1.19.7
  - papermill=2.7.0
  - ipykernel=7.4.0
  - tqdm=4.70.1
  - dask=2026.11.0
  - distributed=2026.11.0
  - zarr=3.1.6
  - threadpoolctl=3.8.0
  - pytest=9.2.0
  - ruff=0.17.7
  - pip:
      # The CPU build of PyTorch; conda-forge names it "pytorch", pip "torch".
      - torch==2.13.0
      - -e .

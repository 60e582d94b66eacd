"""Scale presets: every size a notebook uses comes from here.

Three scales:

``ci``
    seconds per notebook; what ``make test`` runs. Numbers are noisy but must pass the
    tests' thresholds.
``default``
    meaningful figures on a 2-core laptop; all notebooks together within about an hour.
``paper``
    the papers' full sizes (965,736 trusses, 200 epochs, ...) for a GPU and a Dask cluster.

A notebook reads ``preset(scale)`` once and uses its fields; nothing else hard-codes a size.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

__all__ = ["Preset", "SCALES", "preset", "preset_table"]

SCALES = ("ci", "default", "paper")


@dataclass(frozen=True)
class Preset:
    """Sizes for one scale. Field docs give the paper's value where there is one."""

    scale: str
    #: relative densities sampled in the homogenization validation (log-spaced, 1e-3..0.3)
    fem_density_points: int
    #: trusses in the homogenization throughput benchmark
    bench_trusses: int
    #: points of the elastic-surface sphere mesh (theta x phi)
    surface_resolution: int
    #: trusses in the dataset (paper: 965,736)
    dataset_size: int
    #: the generator behind the dataset (:mod:`trussdesign.trusses.generators`): ``"authors"``
    #: (the scheme of the authors' scripts) at ``default`` and ``paper``, with
    #: ``dataset_mirror_struts`` ``"doubled"``: of the recipe study's two data sets, the one
    #: whose training extremes are closest to the paper's, with its recipe of least distance
    #: (:func:`~trussdesign.report.closest_recipe`, docs/truss_vae.md); ``"paper"`` (the
    #: paper's text, merged) at ``ci``, where the 300 trusses of the authors' scheme teach the
    #: VAE no offsets (free-offset R^2 at the training mean's, measured); notebook 02 builds
    #: the other generator's set beside it
    dataset_generator: str
    #: random streams of the paper generator's library stage
    #: (:func:`~trussdesign.trusses.dataset.build_dataset`): ``"shared"`` (one stream, chains in
    #: order in one process) at ``ci`` and ``default``, whose cached datasets it built;
    #: ``"per-chain"`` at ``paper``, whose 19,314 chains then run on the workers too (the
    #: 965,736-truss build: 8 min on 2 workers, measured)
    library_streams: str
    #: how the FE labels count the struts in mirror and cell planes
    #: (:func:`~trussdesign.core.homogenize.homogenize`): ``"merged"`` (one beam) or
    #: ``"doubled"`` (one per mirror image); the recipe study of ``make studies`` compares them
    dataset_mirror_struts: str
    #: structures in the property cloud of Fig. 1d (paper: 3,000)
    property_cloud: int
    #: VAE training epochs (paper: 200)
    vae_epochs: int
    #: VAE hidden-width multiplier relative to Supplementary Table 1 (paper: 1.0)
    vae_width: float
    #: VAE batch size and Adam learning rate (paper: 512 and 5e-4). Smaller scales have 10x
    #: (default) to 3,000x (ci) fewer trusses; a quarter of the batch at twice the rate gives
    #: them 4x the optimizer steps per epoch (the README gives the measured effect). At ``ci``
    #: (300 trusses), batch 32 at 2e-3 for 30 epochs is the least training after which encoded
    #: trusses decode to valid ones (10 epochs decode every truss to the same 8 struts), so
    #: that the ci runs of notebooks 04-06 exercise their FE checks
    vae_batch_size: int
    vae_lr: float
    #: the VAE recipe (:class:`~trussdesign.vae.training.VAEOptions`): ``"ours"`` or
    #: ``"authors"`` (the authors' public code); the recipe study of ``make studies`` compares
    vae_recipe: str
    #: notebook 03 trains the data x recipe study at this scale
    #: (:func:`~trussdesign.pipelines.vae.recipe_study`: three trainings more); where False
    #: (``default``, to keep ``make figures`` within its hour) it shows the study that
    #: ``make studies`` published
    vae_recipe_study: bool
    #: epochs of notebook 03's ablations (the other latent splits, lambda_recon = 5) and of
    #: the 8/32/8 reference they are compared with; ``vae_epochs`` at ``ci`` and ``paper``, 4
    #: at ``default`` (five trainings at the main model's 20 epochs took 44 of the main job's
    #: minutes)
    vae_ablation_epochs: int
    #: prior samples decoded for the validity score (paper: 1,000)
    vae_prior_samples: int
    #: inverse design: initial guesses and Adam steps (paper: 100 initial guesses)
    design_init: int
    design_steps: int
    #: FE-guided refinement after the gradient search (:func:`trussdesign.vae.inverse.refine`,
    #: not in the paper): rounds at each of its four neighbourhood radii
    design_refine_rounds: int
    #: points along latent traversals and interpolations (Fig. 3)
    path_points: int
    #: random-network unit cells per Z_g group before undersampling (paper: 1.2 million)
    randomnet_per_group: int
    #: unit cells kept by the balanced undersampling (paper: 81,569)
    randomnet_balanced: int
    #: unit cells tiled at every combinatorial size (paper: all 81,569)
    tiling_cells: int
    #: largest tiling size D; sizes are D1, D2 in {2, 4, ..., max} (paper: 20, 100 sizes)
    tiling_max: int
    #: training epochs of the Deep-DRAM forward model and of the CVAE (paper: 200 each)
    deepdram_epochs: int
    #: epochs of the forward model trained by the paper's protocol (the balanced undersample,
    #: learning rate 1e-4, ReLU output, no symmetry images; paper: 200)
    forward_paper_epochs: int
    cvae_epochs: int
    #: CVAE learning rate (paper: 1e-4). At ``ci`` (2,500 cells, a few hundred steps) 1e-4
    #: leaves the decoder at the bits' marginal frequencies, which threshold to the complete
    #: 42-strut grid, outside the design space; 1e-3 for 20 epochs decodes designs inside it
    cvae_lr: float
    #: test-set property vectors the CVAE is evaluated on (best of 100 candidates each)
    cvae_eval_targets: int
    #: (design, D1, D2) tiling specimens for the size-agnostic model, drawn without replacement
    #: from the balanced cells x the even sizes (paper: all 8,156,900 combinations)
    tiling_samples: int
    #: balanced cells tiled at every even size for the size-agnostic model under the paper's
    #: split (seen cells, unseen sizes: a random tenth of the tilings held out; paper: all
    #: 81,569 cells, whose tilings are then the same as ``tiling_samples``)
    size_split_cells: int
    #: cells and tiling samples re-tested under the other readings of the paper's loose places
    #: (shared boundary struts counted twice, crossing diagonals joined; notebook 07)
    loose_place_specimens: int
    #: CVAE candidates per target in the Deep-DRAM pipeline (paper: 10^5)
    deepdram_candidates: int
    #: best designs per heat-map size re-checked by FE (Fig. 5b)
    heatmap_fe_checks: int
    #: designs FE-analysed per group for the peak-stress study of Fig. 6 (paper: 1,000)
    stress_designs: int
    #: CVAE candidates at most for a Fig. 6 request that accepts fewer than
    #: ``stress_designs`` of ``deepdram_candidates`` (the paper takes its first 1,000 accepted)
    stress_candidates: int
    #: double-auxetic designs per size behind the probability maps of Fig. 7 (paper: 250)
    feature_designs: int
    #: FE runs of the guided search that fills Fig. 7's window from the CVAE's checked
    #: candidates where they fall short (``deepdram.design.refine_window``; 0: no search)
    window_refine_evals: int
    #: learning curves (notebook 11, beyond both papers). Truss VAE: training-set sizes (nested
    #: subsets of the preset's training split) at ``scaling_vae_steps`` optimizer steps, and
    #: the steps of ``scaling_vae_step_list`` on the whole training split (a size beyond the
    #: split is the whole split: the generators' splits differ); prior samples decoded per
    #: model for the validity
    scaling_vae_sizes: tuple
    scaling_vae_steps: int
    scaling_vae_step_list: tuple
    scaling_vae_prior: int
    #: training-set sizes (among ``scaling_vae_sizes``) trained again on the six axis
    #: permutations of the trusses at the same steps (:mod:`trussdesign.trusses.symmetry`)
    scaling_vae_augment_sizes: tuple
    #: Deep-DRAM forward model: training cells (nested subsets of the unit cells' training
    #: split) at ``scaling_forward_epochs``, and the epochs of ``scaling_epoch_list`` on the
    #: largest size (one training continued, evaluated at each); the CVAE: training cells at
    #: ``scaling_cvae_epochs``, each with the forward model of its size, evaluated on
    #: ``scaling_cvae_targets`` held-out balanced cells (best of 100, checked by FE); the
    #: CVAE's sizes are among the forward model's
    scaling_cells: tuple
    scaling_forward_epochs: int
    scaling_epoch_list: tuple
    scaling_cvae_sizes: tuple
    scaling_cvae_epochs: int
    scaling_cvae_targets: int


_PRESETS = {
    "ci": Preset(
        scale="ci",
        fem_density_points=5,
        bench_trusses=200,
        surface_resolution=24,
        dataset_size=300,
        dataset_generator="paper",
        library_streams="shared",
        dataset_mirror_struts="merged",
        property_cloud=300,
        vae_epochs=30,
        vae_width=0.25,
        vae_batch_size=32,
        vae_lr=2e-3,
        vae_recipe="ours",
        vae_recipe_study=True,
        vae_ablation_epochs=30,
        vae_prior_samples=100,
        design_init=8,
        design_steps=10,
        design_refine_rounds=2,
        path_points=3,
        randomnet_per_group=500,
        randomnet_balanced=1_000,
        tiling_cells=3,
        tiling_max=6,
        deepdram_epochs=30,
        forward_paper_epochs=10,
        cvae_epochs=60,
        cvae_lr=1e-3,
        cvae_eval_targets=20,
        tiling_samples=1_000,
        size_split_cells=12,
        loose_place_specimens=40,
        deepdram_candidates=500,
        heatmap_fe_checks=2,
        stress_designs=12,
        stress_candidates=500,
        feature_designs=30,
        window_refine_evals=3_000,
        scaling_vae_sizes=(60, 120, 240),
        scaling_vae_steps=60,
        scaling_vae_step_list=(20, 60),
        scaling_vae_prior=50,
        scaling_vae_augment_sizes=(60, 240),
        scaling_cells=(250, 500, 2_000),
        scaling_forward_epochs=10,
        scaling_epoch_list=(3, 10),
        scaling_cvae_sizes=(500, 2_000),
        scaling_cvae_epochs=40,
        scaling_cvae_targets=20,
    ),
    "default": Preset(
        scale="default",
        fem_density_points=12,
        bench_trusses=2000,
        surface_resolution=48,
        dataset_size=100_000,
        dataset_generator="authors",
        library_streams="shared",
        dataset_mirror_struts="doubled",
        property_cloud=3_000,
        vae_epochs=20,
        vae_width=0.5,
        vae_batch_size=128,
        vae_lr=1e-3,
        vae_recipe="ours",
        vae_recipe_study=False,
        vae_ablation_epochs=4,
        vae_prior_samples=1_000,
        design_init=100,
        design_steps=200,
        design_refine_rounds=15,
        path_points=7,
        randomnet_per_group=20_000,
        randomnet_balanced=10_000,
        tiling_cells=16,
        tiling_max=20,
        deepdram_epochs=30,
        forward_paper_epochs=200,
        cvae_epochs=20,
        cvae_lr=1e-4,
        cvae_eval_targets=500,
        tiling_samples=12_000,
        size_split_cells=120,
        loose_place_specimens=400,
        deepdram_candidates=10_000,
        heatmap_fe_checks=10,
        stress_designs=1_000,
        stress_candidates=500_000,
        feature_designs=250,
        window_refine_evals=40_000,
        scaling_vae_sizes=(1_000, 4_000, 16_000, 96_000),
        scaling_vae_steps=2_000,
        scaling_vae_step_list=(500, 2_000, 4_000),
        scaling_vae_prior=500,
        scaling_vae_augment_sizes=(4_000, 96_000),
        scaling_cells=(1_000, 4_000, 16_000, 80_000),
        scaling_forward_epochs=30,
        scaling_epoch_list=(10, 30, 60),
        scaling_cvae_sizes=(4_000, 16_000, 80_000),
        scaling_cvae_epochs=20,
        scaling_cvae_targets=300,
    ),
    "paper": Preset(
        scale="paper",
        fem_density_points=24,
        bench_trusses=20_000,
        surface_resolution=96,
        dataset_size=965_736,
        dataset_generator="authors",
        library_streams="per-chain",
        dataset_mirror_struts="doubled",
        property_cloud=3_000,
        vae_epochs=200,
        vae_width=1.0,
        vae_batch_size=512,
        vae_lr=5e-4,
        vae_recipe="ours",
        vae_recipe_study=True,
        vae_ablation_epochs=200,
        vae_prior_samples=1_000,
        design_init=100,
        design_steps=500,
        design_refine_rounds=30,
        path_points=9,
        randomnet_per_group=1_200_000,
        randomnet_balanced=81_569,
        tiling_cells=81_569,
        tiling_max=20,
        deepdram_epochs=200,
        forward_paper_epochs=200,
        cvae_epochs=200,
        cvae_lr=1e-4,
        cvae_eval_targets=8_157,
        tiling_samples=8_156_900,
        size_split_cells=81_569,
        loose_place_specimens=20_000,
        deepdram_candidates=100_000,
        heatmap_fe_checks=30,
        stress_designs=1_000,
        stress_candidates=1_000_000,
        feature_designs=250,
        window_refine_evals=40_000,
        scaling_vae_sizes=(10_000, 100_000, 961_736),
        scaling_vae_steps=40_000,
        scaling_vae_step_list=(4_000, 40_000, 375_800),
        scaling_vae_prior=1_000,
        scaling_vae_augment_sizes=(10_000, 961_736),
        scaling_cells=(4_000, 65_255, 1_000_000, 4_800_000),
        scaling_forward_epochs=200,
        scaling_epoch_list=(10, 30, 100),
        scaling_cvae_sizes=(4_000, 65_255, 1_000_000),
        scaling_cvae_epochs=200,
        scaling_cvae_targets=1_000,
    ),
}


def preset(scale: str) -> Preset:
    """The preset of ``scale`` (``"ci"``, ``"default"`` or ``"paper"``)."""
    try:
        return _PRESETS[scale]
    except KeyError:
        raise ValueError(f"unknown scale {scale!r}; expected one of {SCALES}") from None


def preset_table() -> list[dict]:
    """One row per field: ``{"field": name, "ci": ..., "default": ..., "paper": ...}``."""
    rows = []
    for f in fields(Preset):
        if f.name == "scale":
            continue
        rows.append({"field": f.name, **{s: asdict(_PRESETS[s])[f.name] for s in SCALES}})
    return rows

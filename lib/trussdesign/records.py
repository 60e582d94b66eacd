"""The record schema: every key a notebook records, what it holds and in which units.

A notebook's record (``results/<scale>/NN_topic.json``, written by
:class:`trussdesign.notebooks.Recorder`) is the contract between the notebook, the report
(:mod:`trussdesign.report`: the README's and ``docs/`` tables), the floors
(:data:`trussdesign.ledger.FLOORS`) and the notebook tests. :data:`RECORDS` defines it once:
the recorder refuses a key that is not here (so a typo, or a new number nobody described,
fails where it is written), the report refuses a record with keys that are not here, and the
tests check that every floor and every test expectation names a key that is here and that the
published records hold every key that is not marked optional. ``docs/records.md`` is
generated from it.

Keys beginning with ``_`` (``_run``: commit, scale, timings of the run) are the runner's, the
same in every record, and not listed. Moduli are relative to the base material (``E/E_s``,
``E/E_b``), stiffness-tensor entries in Voigt order 11, 22, 33, 23, 31, 12, times in seconds
of wall clock on the machine that ran the notebook.

Only plain Python here (no numpy): like the ledger, the schema sits below every other module.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Field", "RECORDS", "RecordKeyError", "fields", "check_key", "problems"]


@dataclass(frozen=True)
class Field:
    """One recorded key: ``doc`` says what it holds (shape, units); ``optional`` names when it
    is absent (``None``: always recorded)."""

    doc: str
    optional: str | None = None


class RecordKeyError(KeyError):
    """A key that the schema of its notebook does not define."""

    def __str__(self) -> str:  # KeyError would quote the whole message
        return str(self.args[0])


F = Field

#: notebook -> key -> :class:`Field`, in the order the notebook records them
RECORDS: dict[str, dict[str, Field]] = {
    "00_quickstart": {
        "n_preset_fields": F("number of settings of a scale preset shown in the table (int)"),
        "figures": F("file names of the figure the notebook saved (png and pdf)"),
    },
    "01_homogenization": {
        "fig1b_struts": F("struts of the example truss of Fig. 1b (int)"),
        "slopes": F(
            "log-log slope of stiffness against relative density per lattice and entry "
            "({'sc_C11': float, ...}; 1 stretch-, 2 bending-dominated)"
        ),
        "sc_C11_over_rho": F("simple cubic C11 / (E_s rho) at rho = 0.15 (closed form 1/3)"),
        "octet_affine_rel_error": F(
            "largest relative difference of the octet lattice's "
            "stiffness from the affine (stretch) bound at low density"
        ),
        "stiffness_table": F(
            "C (6 x 6, E_s units) per lattice and beam theory ({'sc/timoshenko': [[...]], ...})"
        ),
        "octant_vs_general_max_rel_diff": F(
            "largest relative difference between the octant "
            "and the general periodic solver over the sample"
        ),
        "bench": F(
            "homogenization rate: trusses per second (batched, general), per core, "
            "the speed-up per core over the paper's"
        ),
    },
    "02_design_space": {
        "n_trusses": F("trusses in the preset's dataset (int)"),
        "build_or_load_seconds": F("time to build or load the dataset (s)"),
        "counts": F(
            "generation counts: generated, kept, rejected by each filter, duplicates "
            "across shards (ints)"
        ),
        "library": F("elementary-lattice library entries the generator combined (int)"),
        "struts_mean": F("mean strut count per truss"),
        "fig1d_extremes": F("titles of the Fig. 1d panels: the dataset's extreme trusses"),
        "other_build_or_load_seconds": F(
            "time to build or load the other generator's population (s)"
        ),
        "generators": F(
            "population summary per generator ('paper', 'authors'): strut "
            "counts, long and crossing struts, property ranges"
        ),
        "authors_counts": F("generation counts of the authors' generator (as 'counts')"),
        "build_seconds": F("build time per generator (s; None when loaded from the cache)"),
        "paper_size": F("population summary per generator at the paper's dataset size"),
        "extremes_growth": F(
            "how each property extreme grows with the number of trusses, per "
            "generator ({'sizes': [...], quantile: [...]})"
        ),
        "ranges": F(
            "our extremes against the paper's Fig. 1d: max E22/E_s, min nu21, "
            "max K_V/G_V, per generator and FE strut count"
        ),
    },
    "03_vae_training": {
        "train_seconds": F("wall time of the main VAE's training (s)"),
        "samples_per_s": F("training throughput (trusses per second)"),
        "n_trusses": F("trusses of the dataset the VAE learnt from (int)"),
        "n_test": F("held-out test trusses (int)"),
        "test_metrics": F(
            "test-split scores: adjacency accuracy (all pairs, strut pairs), R^2 "
            "of positions, offsets and the 9 stiffness entries, with the trivial "
            "baselines on the same split"
        ),
        "ablation_epochs": F("epochs of each latent-split ablation (int)"),
        "latent_splits": F(
            "test scores per latent split topology/shared/geometry ('16/16/16', ...)"
        ),
        "supp_table3": F("Supplementary Table 3: scores per KL weight ({'1': {...}, '5': ...})"),
        "recipe_study": F(
            "the published recipe study's rows and the adopted data x recipe",
            optional="recorded where results/studies/ holds the scale's study",
        ),
    },
    "04_latent_space": {
        "active_dims": F("latent dimensions with mean posterior sigma below 0.5 (int)"),
        "validity_connected": F("fraction of prior samples decoding to one connected truss"),
        "validity_raw": F("fraction of prior samples valid by the data's design rules"),
        "validity_repaired": F("fraction valid after the post-processing repair"),
        "pca_explained": F("explained variance ratio of the first two principal components"),
        "neighbourhood_valid": F("valid decodings in the latent neighbourhood shown (int)"),
        "neighbourhood_distinct": F("distinct topologies among them (int)"),
        "neighbourhood_E1": F(
            "C11 (E_s units) of each valid neighbour",
            optional="recorded where the neighbourhood has a valid truss",
        ),
    },
    "05_latent_interpolation": {
        "traversals": F(
            "per latent block (topology, shared, geometry): fraction of valid "
            "points along the traversals and their property spread"
        ),
        "interpolation": F(
            "per pair and method (lerp, slerp): valid fraction and roughness of "
            "the property along the path"
        ),
    },
    "06_inverse_design": {
        "designs": F(
            "per objective (maximize-E22, minimize-nu21, maximize-KV/GV): best by "
            "FE, the training extreme, the distance beyond it (%), the design rules "
            "and FE strut count it was judged by"
        ),
    },
    "07_random_networks": {
        "design_count": F("designs of the Deep-DRAM design space (int)"),
        "valid_fraction": F("fraction of random cells that are valid networks, per Z_g"),
        "unit_cell_dataset_seconds": F("time to build or load the unit-cell dataset (s)"),
        "n_unit_cells": F("unit cells of the preset (int)"),
        "n_balanced": F("cells of the balanced undersample (int)"),
        "property_ranges": F("(min, max) of E11/E_b, E22/E_b, nu12, nu21 over the cells"),
        "tiling_samples_seconds": F("time to build or load the tiling sample (s)"),
        "n_tiling_samples": F("(cell, D1, D2) tilings of the sample (int)"),
        "hyperbolas": F(
            "Fig. 3b's shape per specimen kind (cells, tilings), default "
            "read-out: the range of nu12 nu21 and per quadrant the arms, the "
            "diagonal reach and 'inward' (< 1: the edge curves inwards)"
        ),
        "envelopes": F(
            "per specimen kind (cells, tilings) and read-out: E and nu ranges, "
            "double-auxetic fraction"
        ),
        "envelope_growth": F("per read-out: the median nu range over random subsets of N cells"),
        "envelope_extrapolated": F(
            "per read-out: that range fitted in log N and evaluated at the paper's 6 million cells"
        ),
        "loose_places_seconds": F("time of the loose-places comparison (s)"),
        "loose_places": F(
            "the effect of each loose place of the paper (crossings joined, "
            "shared struts doubled) on cells and tilings"
        ),
        "tiling_dataset_seconds": F("time to build or load the tiling dataset (s)"),
        "n_tilings": F("tilings of the dataset (int)"),
        "large_size_limits": F(
            "each property's D -> infinity limit along D1 = D2 = D (fit p_inf + c / D)"
        ),
        "bench": F(
            "FE rates: unit cells per second (batched) and 20 x 20 tilings per second, "
            "against the paper's"
        ),
    },
    "08_deepdram_generative": {
        "forward_r2": F("forward model's test R^2 (E11, E22, nu12, nu21)"),
        "forward_r2_overall": F("its variance-weighted overall R^2"),
        "forward_mae": F("its test mean absolute error per property"),
        "forward_mse": F("its test mean squared error per property"),
        "forward_r2_baseline": F("R^2 of the training mean on the same test split"),
        "forward_trainings": F(
            "our training and the paper's protocol (balanced cells): R^2 "
            "on their own splits and on the cells neither saw"
        ),
        "cvae": F(
            "CVAE scores: R^2 one design per target and best of 100 (by the forward "
            "model and by FE), valid and distinct designs, outside-design-space fraction"
        ),
        "cvae_paper_protocol": F("the same for the CVAE trained by the paper's protocol"),
        "confusion_matrix": F("requested (rows) against generated (columns) class (Fig. S9)"),
        "class_accuracy": F("fraction of generated designs in the requested class"),
        "double_auxetic_fraction_fe": F(
            "fraction of double-auxetic requests whose best "
            "design is double-auxetic by FE (Fig. 2b)"
        ),
        "table_s10": F(
            "Table S10: per novel design its target, FE properties and mean relative error (%)"
        ),
        "fig2c_distinct": F("whether the designs of Fig. 2c are distinct (bool)"),
        "novel_distance": F("largest distance of a novel design from the training cells"),
    },
    "09_deepdram_heatmaps": {
        "models_seconds": F("time to train or load the models (s)"),
        "size_agnostic_r2": F("size-agnostic model's test R^2 (E11, E22, nu12, nu21)"),
        "size_agnostic_r2_overall": F("its variance-weighted overall R^2"),
        "size_agnostic_r2_baseline": F("R^2 of the training mean on the same test split"),
        "n_tilings": F("tilings the size-agnostic model learnt from (int)"),
        "size_agnostic_train_seconds": F("its training wall time (s)"),
        "size_agnostic_seen_cells_fraction": F(
            "fraction of test tilings whose cell was seen in training"
        ),
        "size_agnostic_r2_by_cell": F("test R^2 on tilings of seen / never-seen cells"),
        "size_agnostic_paper_split": F(
            "the paper's split (seen cells, unseen sizes): R^2 per "
            "property, overall, uniform, the nearest-size "
            "look-up's, the error by tiling width and the variance "
            "within one cell's sizes"
        ),
        "generate_1e5_seconds": F("time for 10^5 CVAE candidates of one target (s)"),
        "single_design": F(
            "one target's design: candidates, valid, distinct, MSE by the model and by FE, time"
        ),
        "sweep": F("the 196-target sweep: targets, sizes, candidates, designs ranked, time"),
        "accepted_fraction": F(
            "per size ('D1xD2'): fraction of targets the model accepts (MSE < 0.1)"
        ),
        "fe_accepted_fraction": F("per size: fraction of targets whose best design the FE accepts"),
        "fe_confirms_model": F("fraction of the model's accepted targets the FE accepts too"),
        "mirror_agreement": F(
            "symmetry of the accepted region about nu12 = nu21 for the "
            "largest square and slender sizes"
        ),
        "fe_check": F(
            "FE of sampled accepted designs: accepted and within-tolerance "
            "fractions, median MSE by model and FE"
        ),
        "model_within_tolerance_fraction": F(
            "per size: fraction of targets within the per-property tolerances by the model"
        ),
    },
    "10_deepdram_stress_and_features": {
        "stress": F(
            "Fig. 6 per size: designs accepted and analysed, the peak von Mises "
            "difference at similar MSE (%)"
        ),
        "stl_bytes": F("size of the exported 2.5D STL (bytes)"),
        "fig4b": F("Fig. 4b per size: the shown design and its properties by FE"),
        "fig4b_distinct_designs": F("distinct designs among them (int)"),
        "features": F(
            "Fig. 7 per size: candidates checked, designs confirmed in the window "
            "(by CVAE, by the guided search), used for the maps, their nu range"
        ),
        "dominant": F(
            "Fig. 7e/f per size and zone: the representative and dominant "
            "structures, whether connected and inside the window"
        ),
    },
    "11_scaling": {
        "vae": F(
            "the truss VAE's scores against training-set size and steps, the fitted "
            "trends and their values at the paper's size"
        ),
        "augmentation": F("VAE scores with and without symmetry augmentation per size"),
        "forward_balanced_test": F(
            "the forward model on balanced test cells: epochs, training cells, R^2"
        ),
        "deepdram": F(
            "the Deep-DRAM models' scores against cells and epochs, trends and "
            "their values at the paper's size"
        ),
        "closes_with_scale": F("per metric: whether the trend reaches the paper's value (bool)"),
        "train_seconds_total": F("wall time of every training of the curves (s)"),
    },
}

del F


def fields(notebook: str) -> dict[str, Field]:
    """The schema of ``notebook`` (``"07_random_networks"``); KeyError naming the known ones."""
    try:
        return RECORDS[notebook]
    except KeyError:
        raise RecordKeyError(f"no record schema for notebook {notebook!r}; the notebooks: "
                             f"{', '.join(RECORDS)}") from None  # fmt: skip


def check_key(notebook: str, key: str) -> None:
    """Raise :class:`RecordKeyError` unless ``key`` (or the first part of a dotted path such
    as ``"test_metrics.r2_stiffness"``) is a key of ``notebook``'s record."""
    top = key.split(".", 1)[0]
    if top.startswith("_"):
        return
    if top not in fields(notebook):
        raise RecordKeyError(f"{notebook} records no key {top!r}: add it to "
                             f"trussdesign.records.RECORDS with what it holds")  # fmt: skip


def problems(notebook: str, record: dict, complete: bool = True) -> list[str]:
    """What is wrong with ``record`` as ``notebook``'s: keys the schema does not define, and
    (``complete``) keys it requires that are missing. Empty: the record fits."""
    schema = fields(notebook)
    keys = {k for k in record if not k.startswith("_")}
    out = [f"{notebook}: unknown key {k!r}" for k in sorted(keys - set(schema))]
    if complete:
        out += [f"{notebook}: missing key {k!r}" for k, f in schema.items()
                if f.optional is None and k not in keys]  # fmt: skip
    return out

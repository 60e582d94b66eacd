"""Shared machine-learning pieces (torch, scikit-learn): networks (:mod:`.nn`), the one
training loop with checkpoints and resume (:mod:`.train`), splits and scalers (:mod:`.data`)
and metrics (:mod:`.metrics`), learning curves (:mod:`.scaling`)."""

from .data import (
    fit_standard_scaler,
    scaler_from_dict,
    scaler_inverse,
    scaler_to_dict,
    seeded_split,
)
from .metrics import bit_f1, r2_columns, regression_metrics
from .nn import kl_divergence, mlp, scaled_widths
from .scaling import PowerLaw, epochs_for_steps, fit_power_law, nested_subset
from .train import TrainConfig, cyclical_beta, fit, load_weights, pick_device, save_weights

__all__ = [
    "fit_standard_scaler",
    "scaler_from_dict",
    "scaler_inverse",
    "scaler_to_dict",
    "seeded_split",
    "bit_f1",
    "r2_columns",
    "regression_metrics",
    "kl_divergence",
    "mlp",
    "scaled_widths",
    "TrainConfig",
    "cyclical_beta",
    "fit",
    "load_weights",
    "pick_device",
    "save_weights",
    "PowerLaw",
    "epochs_for_steps",
    "fit_power_law",
    "nested_subset",
]

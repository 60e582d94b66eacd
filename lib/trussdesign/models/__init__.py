"""Torch models: :mod:`.vae` (the truss VAE with its property predictor), :mod:`.deepdram`
(forward, size-agnostic and CVAE networks of Pahlavani et al.)."""

from .vae import (
    PropertyScaler,
    TrussVAE,
    VAEConfig,
    feature_mask,
    kl_divergence,
    mlp,
    node_presence,
)

__all__ = [
    "TrussVAE",
    "VAEConfig",
    "PropertyScaler",
    "kl_divergence",
    "mlp",
    "node_presence",
    "feature_mask",
]

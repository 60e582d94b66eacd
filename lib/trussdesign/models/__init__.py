"""Torch models: :mod:`.vae` (the truss VAE with its property predictor), :mod:`.deepdram`
(forward, size-agnostic and CVAE networks of Pahlavani et al.)."""

from .vae import PropertyScaler, TrussVAE, VAEConfig, kl_divergence, mlp

__all__ = ["TrussVAE", "VAEConfig", "PropertyScaler", "kl_divergence", "mlp"]

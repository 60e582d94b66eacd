"""Network pieces shared by every model of the package (torch)."""

from __future__ import annotations

import torch
from torch import nn

__all__ = ["mlp", "kl_divergence", "scaled_widths", "normal_like"]


def scaled_widths(hidden, width: float) -> tuple:
    """Hidden-layer widths multiplied by ``width`` (rounded, at least 8 each)."""
    return tuple(max(8, int(round(h * width))) for h in hidden)


def mlp(n_in: int, hidden, n_out: int, bias: bool = True) -> nn.Sequential:
    """Fully connected ReLU network ``n_in -> hidden... -> n_out`` (linear output); ``bias``
    False leaves every layer without one."""
    layers, prev = [], n_in
    for h in hidden:
        layers += [nn.Linear(prev, h, bias=bias), nn.ReLU()]
        prev = h
    layers.append(nn.Linear(prev, n_out, bias=bias))
    return nn.Sequential(*layers)


def kl_divergence(mu, logvar) -> torch.Tensor:
    """``KL(N(mu, diag(exp(logvar))) || N(0, I))`` per sample (Zheng et al. eq. 5): (B,)."""
    return 0.5 * (logvar.exp() + mu**2 - 1.0 - logvar).sum(dim=-1)


def normal_like(x: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
    """Standard normal noise of ``x``'s shape, dtype and device, drawn from ``generator``.

    A generator lives on one device; the noise is drawn there and moved to ``x``'s device, so
    that a CPU generator (the training loop's, saved with each checkpoint) drives a model on
    CUDA and the same seed gives the same noise on every device."""
    if generator is None:
        return torch.randn_like(x)
    eps = torch.randn(x.shape, generator=generator, dtype=x.dtype, device=generator.device)
    return eps.to(x.device)

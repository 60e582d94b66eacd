"""Deep-DRAM networks (Pahlavani et al. 2023), torch modules only.

* :func:`forward_model` - unit-cell elastic properties model: 42 bits -> (E11, E22, nu12, nu21)
  scaled to [0, 1], hidden 500-376-252-128, ReLU.
* :func:`size_agnostic_model` - (42 bits, D1, D2) -> the four properties of the tiling, hidden
  512-428-343-258-174-89, ReLU.
* :class:`CVAE` - recognition (design, properties) -> latent (8), hidden 512-260; reconstruction
  (latent, properties) -> 42 bit probabilities (sigmoid), hidden 260-512.

The paper lists ReLU for the output layers of the regressors and of the recognition network;
here those outputs are linear by default (a ReLU would clip the latent mean and log-variance
at zero and block gradients of targets at the lower end of the [0, 1] scale); the forward
model takes the paper's ReLU output as an option (``output="relu"``, the paper's protocol of
:func:`trussdesign.pipelines.deepdram.deepdram_models`).
"""

from __future__ import annotations

import torch
from torch import nn

from ..ml.nn import mlp, normal_like, scaled_widths

__all__ = [
    "forward_model",
    "size_agnostic_model",
    "CVAE",
    "FORWARD_HIDDEN",
    "SIZE_HIDDEN",
    "OUTPUTS",
]

FORWARD_HIDDEN = (500, 376, 252, 128)
SIZE_HIDDEN = (512, 428, 343, 258, 174, 89)


#: the output layers of the regressors (:func:`forward_model`): ``"linear"`` (ours) or
#: ``"relu"`` (the paper's, on MinMax-scaled targets)
OUTPUTS = ("linear", "relu")


def forward_model(width: float = 1.0, output: str = "linear") -> nn.Sequential:
    """The unit-cell elastic properties model; ``output`` (:data:`OUTPUTS`): its last layer."""
    if output not in OUTPUTS:
        raise ValueError(f"output must be one of {OUTPUTS}, got {output!r}")
    net = mlp(42, scaled_widths(FORWARD_HIDDEN, width), 4)
    return nn.Sequential(*net, nn.ReLU()) if output == "relu" else net


def size_agnostic_model(width: float = 1.0) -> nn.Sequential:
    return mlp(44, scaled_widths(SIZE_HIDDEN, width), 4)


class CVAE(nn.Module):
    def __init__(self, latent: int = 8, hidden=(512, 260), width: float = 1.0, n_props: int = 4):
        super().__init__()
        h = scaled_widths(hidden, width)
        self.latent = latent
        self.recognition = mlp(42 + n_props, h, 2 * latent)
        self.reconstruction = mlp(latent + n_props, tuple(reversed(h)), 42)

    def encode(self, x, y):
        return self.recognition(torch.cat([x, y], dim=-1)).chunk(2, dim=-1)

    def decode(self, z, y):
        """Bit logits (B, 42)."""
        return self.reconstruction(torch.cat([z, y], dim=-1))

    def forward(self, x, y, generator=None):
        mu, logvar = self.encode(x, y)
        z = mu + normal_like(mu, generator) * torch.exp(0.5 * logvar) if self.training else mu
        return {"mu": mu, "logvar": logvar, "logits": self.decode(z, y)}

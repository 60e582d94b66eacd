"""The truss VAE of Zheng et al. (2023): two encoders, an overlapping latent embedding, two
decoders and a property predictor on the latent mean (torch modules only).

Shapes: ``a`` (B, 378) adjacency upper triangle with diagonal (0/1), ``x`` (B, 27) node
features (natural-coordinate offsets in [-0.5, 0.5]), properties (B, 9) standardized per component
(:func:`trussdesign.ml.data.fit_standard_scaler` on the training split: the components differ
by orders of magnitude, shear and off-diagonal terms are often 10-100x smaller than C1111, so
an unscaled squared error would train only the largest; logarithms are no option since
off-diagonal components can be negative; R^2 is unchanged by the linear map).

Latent layout (main text eq. 3, Supplementary eqs. 7-8): the adjacency encoder outputs
``d_A = topo + shared`` means and log-sigmas, the node encoder ``d_x = shared + geom``; the
latent ``z`` (``d = topo + shared + geom``) concatenates the topology-specific part, the mean of
the two encoders' shared parts, and the geometry-specific part. The adjacency decoder reads
``z[:topo + shared]``, the node decoder ``z[topo:]``. Default 8 / 32 / 8 (d = 48).

Node features of nodes that carry no strut are undefined (our generator leaves its random
offset draws there, about half of all features): :meth:`TrussVAE.encode` multiplies the features
by the node presence read off the adjacency input (:func:`node_presence`; exact for 0/1
input, soft for decoded probabilities), and the training loss ignores them, so the latent spends
nothing on geometry that does not exist.

Supplementary Table 1 lists the connectivity input as 278 values; the upper triangle of a 27 x
27 matrix with its diagonal has 378, which is what we use (the diagonal is always 0 and costs
nothing).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn

from ..ml.nn import mlp, normal_like, scaled_widths
from ..trusses.octant import FEATURE_INDEX, N_NODES, TRIU

__all__ = ["VAEConfig", "TrussVAE", "AuthorsTrussVAE", "build_vae", "node_presence", "feature_mask"]


def _row_index() -> np.ndarray:
    """(27, 26): for each node, the positions in the 378-vector of its pairs with the others."""
    pos = {(int(i), int(j)): k for k, (i, j) in enumerate(zip(*TRIU, strict=True))}
    return np.array(
        [[pos[min(i, j), max(i, j)] for j in range(N_NODES) if j != i] for i in range(N_NODES)]
    )


_ROWS = torch.as_tensor(_row_index())
_FEATURE_NODE = torch.as_tensor(FEATURE_INDEX[:, 0])


def node_presence(a) -> torch.Tensor:
    """Node presence from an adjacency vector: (B, 378) 0/1 or probabilities -> (B, 27), the
    largest of each node's 26 pair entries (1 where the node carries a strut, for 0/1 input)."""
    return a[:, _ROWS.to(a.device)].amax(dim=-1)


def feature_mask(a) -> torch.Tensor:
    """(B, 378) adjacency vector -> (B, 27) presence of the node each node feature belongs to."""
    return node_presence(a)[:, _FEATURE_NODE.to(a.device)]


@dataclass(frozen=True)
class VAEConfig:
    """Architecture (Supplementary Table 1 at ``width = 1``)."""

    topo: int = 8
    shared: int = 32
    geom: int = 8
    enc_a: tuple = (512, 512, 512, 128)
    enc_x: tuple = (640, 640, 640, 512)
    dec_a: tuple = (128, 512, 512, 512)
    dec_x: tuple = (256, 512, 640, 640)
    predictor: tuple = (400, 800, 1000, 400, 400, 200)
    width: float = 1.0
    #: ``"ours"`` (:class:`TrussVAE`) or ``"authors"`` (:class:`AuthorsTrussVAE`); the widths
    #: above are those of ``"ours"``, the authors' model has its own
    recipe: str = "ours"
    n_adjacency: int = 378
    n_features: int = 27
    n_properties: int = 9

    @property
    def d(self) -> int:
        return self.topo + self.shared + self.geom

    def scaled(self, dims) -> tuple:
        return scaled_widths(dims, self.width)

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict) -> VAEConfig:
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})

    @classmethod
    def authors(cls, topo=8, shared=32, geom=8, width=1.0) -> VAEConfig:
        """The architecture of the authors' public code (``models/model.py`` of
        li-zhengz/UnifyingTrussDesignSpace): the node decoder narrows 640, 640, 512, 256 (ours
        widens), the predictor starts with a layer as wide as the latent."""
        return cls(
            topo=topo,
            shared=shared,
            geom=geom,
            width=width,
            recipe="authors",
            dec_x=(640, 640, 512, 256),
            predictor=(400, 800, 1000, 400, 400, 200),
        )


class TrussVAE(nn.Module):
    def __init__(self, config: VAEConfig = VAEConfig()):
        super().__init__()
        c = self.config = config
        d_a, d_x = c.topo + c.shared, c.shared + c.geom
        self.enc_a = mlp(c.n_adjacency, c.scaled(c.enc_a), 2 * d_a)
        self.enc_x = mlp(c.n_features, c.scaled(c.enc_x), 2 * d_x)
        self.dec_a = mlp(d_a, c.scaled(c.dec_a), c.n_adjacency)
        self.dec_x = mlp(d_x, c.scaled(c.dec_x), c.n_features)
        self.predictor = mlp(c.d, c.scaled(c.predictor), c.n_properties)

    # -------------------------------------------------------------- encoder / latent
    def encode(self, a, x):
        """``mu, logvar`` of the overlapping embedding, each (B, d); features of absent nodes
        are zeroed first (:func:`feature_mask`)."""
        mu_a, lv_a = self.enc_a(a).chunk(2, dim=-1)
        mu_x, lv_x = self.enc_x(x * feature_mask(a)).chunk(2, dim=-1)
        return self._merge(mu_a, mu_x), self._merge(lv_a, lv_x)

    def _merge(self, pa, px):
        """The overlapping embedding of the two encoders' outputs: (B, d_A), (B, d_x) -> (B, d)
        (topology-specific, the mean of the shared parts, geometry-specific)."""
        c = self.config
        shared = 0.5 * (pa[:, c.topo :] + px[:, : c.shared])
        return torch.cat([pa[:, : c.topo], shared, px[:, c.shared :]], dim=-1)

    @staticmethod
    def reparameterize(mu, logvar, generator: torch.Generator | None = None):
        """``z = mu + eps * sigma``, one epsilon per latent dimension (main text eq. 2)."""
        return mu + normal_like(mu, generator) * torch.exp(0.5 * logvar)

    # -------------------------------------------------------------- decoder / predictor
    def decode(self, z):
        """``adjacency logits`` (B, 378) and node features (B, 27) in [-0.5, 0.5]."""
        c = self.config
        logits = self.dec_a(z[:, : c.topo + c.shared])
        feats = 0.5 * torch.tanh(self.dec_x(z[:, c.topo :]))
        return logits, feats

    def predict(self, mu):
        """Scaled stiffness predicted from the latent (mean)."""
        return self.predictor(mu)

    def forward(self, a, x, generator=None):
        mu, logvar = self.encode(a, x)
        z = self.reparameterize(mu, logvar, generator) if self.training else mu
        logits, feats = self.decode(z)
        return {"mu": mu, "logvar": logvar, "z": z, "logits": logits, "features": feats,
                "properties": self.predict(mu)}  # fmt: skip


def _xavier(m: nn.Module) -> None:
    if isinstance(m, nn.Linear):
        nn.init.xavier_uniform_(m.weight)
        if m.bias is not None:
            nn.init.zeros_(m.bias)


class AuthorsTrussVAE(TrussVAE):
    """The VAE as the authors' public code builds it (``recipe="authors"``), with the interface
    of :class:`TrussVAE` (so decoding, evaluation and inverse design take either).

    What differs from :class:`TrussVAE`, read from ``models/model.py``:

    * each encoder ends in ``d_A`` (``d_x``) units followed by two linear heads of that width
      for the mean and the log-variance (ours: one layer of twice the width, the same map);
    * the reparameterization uses ``sigma = exp(logvar)`` (not ``exp(logvar / 2)``) and ONE
      standard-normal draw per sample, broadcast over every latent dimension;
    * node features ``sigmoid(h) - 0.5`` (ours ``tanh(h) / 2``, the same range);
    * the property predictor ``d -> d -> 400 -> 800 -> 1000 -> 400 -> 400 -> 200 -> 9``
      without biases, on raw stiffness (see :func:`~trussdesign.vae.training.authors_loss`);
    * Xavier-uniform weights, zero biases.

    Features of nodes without struts are zeroed in the input as in :class:`TrussVAE`: our
    generator leaves random draws there, where the authors' data presumably hold zeros.
    """

    def __init__(self, config: VAEConfig | None = None):
        nn.Module.__init__(self)
        c = self.config = config or VAEConfig.authors()
        d_a, d_x = c.topo + c.shared, c.shared + c.geom
        self.enc_a = mlp(c.n_adjacency, c.scaled(c.enc_a), d_a)
        self.enc_x = mlp(c.n_features, c.scaled(c.enc_x), d_x)
        self.heads_a = nn.ModuleList([nn.Linear(d_a, d_a), nn.Linear(d_a, d_a)])
        self.heads_x = nn.ModuleList([nn.Linear(d_x, d_x), nn.Linear(d_x, d_x)])
        self.dec_a = mlp(d_a, c.scaled(c.dec_a), c.n_adjacency)
        self.dec_x = mlp(d_x, c.scaled(c.dec_x), c.n_features)
        self.predictor = mlp(c.d, (c.d, *c.scaled(c.predictor)), c.n_properties, bias=False)
        self.apply(_xavier)

    def encode(self, a, x):
        h_a = self.enc_a(a)
        h_x = self.enc_x(x * feature_mask(a))
        (mu_a, lv_a), (mu_x, lv_x) = ([h(v) for h in heads] for heads, v in
                                      ((self.heads_a, h_a), (self.heads_x, h_x)))  # fmt: skip
        return self._merge(mu_a, mu_x), self._merge(lv_a, lv_x)

    @staticmethod
    def reparameterize(mu, logvar, generator: torch.Generator | None = None):
        """``z = mu + eps * exp(logvar)`` with one ``eps`` per sample for all dimensions."""
        eps = normal_like(mu[:, :1], generator)
        return mu + eps * torch.exp(logvar)

    def decode(self, z):
        c = self.config
        logits = self.dec_a(z[:, : c.topo + c.shared])
        feats = torch.sigmoid(self.dec_x(z[:, c.topo :])) - 0.5
        return logits, feats


def build_vae(config: VAEConfig) -> TrussVAE:
    """The model of a config: :class:`TrussVAE` or, for ``recipe="authors"``,
    :class:`AuthorsTrussVAE`."""
    if config.recipe == "ours":
        return TrussVAE(config)
    if config.recipe == "authors":
        return AuthorsTrussVAE(config)
    raise ValueError(f"unknown VAE recipe {config.recipe!r}; expected 'ours' or 'authors'")

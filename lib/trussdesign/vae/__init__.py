"""The truss VAE of Zheng, Kumar & Kochmann (2023) and everything done with it.

* :mod:`.model` - the two encoders, the overlapping latent space, two decoders, the predictor;
* :mod:`.training` - split, loss (eq. 4; or the authors' code's), options, resumable training;
* :mod:`.evaluate` - reconstruction, prediction and validity metrics;
* :mod:`.decode` - latent points to repaired, FE-checked trusses;
* :mod:`.latent` - traversals, slerp/lerp, neighbourhoods;
* :mod:`.inverse` - gradient-based inverse design, FE-guided refinement, the one pipeline.
"""

from .decode import Decoded, decode_and_homogenize, decode_trusses, repair
from .evaluate import evaluate_vae, prior_samples
from .inverse import InverseDesign, inverse_design
from .model import AuthorsTrussVAE, TrussVAE, VAEConfig, build_vae
from .training import VAEOptions, load_vae, train_vae

__all__ = [
    "Decoded",
    "decode_and_homogenize",
    "decode_trusses",
    "repair",
    "evaluate_vae",
    "prior_samples",
    "InverseDesign",
    "inverse_design",
    "TrussVAE",
    "AuthorsTrussVAE",
    "build_vae",
    "VAEConfig",
    "VAEOptions",
    "load_vae",
    "train_vae",
]

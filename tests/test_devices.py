"""Every training and inference path on every device at hand: CPU always, CUDA where present
(no test needs a GPU). A model trains on the device, comes back to the CPU, and predicts,
generates and decodes there; a CPU generator drives the noise on any device."""

import numpy as np
import pytest
import torch

from trussdesign.deepdram.training import (
    best_of,
    generate,
    predict,
    train_cvae,
    train_forward,
    train_size_agnostic,
)
from trussdesign.ml import pick_device
from trussdesign.ml.nn import normal_like
from trussdesign.networks.specimen import PROPERTY_NAMES
from trussdesign.trusses.dataset import build_dataset, load_dataset
from trussdesign.vae.decode import decode_trusses
from trussdesign.vae.training import VAEOptions, train_vae

DEVICES = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])


def test_device_setting_from_the_environment(monkeypatch):
    monkeypatch.setenv("TRUSSDESIGN_DEVICE", "cpu")
    assert pick_device() == torch.device("cpu")
    assert pick_device("meta") == torch.device("meta")  # an explicit device wins
    monkeypatch.delenv("TRUSSDESIGN_DEVICE")
    assert pick_device().type == ("cuda" if torch.cuda.is_available() else "cpu")


@pytest.mark.parametrize("device", DEVICES)
def test_noise_from_a_cpu_generator_is_the_same_on_every_device(device):
    x = torch.zeros(4, 3, device=device)
    a = normal_like(x, torch.Generator().manual_seed(3))
    b = normal_like(torch.zeros(4, 3), torch.Generator().manual_seed(3))
    assert a.device.type == device
    torch.testing.assert_close(a.cpu(), b)


@pytest.mark.parametrize("device", DEVICES)
def test_deepdram_models_train_on_the_device_and_come_back(cells, tmp_path, device):
    fwd, sc, info = train_forward(cells, tmp_path / "f", epochs=2, width=0.1, device=device)
    assert info["metrics"]["device"].startswith(device)
    cv, cinfo = train_cvae(cells, fwd, sc, tmp_path / "c", epochs=2, width=0.1, device=device)
    assert cinfo["metrics"]["device"].startswith(device)
    for m in (fwd, cv):  # both back on the CPU, the frozen forward model included
        assert {p.device.type for p in m.parameters()} == {"cpu"}
    targets = np.array([[0.03, 0.03, 0.1, 0.1]])
    designs, valid = generate(cv, sc, targets, 20)
    best, pred, mse = best_of(fwd, sc, targets, designs, valid)
    assert designs.shape == (1, 20, 42) and np.isfinite(predict(fwd, sc, designs[0])).all()
    tilings = {"design": cells["design"][:200], "D1": np.full(200, 2), "D2": np.full(200, 4),
               **{k: cells[k][:200] for k in PROPERTY_NAMES}}  # fmt: skip
    m, _, sinfo = train_size_agnostic(tilings, tmp_path / "s", epochs=2, width=0.1,
                                      device=device)  # fmt: skip
    assert sinfo["metrics"]["device"].startswith(device) and np.isfinite(sinfo["test"]["r2"]).all()


@pytest.mark.parametrize("device", DEVICES)
def test_truss_vae_trains_on_the_device_and_decodes(tmp_path, device):
    build_dataset(tmp_path / "d", 120, seed=2, chains=10, shard_size=120, workers=1,
                  progress=False)  # fmt: skip
    data = {**load_dataset(tmp_path / "d"), "folder": tmp_path / "d"}
    options = VAEOptions(latent=(2, 4, 2), epochs=2, width=0.05)
    model, scaler, info = train_vae(data, tmp_path / "run", options, "t", False, device)
    assert info["metrics"]["device"].startswith(device)
    assert {p.device.type for p in model.parameters()} == {"cpu"}
    assert len(decode_trusses(model, torch.zeros(3, 8))) == 3

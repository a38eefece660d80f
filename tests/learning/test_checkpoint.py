"""Checkpoints (safetensors plus JSON), their validation, export, and the bundled and archived networks."""

import json

import numpy as np
import pytest

import torch

from airl.learning import CheckpointError, NetConfig, PanNet, load_checkpoint, save_checkpoint

from tests.helpers import images, small_net


def test_checkpoint_round_trip(tmp_path):
    net = small_net(seed=3)
    stem = save_checkpoint(tmp_path / "net", net, {"epoch": 7})
    loaded = load_checkpoint(str(stem) + ".safetensors")
    assert loaded.info == {"epoch": 7}
    x, s = torch.from_numpy(images(2)), torch.rand(2, 4) * 50
    torch.testing.assert_close(loaded(x, s), net(x, s), rtol=0, atol=0)
    half = load_checkpoint(save_checkpoint(tmp_path / "half", net, half=True))
    torch.testing.assert_close(half(x, s), net(x, s), rtol=2e-2, atol=2e-2)
    assert (tmp_path / "half.safetensors").stat().st_size < 0.6 * (tmp_path / "net.safetensors").stat().st_size
    assert not list(tmp_path.glob("*.tmp"))


def test_bad_checkpoints_give_clear_errors(tmp_path):
    stem = save_checkpoint(tmp_path / "net", small_net())
    meta = json.loads((tmp_path / "net.json").read_text())
    meta["config"]["width"] = 0.25
    (tmp_path / "wide.json").write_text(json.dumps(meta))
    (tmp_path / "wide.safetensors").write_bytes((tmp_path / "net.safetensors").read_bytes())
    with pytest.raises(CheckpointError, match="do not match the config.*conv1.weight: shape"):
        load_checkpoint(tmp_path / "wide")
    data = (tmp_path / "net.safetensors").read_bytes()
    (tmp_path / "cut.safetensors").write_bytes(data[: len(data) // 2])
    (tmp_path / "cut.json").write_text((tmp_path / "net.json").read_text())
    with pytest.raises(CheckpointError, match="truncated or corrupt"):
        load_checkpoint(tmp_path / "cut")
    with pytest.raises(CheckpointError, match="missing"):
        load_checkpoint(tmp_path / "nothing")
    (tmp_path / "foreign.json").write_text('{"format": "keras"}')
    with pytest.raises(CheckpointError, match="not an airl checkpoint"):
        load_checkpoint(tmp_path / "foreign")
    assert stem.exists() is False and (tmp_path / "net.safetensors").exists()


def test_export_halves_a_checkpoint(tmp_path):
    from airl.learning.pretrained import export

    net = small_net(seed=2)
    save_checkpoint(tmp_path / "full", net, {"epoch": 3})
    stem = export(tmp_path / "full", tmp_path / "half", {"command": "airl train ..."})
    loaded = load_checkpoint(stem)
    assert loaded.info == {"epoch": 3, "command": "airl train ..."}
    x = torch.from_numpy(images(1))
    torch.testing.assert_close(loaded(x, torch.zeros(1, 4)), net(x, torch.zeros(1, 4)), rtol=2e-2, atol=2e-2)


def test_the_bundled_weights_load_and_see_the_borders():
    import airl
    from airl import Appearance, Renderer, Track
    from airl.learning.analysis import heatmap_scores
    from airl.learning.pretrained import weights_path

    net = airl.pretrained()
    assert net.config.width == 0.25 and not net.training
    assert weights_path().with_suffix(".safetensors").stat().st_size < 5_000_000
    assert "command" in net.info and net.info["seed"] == 0
    track = Track.preset("A")
    renderer = Renderer(track, Appearance.preset("A"))
    centre, headings = track.centre, track.headings
    shots = [renderer.render((float(centre[i][0]), float(centre[i][1]), float(headings[i])), 0.0, i) for i in range(0, len(centre), len(centre) // 6)]
    images = np.stack([s[0] for s in shots])
    labels = np.stack([s[1] for s in shots])
    extractor = airl.CostmapExtractor("pretrained")
    costmaps = extractor(images)
    assert costmaps.shape == (len(images), 128, 160) and set(np.unique(costmaps)) <= {0.0, 1.0}
    # Assumption 1 on frames of the training track: the frozen reading's heatmap puts its mass
    # on the borders well above a uniform heatmap's share (lift 1). pool3's 20x16 map, scaled
    # up, spreads the border's mass onto its neighbours, so its lift is lower than the finer
    # layers' (conv4+pool3 held > 2 here).
    assert heatmap_scores(extractor.heatmap(images), labels)["lift"] > 1.5


@pytest.mark.parametrize(
    "change",
    [
        {"std": [0.25, 0.0, 0.25]},
        {"speed_scale": float("nan")},
        {"mean": [0.5, "x", 0.5]},
        {"mean": [0.5]},
        {"height": 2**20, "image_width": 2**20},
        {"width": 1e9},
        "not a dict",
    ],
)
def test_checkpoint_values_are_validated(tmp_path, change):
    save_checkpoint(tmp_path / "c", PanNet(NetConfig(width=0.125)))
    meta = json.loads((tmp_path / "c.json").read_text())
    meta["config"] = change if isinstance(change, str) else {**meta["config"], **change}
    (tmp_path / "c.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="c.json"):
        load_checkpoint(tmp_path / "c")


def test_damaged_checkpoint_json_is_a_checkpoint_error(tmp_path):
    save_checkpoint(tmp_path / "c", PanNet(NetConfig(width=0.125)))
    for content in (b"[" * 200_000, b"\xff\xfe", b"[1, 2]"):
        (tmp_path / "c.json").write_bytes(content)
        with pytest.raises(CheckpointError, match="c.json"):
            load_checkpoint(tmp_path / "c")


def test_the_package_carries_the_default_networks_and_others_are_named_explicitly(tmp_path, monkeypatch):
    from pathlib import Path

    from airl.control import make_controller
    from airl.learning.pretrained import ARCHIVE_ENV, NAME, archived, bundled, check_bundled, load_model, pretrained

    repo = Path(__file__).parents[2]
    # What a documented method loads by default: AIRL's and E2E's network, the paper-protocol
    # one the comparison names, and (not an E2E network) ACP's.
    assert bundled() == sorted([NAME, "pan-cpu-A"])
    monkeypatch.setenv(ARCHIVE_ENV, str(repo / "weights"))  # a folder named explicitly: its networks by name
    assert "pan-cpu-A-aug" in archived() and not set(archived()) & set(bundled())
    assert pretrained("pan-cpu-A-aug").config.width == 0.25
    assert make_controller("e2e:pan-w05-A-aug").model.config.width == 0.5
    # Unset, nothing is looked for around the working directory, even inside a checkout.
    monkeypatch.delenv(ARCHIVE_ENV)
    monkeypatch.chdir(repo / "docs")
    assert archived() == []
    with pytest.raises(ValueError, match="no such bundled network.*checkpoint's path.*AIRL_WEIGHTS"):
        check_bundled("pan-cpu-A-aug")
    # A checkpoint's path always names it, from anywhere.
    monkeypatch.chdir(tmp_path)
    path = str(repo / "weights" / "pan-w05-A-aug")
    assert check_bundled(path) == path and load_model(path).config.width == 0.5
    assert make_controller(f"e2e:{path}.safetensors").model.config.width == 0.5
    monkeypatch.setenv(ARCHIVE_ENV, str(tmp_path / "nowhere"))
    with pytest.raises(ValueError, match="AIRL_WEIGHTS=.*nowhere.*not a folder"):
        archived()

"""The learning parts: the Pan network, checkpoints, CostmapExtractor, LRP and training."""

import json

import cv2
import numpy as np
import pytest

import safetensors  # noqa: F401
import torch

from airl.learning import DEPTHS, LAYERS, CheckpointError, NetConfig, PanNet, load_checkpoint, save_checkpoint  # noqa: E402
from airl.learning.costmap import BINARIZE, CostmapExtractor  # noqa: E402
from airl.learning.lrp import backward_heatmap, lrp  # noqa: E402

SHAPES = {  # (channels at width 1, height, width) after each layer at 160x128
    "conv1": (32, 128, 160), "conv2": (32, 128, 160), "pool1": (32, 64, 80),
    "conv3": (64, 64, 80), "conv4": (64, 64, 80), "pool2": (64, 32, 40),
    "conv5": (128, 32, 40), "conv6": (128, 32, 40), "pool3": (128, 16, 20),
}


def small_net(seed=0, width=0.125):
    torch.manual_seed(seed)
    return PanNet(NetConfig(width=width)).eval()


def images(n=2, seed=0):
    return np.random.default_rng(seed).integers(0, 256, (n, 128, 160, 3), dtype=np.uint8)


@pytest.mark.parametrize("preset", ["paper", "cpu"])
def test_shapes_at_every_layer_and_preset(preset):
    net = PanNet(NetConfig.preset(preset)).eval()
    x = torch.from_numpy(images(1))
    for layer in LAYERS:
        c, h, w = SHAPES[layer]
        assert tuple(net.features(x, layer).shape) == (1, net.config.channels(c), h, w), layer
    out = net(x, torch.zeros(1, 4))
    assert out.shape == (1, 2)
    assert DEPTHS == {"80x64": "conv4", "40x32": "conv6", "20x16": "pool3"}
    assert tuple(net.features(x, DEPTHS["40x32"]).shape[2:]) == (32, 40)


def test_the_paper_preset_is_pans_network():
    net = PanNet(NetConfig.preset("paper"))
    assert [net.conv1.out_channels, net.conv3.out_channels, net.conv6.out_channels] == [32, 64, 128]
    assert [net.fc1.out_features, net.fc2.out_features, net.speed_fc.out_features, net.fc3.out_features] == [512, 256, 64, 128]
    assert net.fc1.in_features == 128 * 16 * 20
    assert [net.drop1.p, net.drop2.p, net.drop3.p] == [0.5, 0.25, 0.25]


class CallLog:
    def __init__(self, model, names):
        self.called = []
        for name in names:
            getattr(model, name).register_forward_hook(lambda m, i, o, name=name: self.called.append(name))


@pytest.mark.parametrize("layer", ["pool1", "conv4", "conv6", "pool3"])
def test_extractor_runs_only_the_truncated_network(layer):
    net = small_net()
    later = ["fc1", "fc2", "speed_fc", "fc3", "out"] + list(LAYERS[LAYERS.index(layer) + 1 :])
    log = CallLog(net, later + [layer])
    CostmapExtractor(net, layer=layer)(images(1)[0])
    assert log.called == [layer]


def test_extractor_cuts_a_generic_module_at_the_named_layer():
    model = torch.nn.Sequential(
        torch.nn.Conv2d(3, 4, 3, padding=1), torch.nn.ReLU(), torch.nn.MaxPool2d(2),
        torch.nn.Conv2d(4, 4, 3, padding=1), torch.nn.ReLU(), torch.nn.Flatten(), torch.nn.Linear(4 * 64 * 80, 2),
    )
    log = CallLog(model, ["3", "6"])
    costmap = CostmapExtractor(model, layer="2")(images(1)[0])
    assert costmap.shape == (128, 160) and log.called == []
    with pytest.raises(ValueError, match="no such submodule"):
        CostmapExtractor(model, layer="conv6")


@pytest.mark.parametrize("rule", BINARIZE)
def test_binary_costmaps_are_exactly_zero_or_one(rule):
    extractor = CostmapExtractor(small_net(), binarize=rule)
    costmap = extractor(images(1)[0])
    assert costmap.dtype == np.float32 and costmap.shape == (128, 160)
    assert set(np.unique(costmap)) <= {0.0, 1.0}
    assert 0.0 < costmap.mean() < 1.0 or (rule == "literal" and costmap.mean() > 0.5)  # after a ReLU most pixels are > 0
    batch = extractor(images(3))
    assert batch.shape == (3, 128, 160)
    np.testing.assert_array_equal(batch[0], extractor(images(3)[0]))


def test_heatmap_is_the_normalised_mean_activation():
    net = small_net()
    extractor = CostmapExtractor(net, layer="conv6", out_size=(40, 32))
    img = images(1)[0]
    heat = extractor.heatmap(img)
    act = net.features(torch.from_numpy(img)[None], "conv6")[0].mean(0).detach().numpy()
    expected = (act - act.min()) / (act.max() - act.min())
    np.testing.assert_allclose(heat, expected, atol=1e-5)
    full = CostmapExtractor(net).heatmap(img)
    assert full.shape == (128, 160) and full.min() == 0.0 and full.max() == pytest.approx(1.0)


@pytest.mark.parametrize("depth,shape", [("80x64", (64, 80)), ("40x32", (32, 40)), ("20x16", (16, 20))])
def test_the_three_depths(depth, shape):
    extractor = CostmapExtractor(small_net(), layer=depth, binarize=None, out_size=shape[::-1])
    assert extractor(images(1)[0]).shape == shape


def test_the_fast_max_pool_gives_the_plain_pools_bits_and_steps_aside_for_gradients():
    from airl.learning.network import MaxPool2x2

    pool, plain = MaxPool2x2(), torch.nn.MaxPool2d(2)
    g = torch.Generator().manual_seed(0)
    x = torch.randint(-3, 4, (3, 5, 8, 12), generator=g).float()  # many ties
    x[0, 0, 0, 0], x[1, 2, 3, 4], x[2, 4, 7, 11] = float("nan"), float("-inf"), float("inf")
    cl = x.contiguous(memory_format=torch.channels_last)
    with torch.no_grad():
        fast = pool(cl)
        assert torch.equal(fast.nan_to_num(nan=99.0), plain(x).nan_to_num(nan=99.0))
        assert fast.isnan().sum() == 1 and fast.is_contiguous(memory_format=torch.channels_last)
        odd = torch.randn(1, 2, 5, 7).contiguous(memory_format=torch.channels_last)
        assert torch.equal(pool(odd), plain(odd))  # odd sizes take the plain pool
    # A gradient goes through the plain pool: all of it to the winner, as LRP expects.
    y = cl.clone().nan_to_num(nan=0.0).requires_grad_()
    pool(y).sum().backward()
    assert y.grad.sum() == 3 * 5 * 4 * 6 and set(y.grad.unique().tolist()) <= {0.0, 1.0}
    # The network's features: the same bits in inference (channels-last) and with a gradient.
    net = small_net().to(memory_format=torch.channels_last)
    img = net.normalize(torch.from_numpy(images(2)).permute(0, 3, 1, 2)).contiguous(memory_format=torch.channels_last)
    with torch.inference_mode():
        fast = net.taps(img, ("pool1", "pool2", "pool3"))
    slow = net.taps(img.clone().requires_grad_(), ("pool1", "pool2", "pool3"))
    assert all(torch.equal(a, b.detach()) for a, b in zip(fast, slow))


def test_the_input_lookup_gives_the_arithmetics_bits_in_every_layout():
    net = small_net()
    net.mean.copy_(torch.tensor([0.4, 0.5, 0.6]).view(1, 3, 1, 1))  # a different level per channel
    net.std.copy_(torch.tensor([0.2, 0.25, 0.3]).view(1, 3, 1, 1))
    levels = torch.arange(256, dtype=torch.uint8)
    # Every level in every channel, and a second frame shifted by one channel, NHWC in memory.
    nhwc = torch.stack([levels.view(16, 16, 1).expand(16, 16, 3), levels.roll(1).view(16, 16, 1).expand(16, 16, 3)])
    nhwc[:, :, :, 1] = nhwc[:, :, :, 1].flip(1)
    nhwc = nhwc.contiguous()
    want = net._arithmetic(nhwc.permute(0, 3, 1, 2))
    bits = lambda t: t.contiguous().view(torch.int32)  # noqa: E731
    for given in (nhwc, nhwc.permute(0, 3, 1, 2)):  # NHWC, or its NCHW view (the extractor's)
        got = net.normalize(given)
        assert got.shape == (2, 3, 16, 16) and got.is_contiguous(memory_format=torch.channels_last)
        assert torch.equal(bits(got), bits(want))
    planar = nhwc.permute(0, 3, 1, 2).contiguous()  # NCHW in memory: the arithmetic itself
    assert torch.equal(bits(net.normalize(planar)), bits(want))
    assert net.normalize(want) is want  # float input passes as it is
    net.mean.fill_(0.0)  # a changed buffer makes a new table
    assert torch.equal(net.normalize(nhwc), net._arithmetic(nhwc.permute(0, 3, 1, 2)))


def test_extractor_bad_input_names_the_problem():
    extractor = CostmapExtractor(small_net())
    with pytest.raises(ValueError, match=r"160x128.*\(128, 160, 3\)"):
        extractor(np.zeros((120, 160, 3), np.uint8))
    with pytest.raises(TypeError, match="uint8"):
        extractor(np.zeros((128, 160, 3), np.float64))
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        extractor(np.zeros((128, 160), np.uint8))
    with pytest.raises(ValueError, match="unknown"):
        CostmapExtractor(small_net(), layer="conv9")
    with pytest.raises(ValueError, match="binarize"):
        CostmapExtractor(small_net(), binarize="median")
    with pytest.raises(TypeError, match="checkpoint path"):
        CostmapExtractor(42)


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


def test_lrp_conserves_relevance_layer_by_layer():
    net = small_net(seed=1, width=0.25)
    with torch.no_grad():
        for m in net.modules():
            if getattr(m, "bias", None) is not None:
                m.bias.zero_()
    x = torch.from_numpy(images(2))
    r, sums = lrp(net, x, torch.zeros(2, 4), layer="conv4", output="steering", return_sums=True)
    assert list(sums)[-1] == "conv4" and r.shape == (2, net.config.channels(64), 64, 80)
    out = sums["output"]
    assert torch.all(out.abs() > 0)
    for stage, total in sums.items():
        torch.testing.assert_close(total, out, rtol=1e-2, atol=1e-7, msg=f"relevance not conserved at {stage}")
    heat = backward_heatmap(net, x, torch.zeros(2, 4), "conv6")
    assert heat.shape == (2, 32, 40) and float(heat.min()) == 0.0 and float(heat.max()) == pytest.approx(1.0)


# -- training -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory):
    from airl.data.collect import collect

    root = tmp_path_factory.mktemp("data") / "tiny"
    collect(str(root), frames=240, episode_seconds=1.2, num_samples=256, progress=False, shard_frames=100)
    return str(root)


def test_training_reduces_the_loss_and_resumes_exactly(tiny_dataset, tmp_path):
    from airl.learning.train import Frames, TrainConfig, evaluate, train

    config = TrainConfig(data=[tiny_dataset], width=0.125, epochs=6, batch_size=16, seed=5)
    frames = Frames([tiny_dataset], val_episodes=1, progress=False)
    torch.manual_seed(0)
    before = evaluate(PanNet(config.net_config()), frames, frames.train_idx)
    result = train(config, tmp_path / "run", progress=False)
    after = evaluate(load_checkpoint(tmp_path / "run" / "last"), frames, frames.train_idx)
    assert len(result["history"]) == 6 and after < 0.7 * before, (before, after)
    assert (tmp_path / "run" / "loss.png").stat().st_size > 0
    # Cut after 2 epochs, then resumed: the same weights as the run that was not cut.
    short = TrainConfig(data=[tiny_dataset], width=0.125, epochs=2, batch_size=16, seed=5)
    train(short, tmp_path / "cut", progress=False)
    train(config, tmp_path / "cut", progress=False)
    a, b = load_checkpoint(tmp_path / "run" / "last"), load_checkpoint(tmp_path / "cut" / "last")
    for (k, va), vb in zip(a.state_dict().items(), b.state_dict().values()):
        torch.testing.assert_close(va, vb, rtol=0, atol=0, msg=k)
    with pytest.raises(ValueError, match="other settings"):
        train(TrainConfig(data=[tiny_dataset], width=0.25, epochs=6, batch_size=16, seed=5), tmp_path / "cut", progress=False)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="other content"):
        train(config, tmp_path / "other", progress=False)


class _Killed(BaseException):
    """A simulated kill: not an Exception, so nothing on the way catches it."""


def test_a_kill_at_any_step_of_an_epoch_commit_resumes_bit_identically(tiny_dataset, tmp_path, monkeypatch):
    import airl.learning.checkpoint as checkpoint
    import airl.learning.train as train_module
    from airl.learning.train import TrainConfig, train

    # Two epochs: a kill in the second's commit resumes from the first's checkpoint, which is
    # all a third epoch would add (CI's time, issue 33).
    config = TrainConfig(data=[tiny_dataset], width=0.125, epochs=2, batch_size=32, seed=2)
    real = checkpoint._write_atomic
    calls: list[str] = []

    def counting(path, data):
        calls.append(path.name)
        return real(path, data)

    monkeypatch.setattr(checkpoint, "_write_atomic", counting)
    monkeypatch.setattr(train_module, "_write_atomic", counting)
    train(config, tmp_path / "whole", progress=False)
    whole = load_checkpoint(tmp_path / "whole" / "last").state_dict()
    # The writes of the second (last) epoch's commit: from its checkpoint to the run's end.
    first = calls.index("epoch-002.safetensors.tmp" if "epoch-002.safetensors.tmp" in calls else "epoch-002.safetensors")
    last = len(calls) - 1
    assert last - first >= 5, calls
    for k in range(first, last + 1):
        count = {"n": 0}

        def killing(path, data, k=k, count=count):
            if count["n"] == k:
                raise _Killed(path.name)
            count["n"] += 1
            return real(path, data)

        run = tmp_path / f"kill-{k}"
        monkeypatch.setattr(checkpoint, "_write_atomic", killing)
        monkeypatch.setattr(train_module, "_write_atomic", killing)
        with pytest.raises(_Killed):
            train(config, run, progress=False)
        monkeypatch.setattr(checkpoint, "_write_atomic", real)
        monkeypatch.setattr(train_module, "_write_atomic", real)
        train(config, run, progress=False)
        resumed = load_checkpoint(run / "last").state_dict()
        for name, v in whole.items():
            torch.testing.assert_close(resumed[name], v, rtol=0, atol=0, msg=f"killed at write {k} ({calls[k]}): {name}")
        assert json.loads((run / "train_state.json").read_text())["epoch"] == 2


def test_dagger_round_collects_with_the_learner(tiny_dataset, tmp_path):
    from airl.data.format import DatasetReader
    from airl.learning.train import TrainConfig, train

    config = TrainConfig(data=[tiny_dataset], width=0.125, epochs=1, batch_size=32, dagger_rounds=1, dagger_epochs=1, dagger_frames=60)
    result = train(config, tmp_path / "run", progress=False)
    dagger = DatasetReader(tmp_path / "run" / "dagger-0")
    assert len(dagger) == 60 and dagger.meta["learner_share"] == pytest.approx(0.4)
    assert result["history"][-1]["frames"] == 240 + 60
    # The round's frames all train (a round is often one episode, which validation would take
    # whole), and the validation set is the first data's alone, the same in every round.
    assert result["history"][-1]["train_frames"] == result["history"][0]["train_frames"] + 60
    # The learner (the net after the first epoch) drove about 40 % of the steps, and every
    # frame is labelled by the expert, never by the learner.
    learner = load_checkpoint(tmp_path / "run" / "epoch-001")
    pred = learner.predict(torch.from_numpy(dagger.field("image")), torch.from_numpy(dagger.field("wheel_speeds"))).numpy()
    applied, expert = dagger.field("applied"), dagger.field("expert")
    driven = np.abs(applied - pred).max(axis=1) < 1e-6
    assert 8 <= driven.sum() <= 40, driven.sum()
    assert (np.abs(expert - pred).max(axis=1)[driven] > 1e-4).all()
    # Rounds may follow a finished run without any: the same run as one asked for at once.
    train(TrainConfig(data=[tiny_dataset], width=0.125, epochs=1, batch_size=32), tmp_path / "later", progress=False)
    train(config, tmp_path / "later", progress=False)
    for (k, va), vb in zip(load_checkpoint(tmp_path / "run" / "last").state_dict().items(),
                           load_checkpoint(tmp_path / "later" / "last").state_dict().values()):
        torch.testing.assert_close(va, vb, rtol=0, atol=0, msg=k)
    with pytest.raises(ValueError, match="other settings"):  # but not once a round has run
        train(TrainConfig(data=[tiny_dataset], width=0.125, epochs=1, batch_size=32, dagger_rounds=2, dagger_epochs=1, dagger_frames=60),
              tmp_path / "later", progress=False)


def test_dagger_rounds_across_looks_draw_each_episode_from_the_training_split(tiny_dataset, tmp_path):
    import json

    from airl.data.format import DatasetReader
    from airl.learning.train import TrainConfig, train
    from airl.splits import TRAINING_RANDOM_SEEDS

    config = TrainConfig(data=[tiny_dataset], width=0.125, epochs=1, batch_size=32, dagger_rounds=1, dagger_epochs=1, dagger_frames=30,
                         dagger_looks="across", dagger_episode_seconds=0.2)
    # A run recorded before the two settings existed holds their defaults: rounds across looks may follow it.
    train(TrainConfig(data=[tiny_dataset], width=0.125, epochs=1, batch_size=32), tmp_path / "run", progress=False)
    state = json.loads((tmp_path / "run" / "train_state.json").read_text())
    del state["config"]["dagger_looks"], state["config"]["dagger_episode_seconds"]
    (tmp_path / "run" / "train_state.json").write_text(json.dumps(state))
    train(config, tmp_path / "run", progress=False)
    dagger = DatasetReader(tmp_path / "run" / "dagger-0")
    assert len(dagger) == 30 and dagger.meta["looks"]["name"] == "across" and dagger.meta["episode_seconds"] == 0.2
    tracks = {str(t) for t in dagger.field("track")}
    assert tracks and all(t == "A" or int(t.split(":")[1]) in TRAINING_RANDOM_SEEDS for t in tracks), tracks
    with pytest.raises(ValueError, match="dagger_looks"):
        TrainConfig(data=[tiny_dataset], dagger_looks="everywhere")
    with pytest.raises(ValueError, match="dagger_episode_seconds"):
        TrainConfig(data=[tiny_dataset], dagger_episode_seconds=0.0)


def test_heatmaps_cli_scores_a_run(tiny_dataset, tmp_path):
    import subprocess
    import sys

    from airl.learning.train import TrainConfig, train

    train(TrainConfig(data=[tiny_dataset], width=0.125, epochs=2, batch_size=32), tmp_path / "run", progress=False)
    done = subprocess.run([sys.executable, "-m", "airl.cli", "heatmaps", "--run", str(tmp_path / "run"), "--data", tiny_dataset,
                           "--out", str(tmp_path / "hm"), "--frames", "6", "--quiet"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    rows = (tmp_path / "hm" / "assumption1.csv").read_text().splitlines()
    assert rows[0].startswith("epoch,border_mass") and [r.split(",")[0] for r in rows[1:]] == ["0", "1", "2"]
    assert (tmp_path / "hm" / "heatmap_grid.png").stat().st_size > 0
    assert "backward (LRP)" in done.stdout
    bad = subprocess.run([sys.executable, "-m", "airl.cli", "export", str(tmp_path / "nothing")], capture_output=True, text=True)
    assert bad.returncode == 2 and "missing" in bad.stderr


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


def test_acp_trains_on_ground_truth_costmaps_and_resumes(tiny_dataset, tmp_path):
    from airl.learning.acp import AcpNet, ground_truth_costmaps, load_acp, train_acp

    net = AcpNet(4)
    seq = torch.from_numpy(images(2))[:, None].repeat(1, 3, 1, 1, 1)
    assert net(seq).shape == (2, 3, 128, 160)
    labels = ground_truth_costmaps(tiny_dataset, progress=False)
    assert labels.shape == (240, 128, 160) and set(np.unique(labels)) == {0, 1}
    whole = train_acp(tiny_dataset, tmp_path / "whole", epochs=3, width=4, batch_size=8, progress=False)
    bce = [h["train_bce"] for h in whole["history"]]
    assert bce[0] > bce[1] > bce[2], bce  # it learns: the loss falls every epoch
    state = train_acp(tiny_dataset, tmp_path / "acp", epochs=1, width=4, batch_size=8, progress=False)
    state = train_acp(tiny_dataset, tmp_path / "acp", epochs=3, width=4, batch_size=8, progress=False)
    assert [h["epoch"] for h in state["history"]] == [1, 2, 3]
    loaded = load_acp(tmp_path / "acp" / "acp")
    assert loaded.width == 4
    # Cut after one epoch and resumed: the same weights as the run that was not cut.
    for (k, a), b in zip(load_acp(tmp_path / "whole" / "acp").state_dict().items(), loaded.state_dict().values()):
        torch.testing.assert_close(a, b, rtol=0, atol=0, msg=k)
    assert [h["train_bce"] for h in state["history"]] == bce
    with pytest.raises(ValueError, match="other settings"):
        train_acp(tiny_dataset, tmp_path / "acp", epochs=2, width=8, progress=False)
    (tmp_path / "x.json").write_text('{"format": "airl-checkpoint"}')
    with pytest.raises(CheckpointError, match="not an ACP checkpoint"):
        load_acp(tmp_path / "x")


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


def test_training_takes_the_image_size_from_the_data_and_refuses_a_mismatch_leaving_nothing(tmp_path):
    """A 96x96 world: the network, its checkpoint and its costmap follow the data's size."""
    import subprocess
    import sys

    from airl.data.format import DatasetWriter
    from airl import CostmapExtractor
    from airl.learning.checkpoint import load_checkpoint

    def dataset(root, size):
        w = DatasetWriter(root, {"world": "top-down", "size": list(size)})
        rng = np.random.default_rng(0)
        for _ in range(2):
            e = w.new_episode()
            for step in range(24):
                w.append(image=rng.integers(0, 255, (*size, 3), dtype=np.uint8), wheel_speeds=np.full(4, 50.0, np.float32),
                         state=np.full(7, np.nan, np.float32), expert=np.array([0.5, 0.1], np.float32),
                         applied=np.array([0.5, 0.1], np.float32), episode=e, step=step, track="topdown", seed=0)
        w.close()
        return root

    from airl.data import dataset_from_arrays

    # Data from elsewhere: arrays alone, none of the simulator's own fields.
    rng = np.random.default_rng(1)
    small = dataset_from_arrays(tmp_path / "d96", rng.integers(0, 255, (48, 96, 96, 3), dtype=np.uint8), np.full((48, 4), 50.0),
                                np.tile([0.5, 0.1], (48, 1)), episodes=np.repeat([0, 1], 24))
    assert np.isnan(np.load(small / "shard-000000" / "state.npy")).all()
    with pytest.raises(ValueError, match="commands"):
        dataset_from_arrays(tmp_path / "bad", np.zeros((2, 8, 8, 3), np.uint8), np.zeros((2, 4)), np.full((2, 2), 3.0))
    assert not (tmp_path / "bad").exists()
    run = tmp_path / "run"
    cli = [sys.executable, "-m", "airl.cli", "train", "--out", str(run), "--epochs", "1", "--batch-size", "8", "--quiet"]
    done = subprocess.run([*cli, "--data", str(small)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    net = load_checkpoint(run / "last")
    assert (net.config.height, net.config.image_width) == (96, 96)
    costmap = CostmapExtractor(net)(np.zeros((96, 96, 3), np.uint8))
    assert costmap.shape == (96, 96)  # the model's input size, not the camera's
    other = dataset(tmp_path / "d64", (64, 96))
    for args, match in ((["--data", str(small), "--image-size", "128", "160"], "the data's images are (96, 96)"),
                        (["--data", str(small), str(other)], "different image sizes")):
        target = tmp_path / "refused"
        r = subprocess.run([*cli[:5], str(target), *cli[6:], *args], capture_output=True, text=True)
        assert r.returncode == 2 and match in r.stderr, r.stderr
        assert not target.exists()  # nothing left behind


def test_the_speed_input_width_is_a_setting_taken_from_the_data(tmp_path):
    """A car with one speed sensor: the data, the network, its checkpoint and the controllers
    follow the width; a mix of widths and a width out of bounds are refused, naming it."""
    from airl.control.controllers import E2EController, ObservationError, check_observation
    from airl.data import dataset_from_arrays
    from airl.learning.train import TrainConfig, data_shapes, train

    with pytest.raises(ValueError, match="speed_inputs"):
        NetConfig(speed_inputs=0)
    with pytest.raises(ValueError, match="speed_inputs"):
        NetConfig(speed_inputs=65)
    assert NetConfig.from_dict({k: v for k, v in NetConfig().to_dict().items() if k != "speed_inputs"}).speed_inputs == 4
    net = PanNet(NetConfig(width=0.125, speed_inputs=1)).eval()
    assert net.predict(torch.zeros(2, 3, 128, 160), torch.ones(2, 1)).shape == (2, 2)

    rng = np.random.default_rng(0)
    pics = rng.integers(0, 255, (32, 32, 32, 3), dtype=np.uint8)
    one = dataset_from_arrays(tmp_path / "one", pics, np.full((32, 1), 40.0), np.tile([0.5, 0.0], (32, 1)), np.repeat([0, 1], 16))
    four = dataset_from_arrays(tmp_path / "four", pics, np.full((32, 4), 40.0), np.tile([0.5, 0.0], (32, 1)), np.repeat([0, 1], 16))
    with pytest.raises(ValueError, match="wheel_speeds"):
        dataset_from_arrays(tmp_path / "wide", pics, np.zeros((32, 65)), np.zeros((32, 2)))
    assert data_shapes([one]) == ((32, 32), 1)
    with pytest.raises(ValueError, match="speed-input widths"):
        data_shapes([one, four])
    with pytest.raises(ValueError, match="DAgger"):
        train(TrainConfig(data=[str(one)], epochs=1, dagger_rounds=1), tmp_path / "dagger", progress=False)
    assert not (tmp_path / "dagger").exists()
    train(TrainConfig(data=[str(one)], epochs=1, batch_size=8), tmp_path / "run", progress=False)
    trained = load_checkpoint(tmp_path / "run" / "last")
    assert trained.config.speed_inputs == 1 and trained.speed_fc.in_features == 1

    e2e = E2EController(trained)
    obs = {"image": pics[0], "wheel_speeds": np.array([40.0], np.float32), "v_x": 2.0, "v_y": 0.0, "yaw_rate": 0.0, "roll": 0.0}
    assert e2e(obs).shape == (2,)
    with pytest.raises(ObservationError, match="1 real number"):
        e2e({**obs, "wheel_speeds": np.full(4, 40.0, np.float32)})
    with pytest.raises(ObservationError, match="wheel_speeds"):
        e2e({**obs, "wheel_speeds": np.float32(40.0)})  # a scalar is not a (1,) input
    # A controller that reads no wheel speeds (image-space MPPI) takes any width up to the bound.
    check_observation(obs, (32, 32, 3), speed_inputs=None)
    with pytest.raises(ObservationError, match="1 to 64"):
        check_observation({**obs, "wheel_speeds": np.zeros(65)}, (32, 32, 3), speed_inputs=None)


def test_invert_and_the_cost_sign_from_demonstrations():
    """``invert`` is 1 minus the costmap; ``cost_sign`` inverts exactly when the costmap marks
    the free pixels ahead of the car as cost."""
    from airl.learning.costmap import cost_sign

    net, pics = small_net(), images(3)
    plain = CostmapExtractor(net, layer="conv4", binarize="positive")
    inverted = CostmapExtractor(net, layer="conv4", binarize="positive", invert=True)
    maps = plain(pics)
    np.testing.assert_array_equal(inverted(pics), 1.0 - maps)
    assert "invert=True" in repr(inverted)
    cost = maps.mean(0) > 0.5
    assert cost.any() and (~cost).any()
    assert cost_sign(plain, pics, cost) is True
    assert cost_sign(plain, pics, ~cost) is False
    with pytest.raises(ValueError, match="invert"):
        CostmapExtractor(net, invert="yes")
    with pytest.raises(TypeError, match="invert"):
        CostmapExtractor(net, invert=1.0)
    with pytest.raises(ValueError, match="ahead"):
        cost_sign(plain, pics, np.zeros((4, 4), bool))
    with pytest.raises(ValueError, match="invert=False"):
        cost_sign(inverted, pics, cost)


def test_border_replaces_the_heatmaps_outer_ring_by_its_nearest_pixel_inside():
    """``border=b``: the outer b pixels of the heatmap repeat the nearest pixel inside, the
    inside is left as it was (up to the per-image [0, 1] scaling), and 0 changes nothing."""
    net, pics = small_net(), images(2)
    for layer in ("conv4", "conv4+pool3"):
        plain = CostmapExtractor(net, layer=layer, binarize=None)
        np.testing.assert_array_equal(CostmapExtractor(net, layer=layer, border=0)(pics), CostmapExtractor(net, layer=layer)(pics))
        framed = CostmapExtractor(net, layer=layer, binarize=None, border=5)
        assert "border=5" in repr(framed) and "border" not in repr(plain)
        raw, _ = plain._raw(pics)
        for m, out in zip(raw, framed.heatmap(pics)):
            m = plain._resize(m)
            inner = m[5:-5, 5:-5]
            lo, hi = inner.min(), inner.max()
            np.testing.assert_allclose(out[5:-5, 5:-5], (inner - lo) / (hi - lo), atol=1e-6)
            for ring in range(5):
                np.testing.assert_array_equal(out[ring, 5:-5], out[5, 5:-5])
                np.testing.assert_array_equal(out[-1 - ring, 5:-5], out[-6, 5:-5])
                np.testing.assert_array_equal(out[:, ring], out[:, 5])
                np.testing.assert_array_equal(out[:, -1 - ring], out[:, -6])
        binary = CostmapExtractor(net, layer=layer, binarize="otsu", border=5)(pics)
        assert set(np.unique(binary)) <= {0.0, 1.0}
    for bad, error in ((-1, ValueError), (64, ValueError), (2.0, TypeError), (True, TypeError)):
        with pytest.raises(error, match="border"):
            CostmapExtractor(net, border=bad)


def test_islands_clears_small_cost_blobs_that_touch_no_side_or_top_edge():
    """``islands=n``: after binarisation, cost components of at most n pixels that touch none
    of the left, right and top edges are cleared; larger ones and those on an edge stay."""
    net, pics = small_net(), images(3)
    plain = CostmapExtractor(net, binarize="otsu")
    np.testing.assert_array_equal(CostmapExtractor(net, binarize="otsu", islands=0)(pics), plain(pics))
    every = CostmapExtractor(net, binarize="otsu", islands=160 * 128)
    assert "islands=20480" in repr(every) and "islands" not in repr(plain)
    for before, after in zip(plain(pics), every(pics)):
        assert set(np.unique(after)) <= {0.0, 1.0} and np.all(after <= before)  # only ever clears
        n, labels, stats, _ = cv2.connectedComponentsWithStats(before.astype(np.uint8), connectivity=8)
        for k in range(1, n):
            x, y, w = stats[k, cv2.CC_STAT_LEFT], stats[k, cv2.CC_STAT_TOP], stats[k, cv2.CC_STAT_WIDTH]
            on_edge = x == 0 or y == 0 or x + w == before.shape[1]
            assert np.all(after[labels == k] == (1.0 if on_edge else 0.0))
    m = np.zeros((128, 160), np.float32)
    m[30:34, 30:34] = 1  # 16 px inside: an island
    m[0:3, :] = 1  # the horizon
    m[104:128, 20:30] = 1  # 240 px on the bottom edge only: an island too, but large
    out = CostmapExtractor(net, binarize="otsu", islands=100)._clear_islands(m)
    assert out[31, 31] == 0 and out[1, 5] == 1 and out[110, 25] == 1
    assert CostmapExtractor(net, binarize="otsu", islands=300)._clear_islands(m)[110, 25] == 0
    # The islands are the cost's, so they are cleared after the polarity.
    for out in CostmapExtractor(net, binarize="otsu", invert=True, islands=160 * 128)(pics):
        n, labels, stats, _ = cv2.connectedComponentsWithStats(out.astype(np.uint8), connectivity=8)
        x, y, w = stats[1:, cv2.CC_STAT_LEFT], stats[1:, cv2.CC_STAT_TOP], stats[1:, cv2.CC_STAT_WIDTH]
        assert np.all((x == 0) | (y == 0) | (x + w == out.shape[1]))
    # A continuous map is left as it is.
    np.testing.assert_array_equal(CostmapExtractor(net, binarize=None, islands=50)(pics), CostmapExtractor(net, binarize=None)(pics))
    for bad, error in ((-1, ValueError), (160 * 128 + 1, ValueError), (2.0, TypeError), (True, TypeError)):
        with pytest.raises(error, match="islands"):
            CostmapExtractor(net, islands=bad)


def test_the_top_down_world_example_takes_its_own_world_through_the_whole_pipeline(tmp_path):
    """A drawn ribbon road seen from above at 96x96, one speed input: collect, train, extract
    and drive through the public API, seeded (a rerun resumes and gives the same report)."""
    import importlib.util
    from pathlib import Path

    from airl.data import DatasetReader

    path = Path(__file__).parents[1] / "examples" / "top_down_world.py"
    spec = importlib.util.spec_from_file_location("top_down_world", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    args = dict(episodes=6, steps=150, epochs=2, seconds=6.0, tune_seconds=2.0,
                candidates=(("conv4", "positive"), ("pool3", "positive")), progress=False)
    report = example.run(tmp_path, **args)
    assert DatasetReader(tmp_path / "data")[0]["wheel_speeds"].shape == (1,)
    assert load_checkpoint(tmp_path / "run" / "best").config.speed_inputs == 1
    assert report["costmap_shape"] == [96, 96] and isinstance(report["invert"], bool)
    assert report["chosen"] in ("conv4:positive", "pool3:positive") and set(report["tuning"]) == {"conv4:positive", "pool3:positive"}
    runs = report["runs"]
    assert set(runs) == {"airl", "airl (frozen settings)", "e2e", "oracle"}
    # The planner, the top-down camera and the ego mask drive the unseen ribbon on the truth.
    assert not runs["oracle"]["crashed"] and runs["oracle"]["distance"] > 10.0, runs
    assert all(r["distance"] > 0.0 for r in runs.values()), runs
    assert example.run(tmp_path, **args) == report
    assert "import airl._" not in path.read_text() and "from airl._" not in path.read_text()


def test_augmentation_is_seeded_changes_only_the_look_and_checks_its_settings():
    from airl.learning.augment import Augment, batch_generator, parse_augment

    pics = torch.from_numpy(images(4))
    a = Augment()
    one, again = a(pics, batch_generator(0, 3, 7)), a(pics, batch_generator(0, 3, 7))
    assert one.dtype == torch.uint8 and one.shape == pics.shape
    assert torch.equal(one, again) and not torch.equal(one, a(pics, batch_generator(0, 3, 8)))
    assert (one.float() - pics.float()).abs().mean() > 5  # it does change the look
    off = Augment(**{k: 0.0 for k in Augment().to_dict()})
    assert torch.equal(off(pics, batch_generator(0, 0, 0)), pics)
    # A shadow only darkens; a blur alone keeps the mean level.
    shadow = Augment(**{**off.to_dict(), "shadows": 1.0, "shadow_depth": 0.6})(pics, batch_generator(1, 0, 0))
    assert (shadow.int() <= pics.int() + 1).all() and shadow.float().mean() < pics.float().mean()
    blur = Augment(**{**off.to_dict(), "blur": 1.5})(pics, batch_generator(1, 0, 0))
    assert abs(blur.float().mean() - pics.float().mean()) < 1.0 and blur.float().std() < pics.float().std()
    with pytest.raises(ValueError, match="augment brightness"):
        Augment(brightness=1.5)
    with pytest.raises(ValueError, match="augment noise"):
        Augment(noise=-0.1)
    with pytest.raises(TypeError, match="augment hue"):
        Augment(hue="0.1")
    with pytest.raises(ValueError, match="unknown settings \\['glare'\\]"):
        Augment.from_dict({"glare": 1.0})
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_augment(["blur"])
    with pytest.raises(ValueError, match="not a number"):
        parse_augment(["blur=soft"])
    assert parse_augment(["blur=0", "hue=0.2"]) == {"blur": 0.0, "hue": 0.2}
    with pytest.raises(ValueError, match="images"):
        a(pics.float(), batch_generator(0, 0, 0))


def test_occluders_paint_flat_rectangles_and_leave_the_other_draws_as_they_were():
    from airl.learning.augment import MAX_ERASE, Augment, batch_generator

    pics = torch.from_numpy(images(8))
    # Off (the default), the batch is what it was before the setting existed: the
    # occluders draw last, so the other changes' draws are unmoved.
    assert Augment().erase == 0.0
    base = Augment()(pics, batch_generator(2, 1, 3))
    on = Augment(erase=1.0)(pics, batch_generator(2, 1, 3))
    assert torch.equal(Augment(erase=0.0)(pics, batch_generator(2, 1, 3)), base)
    assert torch.equal(on, Augment(erase=1.0)(pics, batch_generator(2, 1, 3)))  # seeded
    changed = (on != base).any(-1)  # N, H, W
    # Every image has an occluder; each changed pixel holds one of at most MAX_ERASE colours,
    # covering at most two rectangles of half the image each way.
    assert changed.flatten(1).any(1).all()
    assert (changed.flatten(1).float().mean(1) <= MAX_ERASE * 0.25 + 0.02).all()
    for i in range(len(pics)):
        colours = torch.unique(on[i][changed[i]], dim=0)
        assert 1 <= len(colours) <= MAX_ERASE
        for c in colours:  # each colour fills a rectangle (where a later one lies over it, that one)
            rows, cols = (on[i] == c).all(-1).nonzero(as_tuple=True)
            assert changed[i][rows.min():rows.max() + 1, cols.min():cols.max() + 1].all()
    off = Augment(**{k: 0.0 for k in Augment().to_dict()})
    assert torch.equal(Augment(**{**off.to_dict(), "erase": 0.0})(pics, batch_generator(0, 0, 0)), pics)
    with pytest.raises(ValueError, match="augment erase"):
        Augment(erase=1.5)


def test_training_with_augmentation_resumes_exactly_and_validates_on_the_plain_images(tiny_dataset, tmp_path):
    from airl.learning.train import Frames, TrainConfig, evaluate, train

    config = TrainConfig(data=[tiny_dataset], width=0.125, epochs=3, batch_size=32, seed=4, augment={"hue": 0.2})
    assert config.augment["hue"] == 0.2 and config.augment["blur"] > 0  # the record holds every setting
    frames = Frames([tiny_dataset], val_episodes=1, progress=False)
    labels = frames.labels.clone()
    result = train(config, tmp_path / "run", progress=False)
    # Validation sees the images as they are: the recorded loss is the plain evaluation's.
    model = load_checkpoint(tmp_path / "run" / "last")
    assert result["history"][-1]["val_loss"] == pytest.approx(evaluate(model, frames, frames.val_idx), rel=1e-5)
    assert torch.equal(frames.labels, labels)
    assert json.loads((tmp_path / "run" / "last.json").read_text())["info"]["augment"]["hue"] == 0.2
    plain = train(TrainConfig(data=[tiny_dataset], width=0.125, epochs=3, batch_size=32, seed=4), tmp_path / "plain", progress=False)
    assert plain["history"][-1]["train_loss"] != result["history"][-1]["train_loss"]
    train(TrainConfig(data=[tiny_dataset], width=0.125, epochs=1, batch_size=32, seed=4, augment={"hue": 0.2}), tmp_path / "cut",
          progress=False)
    train(config, tmp_path / "cut", progress=False)
    for (k, va), vb in zip(model.state_dict().items(), load_checkpoint(tmp_path / "cut" / "last").state_dict().values()):
        torch.testing.assert_close(va, vb, rtol=0, atol=0, msg=k)
    with pytest.raises(ValueError, match="other settings"):
        train(TrainConfig(data=[tiny_dataset], width=0.125, epochs=3, batch_size=32, seed=4), tmp_path / "cut", progress=False)
    with pytest.raises(ValueError, match="augment contrast"):
        TrainConfig(data=[tiny_dataset], augment={"contrast": 3.0})
    # A run recorded before a setting was added (its record lacks the key) resumes: the
    # missing key holds its default.
    state_path = tmp_path / "cut" / "train_state.json"
    state = json.loads(state_path.read_text())
    del state["config"]["augment"]["erase"]
    state_path.write_text(json.dumps(state))
    train(config, tmp_path / "cut", progress=False)
    with pytest.raises(ValueError, match="other settings"):
        train(TrainConfig(data=[tiny_dataset], width=0.125, epochs=3, batch_size=32, seed=4, augment={"hue": 0.2, "erase": 0.5}),
              tmp_path / "cut", progress=False)


def test_the_extractor_leaves_the_callers_model_as_it_was():
    net = small_net().train()
    before = {k: v.clone() for k, v in net.state_dict().items()}
    extractor = CostmapExtractor(net, layer="conv6")
    costmap = extractor(images(1)[0])
    assert net.training and all(m.training for m in net.modules())
    assert net.conv2.weight.is_contiguous() and not net.conv2.weight.is_contiguous(memory_format=torch.channels_last)
    assert all(torch.equal(v, before[k]) for k, v in net.state_dict().items())
    assert extractor.model is not net and not extractor.model.training
    np.testing.assert_array_equal(costmap, CostmapExtractor(small_net(), layer="conv6")(images(1)[0]))
    # The E2E controller does not change the caller's mode either.
    from airl.control.controllers import E2EController

    E2EController(net)
    assert net.training


def test_read_only_frames_give_the_same_costmap_and_action_without_a_warning():
    import warnings

    from airl.learning.network import NetworkDriver

    net, frame = small_net(), images(1)[0]
    frozen = frame.copy()
    frozen.flags.writeable = False  # as a memory-mapped dataset's frames are
    extractor, driver = CostmapExtractor(net), NetworkDriver(net)
    speeds = np.full(4, 100.0, np.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(extractor(frozen), extractor(frame))
        np.testing.assert_array_equal(driver({"image": frozen, "wheel_speeds": speeds}),
                                      driver({"image": frame, "wheel_speeds": speeds}))


def test_the_literal_rule_joined_depths_and_named_weights():
    from airl.learning.pretrained import bundled

    net, pic = small_net(), images(1)[0]
    raw = net.features(torch.from_numpy(pic)[None], "conv6")[0].mean(0).detach().numpy()
    literal = CostmapExtractor(net, layer="conv6", binarize="literal", out_size=(40, 32))(pic)
    np.testing.assert_array_equal(literal, (raw > 0).astype(np.float32))
    # Two depths: each kernel mean at the costmap's size, divided by its spread, averaged.
    joined = CostmapExtractor(net, layer="pool3+40x32", binarize=None)
    assert joined.layers == ("pool3", "conv6") and joined.layer == "pool3+conv6"
    parts = [cv2_resize(net.features(torch.from_numpy(pic)[None], n)[0].mean(0).detach().numpy()) for n in ("pool3", "conv6")]
    mix = sum(m / m.std() for m in parts) / 2
    np.testing.assert_allclose(joined(pic), (mix - mix.min()) / (mix.max() - mix.min()), atol=1e-5)
    assert set(np.unique(CostmapExtractor(net, layer="pool3+conv6", binarize="triangle")(pic))) <= {0.0, 1.0}
    with pytest.raises(ValueError, match="twice"):
        CostmapExtractor(net, layer="conv6+40x32")
    with pytest.raises(ValueError, match="unknown 'conv9'"):
        CostmapExtractor(net, layer="pool3+conv9")
    with pytest.raises(ValueError, match="need a PanNet"):
        CostmapExtractor(torch.nn.Sequential(torch.nn.Conv2d(3, 2, 3)), layer="0+0")
    assert "pan-cpu-A" in bundled()
    assert CostmapExtractor("pan-cpu-A").model.config.width == 0.25
    with pytest.raises(ValueError, match="no such bundled network"):
        from airl.learning.pretrained import pretrained

        pretrained("pan-nope")


def cv2_resize(m):
    import cv2

    return cv2.resize(m, (160, 128), interpolation=cv2.INTER_LINEAR)


def test_automatic_polarity_inverts_exactly_the_frames_that_mark_the_free_patch_as_cost():
    from airl.learning.costmap import ground_patch

    import airl

    net, pics = small_net(), images(4)
    plain = CostmapExtractor(net, layer="conv4")
    maps = plain(pics)
    patch = ground_patch(airl.Camera())
    assert patch.any() and patch[: 128 // 2].sum() == 0  # the road ahead lies below the horizon
    auto = CostmapExtractor(net, layer="conv4", invert="auto")
    flip = maps[:, patch].mean(1) > 0.5
    expected = np.where(flip[:, None, None], 1.0 - maps, maps)
    np.testing.assert_array_equal(auto(pics), expected)
    # A patch of pixels one frame marks as cost and another as free: both ways at once.
    ahead = (maps[0] > 0.5) & (maps[1] < 0.5)
    both = CostmapExtractor(net, layer="conv4", invert="auto", ahead=ahead)(pics[:2])
    np.testing.assert_array_equal(both[0], 1.0 - maps[0])
    np.testing.assert_array_equal(both[1], maps[1])
    assert "invert='auto'" in repr(auto)
    with pytest.raises(ValueError, match="invert"):
        CostmapExtractor(net, invert="sometimes")
    with pytest.raises(ValueError, match="ahead"):
        CostmapExtractor(net, ahead=patch)
    with pytest.raises(ValueError, match="ahead"):
        CostmapExtractor(net, invert="auto", ahead=np.ones((4, 4), bool))
    with pytest.raises(ValueError, match="ahead"):
        CostmapExtractor(net, invert="auto", out_size=(40, 32))


def test_training_starts_from_given_weights_or_glorot_and_refuses_a_mismatch(tiny_dataset, tmp_path):
    from airl.learning.train import TrainConfig, glorot_, train

    start = tmp_path / "start"
    save_checkpoint(start, small_net(seed=3), {})
    train(TrainConfig(data=[tiny_dataset], width=0.125, epochs=1, batch_size=32, lr=1e-9, init=str(start)), tmp_path / "run", progress=False)
    for (k, va), vb in zip(load_checkpoint(tmp_path / "run" / "last").state_dict().items(), load_checkpoint(start).state_dict().values()):
        torch.testing.assert_close(va, vb, rtol=0, atol=1e-6, msg=k)
    with pytest.raises(ValueError, match="init .*another shape"):
        train(TrainConfig(data=[tiny_dataset], width=0.25, epochs=1, init=str(start)), tmp_path / "wide", progress=False)
    assert not (tmp_path / "wide").exists()
    net = glorot_(PanNet(NetConfig(width=0.125)))
    assert all(float(m.bias.detach().abs().max()) == 0 for m in net.modules() if isinstance(m, (torch.nn.Conv2d, torch.nn.Linear)))
    fan = 3 * 9 + 4 * 9  # conv1: 3 in, 4 out, 3x3
    assert float(net.conv1.weight.detach().abs().max()) <= (6 / fan) ** 0.5
    with pytest.raises(ValueError, match="weight_init"):
        TrainConfig(data=[tiny_dataset], weight_init="he")


def test_the_bundled_weights_costmap_beats_the_papers_rule_on_a_random_look():
    """The frozen layer, rule and polarity on the bundled network, against the paper's
    "activation > 0" read as above the heatmap's mean (``positive``), on the expert's frames of
    a random track in a random look (IoU in the near field, against the true costmap). At
    pool3 a fixed cut of the [0, 1] heatmap at 0.5 scores as Otsu does here (0.26); the
    closed loop chose the rule (docs/looks.md, round 3)."""
    import airl
    from airl import settings
    from airl.evaluation.costmap_score import expert_frames, near_field, score

    frames = expert_frames("random:3", 12, 0)
    mask = near_field(airl.Camera())
    labels = [f["labels"] for f in frames]

    def iou(**kwargs):
        ex = CostmapExtractor("pretrained", layer=settings.AIRL_LAYER, **kwargs)
        return score([ex(f["obs"]["image"]) for f in frames], labels, mask)["iou"]

    frozen = iou(binarize=settings.AIRL_BINARIZE, invert=settings.AIRL_INVERT)
    papers = iou(binarize="positive", invert=settings.AIRL_INVERT)
    assert frozen > papers + 0.1, (frozen, papers)


def test_the_package_carries_the_default_networks_and_a_checkout_the_archived_ones(tmp_path, monkeypatch):
    from pathlib import Path

    from airl.control import make_controller
    from airl.learning.pretrained import NAME, archived, bundled, check_bundled, pretrained

    repo = Path(__file__).parents[1]
    # What a documented method loads by default: AIRL's and E2E's network, the paper-protocol
    # one the comparison names, and (not an E2E network) ACP's.
    assert bundled() == sorted([NAME, "pan-cpu-A"])
    monkeypatch.chdir(repo / "docs")  # anywhere inside a checkout
    assert "pan-cpu-A-aug" in archived() and not set(archived()) & set(bundled())
    assert pretrained("pan-cpu-A-aug").config.width == 0.25
    assert make_controller("e2e:pan-w05-A-aug").model.config.width == 0.5
    monkeypatch.chdir(tmp_path)  # outside one, the archive is not there, and the error says where it is
    assert archived() == []
    with pytest.raises(ValueError, match="no such bundled network.*weights/ folder"):
        check_bundled("pan-cpu-A-aug")


def test_visual_backprop_multiplies_each_deeper_kernel_mean_into_the_shallower_one():
    net, pics = small_net(), images(2)
    vbp = CostmapExtractor(net, layer="conv6", reduce="vbp", binarize=None)
    x = torch.from_numpy(pics)
    means = {n: net.features(x, n).mean(1, keepdim=True).detach() for n in ("conv1", "conv2", "conv3", "conv4", "conv5", "conv6")}
    mask = means["conv6"] * means["conv5"]
    mask = torch.nn.functional.interpolate(mask, size=(64, 80), mode="bilinear", align_corners=False) * means["conv4"] * means["conv3"]
    mask = torch.nn.functional.interpolate(mask, size=(128, 160), mode="bilinear", align_corners=False) * means["conv2"] * means["conv1"]
    raw, single = vbp._raw(pics)
    assert not single and raw.shape == (2, 128, 160)
    np.testing.assert_allclose(raw, mask[:, 0].numpy(), rtol=1e-4, atol=1e-9)
    assert set(np.unique(CostmapExtractor(net, layer="conv6", reduce="vbp")(pics))) <= {0.0, 1.0}
    with pytest.raises(ValueError, match="vbp"):
        CostmapExtractor(net, layer="conv4+pool3", reduce="vbp")
    with pytest.raises(ValueError, match="reduce"):
        CostmapExtractor(net, reduce="median")


def test_decision_weighted_kernels_are_the_taylor_criterion_stored_with_the_network(tmp_path):
    from airl.learning.checkpoint import update_info
    from airl.learning.costmap import kernel_weights

    net, pics = small_net(), images(3)
    speeds = np.full((3, 4), 20.0, np.float32)
    w = kernel_weights(net, pics, speeds, ("conv4", "pool3"))
    assert [len(w["conv4"]), len(w["pool3"])] == [net.conv4.out_channels, net.conv6.out_channels]
    assert all(p.grad is None for p in net.parameters()) and not net.training
    # By hand for one frame at a time: |mean over pixels of a * d steering / d a|, averaged.
    by_hand = np.zeros(net.conv4.out_channels)
    for i in range(3):
        a = net.features(torch.from_numpy(pics[i:i + 1]), "conv4").detach().requires_grad_()
        x = a
        for name in ("pool2", "conv5", "conv6", "pool3"):
            x = getattr(net, name)(x) if name.startswith("pool") else torch.relu(getattr(net, name)(x))
        net.head(x, torch.from_numpy(speeds[i:i + 1]))[0, 1].backward()
        by_hand += (a * a.grad).mean(dim=(2, 3)).abs()[0].detach().double().numpy() / 3
    np.testing.assert_allclose(w["conv4"], by_hand, rtol=1e-4, atol=1e-10)
    # Stored in the checkpoint's JSON, read back by reduce="weighted".
    stem = save_checkpoint(tmp_path / "net", net)
    update_info(stem, {"kernel_weights": w})
    extractor = CostmapExtractor(str(stem), layer="conv4+pool3", reduce="weighted", binarize=None)
    raw, _ = CostmapExtractor(net, layer="conv4", reduce="weighted", binarize=None, kernel_weights=w)._raw(pics)
    acts = net.features(torch.from_numpy(pics), "conv4").detach()
    share = torch.tensor(w["conv4"], dtype=torch.float32) / sum(w["conv4"])
    np.testing.assert_allclose(raw, (acts * share.view(1, -1, 1, 1)).sum(1).numpy(), rtol=1e-4, atol=1e-7)
    assert extractor(pics).shape == (3, 128, 160)
    with pytest.raises(ValueError, match="kernel_weights"):
        CostmapExtractor(net, reduce="weighted")  # none stored
    with pytest.raises(ValueError, match="kernel_weights"):
        CostmapExtractor(net, layer="conv6", reduce="weighted", kernel_weights=w)
    with pytest.raises(ValueError, match="kernel_weights"):
        CostmapExtractor(net, layer="conv4", reduce="weighted", kernel_weights={"conv4": [-1.0] * 8})
    with pytest.raises(ValueError, match="kernel_weights"):
        CostmapExtractor(net, kernel_weights=w)  # only with reduce="weighted"


def test_a_per_pixel_baseline_is_measured_once_and_taken_off_the_heatmap(tmp_path):
    from airl.learning.checkpoint import update_info
    from airl.learning.costmap import heatmap_baseline

    net, pics = small_net(), images(4)
    b = heatmap_baseline(net, pics, ("pool3", "conv4"), batch=3)
    assert not net.training
    plain = CostmapExtractor(net, layer="pool3", binarize=None)
    raw, _ = plain._raw(pics)
    mean, std = np.asarray(b["pool3"]["mean"]), np.asarray(b["pool3"]["std"])
    assert mean.shape == std.shape == raw.shape[1:] == (16, 20)
    np.testing.assert_allclose(mean, raw.mean(0), rtol=1e-4, atol=1e-7)
    np.testing.assert_allclose(std, raw.std(0), rtol=1e-3, atol=1e-6)
    # Stored in the checkpoint's JSON and read back by baseline=...
    stem = save_checkpoint(tmp_path / "net", net)
    update_info(stem, {"heatmap_baseline": b})
    sub, _ = CostmapExtractor(str(stem), layer="pool3", binarize=None, baseline="subtract")._raw(pics)
    np.testing.assert_allclose(sub, raw - mean.astype(np.float32), rtol=1e-5, atol=1e-7)
    z, _ = CostmapExtractor(str(stem), layer="pool3", binarize=None, baseline="standardise")._raw(pics)
    floor = std.mean() * 1e-3
    np.testing.assert_allclose(z, (raw - mean) / np.maximum(std, floor), rtol=1e-4, atol=1e-4)
    # Over the frames it was measured on, each pixel's z-score has mean 0 (where it varies).
    varies = std > floor
    np.testing.assert_allclose(z.mean(0)[varies], 0.0, atol=1e-3)
    costmap = CostmapExtractor(str(stem), layer="conv4+pool3", baseline="subtract")(pics)
    assert costmap.shape == (4, 128, 160) and set(np.unique(costmap)) <= {0.0, 1.0}
    assert "baseline='subtract'" in repr(CostmapExtractor(str(stem), layer="pool3", baseline="subtract"))
    from airl.control.methods import parse_method

    assert parse_method("airl::::::subtract")[1] == {"baseline": "subtract"}  # the method spec's sixth option
    with pytest.raises(ValueError, match="heatmap_baseline"):
        CostmapExtractor(net, baseline="subtract")  # none stored
    with pytest.raises(ValueError, match="heatmap_baseline.*conv6"):
        CostmapExtractor(net, layer="conv6", baseline="subtract", heatmap_baseline=b)
    with pytest.raises(ValueError, match="heatmap_baseline"):
        CostmapExtractor(net, layer="pool3", baseline="subtract", heatmap_baseline={"pool3": {"mean": [[1.0]], "std": [[-1.0]]}})
    with pytest.raises(ValueError, match="measured at"):
        CostmapExtractor(net, layer="pool3", baseline="subtract", heatmap_baseline={"pool3": b["conv4"]})._raw(pics)
    with pytest.raises(ValueError, match="heatmap_baseline"):
        CostmapExtractor(net, layer="pool3", heatmap_baseline=b)  # only with a baseline
    with pytest.raises(ValueError, match="reduce='mean'"):
        CostmapExtractor(net, layer="pool3", reduce="max", baseline="subtract", heatmap_baseline=b)
    with pytest.raises(ValueError, match="baseline: expected one of none, subtract, standardise"):
        CostmapExtractor(net, baseline="divide")
    with pytest.raises(TypeError, match="heatmap_baseline"):
        CostmapExtractor(net, layer="pool3", baseline="subtract", heatmap_baseline=[1.0])


def test_the_heatmap_baseline_command_writes_it_into_the_checkpoint(tiny_dataset, tmp_path):
    import subprocess
    import sys

    stem = save_checkpoint(tmp_path / "net", small_net(), {"epoch": 1})
    weights_before = (tmp_path / "net.safetensors").read_bytes()
    done = subprocess.run([sys.executable, "-m", "airl.cli", "heatmap-baseline", str(stem), "--data", tiny_dataset, "--frames", "20",
                           "--layers", "pool3"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "pool3: 20x16" in done.stdout
    info = load_checkpoint(stem).info
    assert info["epoch"] == 1 and np.asarray(info["heatmap_baseline"]["pool3"]["mean"]).shape == (16, 20)
    assert info["heatmap_baseline_from"] == {"data": tiny_dataset, "frames": 20}
    assert (tmp_path / "net.safetensors").read_bytes() == weights_before
    assert CostmapExtractor(str(stem), layer="pool3", baseline="standardise")(images(1)[0]).shape == (128, 160)
    bad = subprocess.run([sys.executable, "-m", "airl.cli", "heatmap-baseline", str(stem), "--data", str(tmp_path / "none")],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "none" in bad.stderr


def test_the_kernel_weights_command_writes_them_into_the_checkpoint_and_the_weighted_reading_reads_them(tiny_dataset, tmp_path):
    import subprocess
    import sys

    stem = save_checkpoint(tmp_path / "net", small_net(), {"epoch": 1})
    weights_before = (tmp_path / "net.safetensors").read_bytes()
    done = subprocess.run([sys.executable, "-m", "airl.cli", "kernel-weights", str(stem), "--data", tiny_dataset, "--frames", "20",
                           "--layers", "conv6"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "conv6: 16 kernels" in done.stdout
    info = load_checkpoint(stem).info
    assert info["epoch"] == 1 and len(info["kernel_weights"]["conv6"]) == 16
    assert info["kernel_weights_from"] == {"data": tiny_dataset, "frames": 20, "output": "steering", "criterion": "taylor"}
    assert (tmp_path / "net.safetensors").read_bytes() == weights_before
    assert CostmapExtractor(str(stem), layer="conv6", reduce="weighted")(images(1)[0]).shape == (128, 160)
    bad = subprocess.run([sys.executable, "-m", "airl.cli", "kernel-weights", str(stem), "--data", str(tmp_path / "none")],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "none" in bad.stderr

"""Training: the loss falls, a run resumes bit for bit after a kill, DAgger rounds, ACP, and the settings taken from the data."""

import json

import numpy as np
import pytest

import torch

from airl.learning import CheckpointError, NetConfig, PanNet, load_checkpoint, save_checkpoint

from tests.helpers import images, small_net


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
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
    from airl.control.controllers import E2EController
    from airl.control.observation import ObservationError, check_observation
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


@pytest.mark.slow
def test_the_top_down_world_example_takes_its_own_world_through_the_whole_pipeline(tmp_path):
    """A drawn ribbon road seen from above at 96x96, one speed input: collect, train, extract
    and drive through the public API, seeded (a rerun resumes and gives the same report)."""
    import importlib.util
    from pathlib import Path

    from airl.data import DatasetReader

    path = Path(__file__).parents[2] / "examples" / "top_down_world.py"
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

"""MaxEnt IRL with MPPI in the loop: the gradient step moves the planner onto a demonstration,
a run resumes bit for bit, the models and the PU baseline train and load, bad settings are
refused."""

import json

import numpy as np
import pytest
import torch

from airl import Camera

SMALL = {"mppi.horizon": 20}


@pytest.fixture(scope="module")
def irl_dataset(tmp_path_factory):
    """Two episodes of 2 s: frames with a whole 20-step future in each."""
    from airl.data.collect import collect

    root = tmp_path_factory.mktemp("irl") / "data"
    collect(str(root), frames=200, episode_seconds=2.0, num_samples=256, progress=False, shard_frames=100)
    return str(root)


def _config(data, **kw):
    from airl.learning.irl import IrlConfig

    base = dict(data=[data], features="pan-cpu-A", epochs=2, streams=3, max_steps=4, val_frames=8, num_samples=256, planner=SMALL)
    return IrlConfig(**{**base, **kw})


def _weights(folder):
    from airl.learning.checkpoint import load_tensors

    return load_tensors(folder / "last.safetensors")


def _turn_and_planner(planner_settings):
    from airl.learning.irl import LoopPlanner

    camera = Camera()
    planner = LoopPlanner(camera, "point", seed=0, threads=1, planner=planner_settings, num_samples=2048)
    t, v, rate, dt = planner.horizon, 4.0, 0.5, 0.02
    yaw = rate * dt * np.arange(1, t + 1)
    xy = np.cumsum(np.stack([v * dt * np.cos(yaw - rate * dt), v * dt * np.sin(yaw - rate * dt)], 1), 0)
    return camera, planner, np.column_stack([xy, yaw]).astype(np.float32), np.array([0, 0, 0, 0, v, 0, 0], np.float32)


def _fit_pixels(planner_settings, steps=20, block=8):
    """The costmap as 8x8-pixel blocks of free parameters, stepped by mu_E - mu_L with the
    planner in the loop from a flat start: the plan-to-expert distance before and after, and
    the visitations' L1 mismatch after."""
    from airl.learning.irl import modified_hausdorff

    camera, planner, expert, state = _turn_and_planner(planner_settings)
    mu_e, _, _ = camera.visitation(expert)
    h, w = camera.height, camera.width
    theta = np.ones((h // block, w // block), np.float32)
    blocks = lambda m: m.reshape(h // block, block, w // block, block).sum((1, 3))  # noqa: E731

    def plan():
        planner.mppi.reset()
        cost = np.ascontiguousarray(np.kron(theta, np.ones((block, block), np.float32)))
        for _ in range(3):  # settle the warm start on this costmap
            visits, _ = planner.plan(state, cost, 1.0)
        return modified_hausdorff(planner.mppi.nominal_trajectory, expert), visits

    before, _ = plan()
    for _ in range(steps):
        _, mu_l = plan()
        theta = np.maximum(theta - 5.0 * blocks(mu_e - mu_l) / planner.horizon, 0.0)
    after, mu_l = plan()
    return before, after, float(np.abs(blocks(mu_e - mu_l)).sum())


def test_the_maxent_step_moves_the_plan_onto_the_demonstration():
    """With IRL's fixed temperature, gradient steps of mu_E - mu_L bend a plan that went
    straight onto the expert's left turn."""
    before, after, mismatch = _fit_pixels({})
    assert before > 0.3, f"the plan started on the demonstration ({before:.2f} m)"
    assert after < 0.25 * before, f"plan-to-expert distance {before:.2f} m before, {after:.2f} m after"


def test_an_adaptive_temperature_keeps_the_visitations_apart():
    """Why LOOP_PLANNER fixes the temperature: with the image planner's target sample size the
    rollouts' spread stays, the costs' scale grows to no effect, and the mismatch stays."""
    fixed = _fit_pixels({})
    adaptive = _fit_pixels({"mppi.target_ess": 400.0})
    assert adaptive[2] > 2 * fixed[2], f"visitation mismatch {adaptive[2]:.1f} adaptive against {fixed[2]:.1f} fixed"
    assert adaptive[1] > 2 * fixed[1]


def test_training_resumes_bit_for_bit(irl_dataset, tmp_path):
    from airl.learning.irl import train_irl

    whole = train_irl(_config(irl_dataset), tmp_path / "whole", progress=False, threads=1)
    train_irl(_config(irl_dataset, epochs=1), tmp_path / "cut", progress=False, threads=1)
    resumed = train_irl(_config(irl_dataset), tmp_path / "cut", progress=False, threads=1)
    a, b = _weights(tmp_path / "whole"), _weights(tmp_path / "cut")
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    drop = lambda h: [{k: v for k, v in r.items() if k != "seconds"} for r in h]  # noqa: E731
    assert drop(whole["history"]) == drop(resumed["history"])
    rec = whole["history"][-1]
    assert rec["frames"] == 12 and np.isfinite(rec["val_plan_distance"]) and rec["train_outside"] > 0
    # The head's frozen features are not in the checkpoint, and learning moved the head.
    assert not any(k.startswith("core.features.") for k in a)
    first = json.loads((tmp_path / "whole" / "irl_state.json").read_text())
    assert first["epoch"] == 2 and (tmp_path / "whole" / "loss.png").is_file()
    with pytest.raises(ValueError, match="other settings"):
        train_irl(_config(irl_dataset, lr=0.5), tmp_path / "whole", progress=False, threads=1)


def test_the_costmap_regulariser_lowers_the_cost_and_old_runs_resume(irl_dataset, tmp_path):
    from airl.data.format import DatasetReader
    from airl.learning.irl import train_irl
    from airl.learning.irl_model import load_irl

    image = torch.from_numpy(DatasetReader(irl_dataset)[0]["image"][None].copy())
    means = {}
    for reg in (0.0, 1.0):
        train_irl(_config(irl_dataset, epochs=1, costmap_reg=reg, lr=1e-2), tmp_path / f"r{reg}", progress=False, threads=1)
        with torch.no_grad():
            means[reg] = float(load_irl(tmp_path / f"r{reg}" / "last")(image)[0].mean())
    assert means[1.0] < means[0.0] - 0.05, means
    # A run made before the setting existed holds no costmap_reg: it reads as the default.
    state_json = tmp_path / "r0.0" / "irl_state.json"
    state = json.loads(state_json.read_text())
    del state["config"]["costmap_reg"]
    state_json.write_text(json.dumps(state))
    assert train_irl(_config(irl_dataset, epochs=2, lr=1e-2), tmp_path / "r0.0", progress=False, threads=1)["history"][-1]["epoch"] == 2


def test_a_checkpoint_loads_into_the_costmap_it_trained_and_refuses_other_features(irl_dataset, tmp_path):
    from airl.data.format import DatasetReader
    from airl.learning.checkpoint import CheckpointError
    from airl.learning.irl import train_irl
    from airl.learning.irl_model import build_model, load_irl

    train_irl(_config(irl_dataset, epochs=1), tmp_path / "run", progress=False, threads=1)
    model = load_irl(tmp_path / "run" / "last")
    image = torch.from_numpy(DatasetReader(irl_dataset)[0]["image"][None].copy())
    with torch.no_grad():
        cost, _ = model(image)
    assert cost.shape == (1, 128, 160) and bool((cost >= 0).all()) and float(model.outside().detach()) > 0
    fresh = build_model(_config(irl_dataset))
    with torch.no_grad():
        assert not torch.equal(fresh(image)[0], cost), "the loaded head is the untrained one"
    meta = json.loads((tmp_path / "run" / "last.json").read_text())
    (tmp_path / "run" / "last.json").write_text(json.dumps({**meta, "features_sha256": "0" * 64}))
    with pytest.raises(CheckpointError, match="another"):
        load_irl(tmp_path / "run" / "last")
    with pytest.raises(CheckpointError, match="not an airl IRL"):
        load_irl(tmp_path / "run" / "irl_state")


@pytest.mark.parametrize("kw", [{"model": "acp", "acp_width": 4}, {"loss": "pu"}])
def test_acp_from_scratch_and_the_pu_baseline_train(irl_dataset, tmp_path, kw):
    from airl.learning.irl import train_irl
    from airl.learning.irl_model import load_irl

    result = train_irl(_config(irl_dataset, epochs=1, **kw), tmp_path / "run", progress=False, threads=1)
    rec = result["history"][-1]
    assert np.isfinite(rec["train_loss"]) and np.isfinite(rec["val_plan_distance"])
    model = load_irl(tmp_path / "run" / "last")
    assert model.activation == ("sigmoid" if kw.get("loss") == "pu" else "softplus")


def test_the_pu_risk_prefers_free_on_the_footprint():
    from airl.learning.irl import _pu_risk

    free = torch.zeros(1, 8, 8, dtype=torch.bool)
    free[0, 4:, 3:5] = True
    right = torch.where(free, 0.1, 0.9)
    wrong = torch.where(free, 0.9, 0.1)
    assert float(_pu_risk(right, free, 0.3)) < float(_pu_risk(wrong, free, 0.3))


@pytest.mark.parametrize("kw, match", [
    ({"model": "unet"}, "model"), ({"loss": "bce"}, "loss"), ({"footprint": "wheel"}, "footprint"),
    ({"streams": 0}, "streams"), ({"lr": 0}, "lr"), ({"pu_prior": 1.0}, "pu_prior"), ({"max_steps": 0}, "max_steps"),
    ({"planner": {"crash.coeff": 2.0}}, "crash.coeff"), ({"planner": {"speed.desired_speed": 3.0}}, "speed.desired_speed"),
    ({"data": []}, "data"), ({"costmap_reg": -1e-3}, "costmap_reg"), ({"costmap_reg": 1e-2, "loss": "pu"}, "costmap_reg"),
])
def test_bad_settings_are_value_errors_naming_them(kw, match):
    from airl.learning.irl import IrlConfig

    with pytest.raises(ValueError, match=match):
        IrlConfig(**{"data": ["d"], **kw})


def test_the_modified_hausdorff_distance():
    from airl.learning.irl import modified_hausdorff

    a = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    assert modified_hausdorff(a, a) == 0.0
    assert modified_hausdorff(a, a + [0.0, 0.5]) == pytest.approx(0.5)
    assert modified_hausdorff(a, a[:1]) == pytest.approx(1.0)  # the mean nearest distance of the longer path
    with pytest.raises(ValueError):
        modified_hausdorff(a, a[:0])


def test_the_cli_trains_and_refuses_bad_input(irl_dataset, tmp_path, capsys):
    from airl.cli import main

    assert main(["train-irl", "--data", irl_dataset, "--out", str(tmp_path / "run"), "--features", "pan-cpu-A", "--epochs", "1",
                 "--max-steps", "2", "--streams", "2", "--val-frames", "4", "--footprint", "point", "--threads", "1", "--quiet"]) == 0
    assert "plan-to-expert distance" in capsys.readouterr().out
    assert main(["train-irl", "--data", str(tmp_path / "none"), "--out", str(tmp_path / "x")]) == 2
    assert not (tmp_path / "x").exists()
    # The loop planner's settings: a drive-time-only one is refused by name, a planner one is kept.
    assert main(["train-irl", "--data", irl_dataset, "--out", str(tmp_path / "y"), "--set", "crash.coeff=1"]) == 2
    assert "crash.coeff" in capsys.readouterr().err and not (tmp_path / "y").exists()
    assert main(["train-irl", "--data", irl_dataset, "--out", str(tmp_path / "z"), "--features", "pan-cpu-A", "--epochs", "1",
                 "--max-steps", "1", "--streams", "2", "--val-frames", "2", "--set", "mppi.noise_std=0.7,0.6", "--threads", "1",
                 "--quiet"]) == 0
    assert json.loads((tmp_path / "z" / "irl_state.json").read_text())["config"]["planner"] == {"mppi.noise_std": [0.7, 0.6]}

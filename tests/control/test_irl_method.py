"""The ``irl`` method: image-space MPPI on a costmap learned by MaxEnt IRL, with the planner it
was fitted with (the speed and image cost terms alone, a fixed temperature, its checkpoint's
out-of-view cost and footprint); the ``image.*`` and ``crash.coeff`` settings behind it."""

import numpy as np
import pytest

from airl.control import OBSERVATION_KEYS, ObservationError, make_controller
from airl.control.methods import settings_in_force
from airl.sim import TrackEnv


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """An untrained head over the bundled A-only network, saved as train-irl saves it, with
    its out-of-view cost moved off the start so that the method must read it."""
    import torch

    from airl.learning.irl import IrlConfig
    from airl.learning.irl_model import build_model, save_irl

    config = IrlConfig(data=["unused"], features="pan-cpu-A")
    torch.manual_seed(0)
    model = build_model(config)
    with torch.no_grad():
        model.outside_logit.fill_(2.0)
    return str(save_irl(tmp_path_factory.mktemp("irl") / "ck", model, config))


def _obs(env):
    obs, info = env.reset(seed=0)
    return {k: obs[k] for k in OBSERVATION_KEYS}


def test_irl_plans_on_the_continuous_learned_costmap_with_the_terms_it_was_fitted_with(checkpoint):
    from airl.control.sources import IrlSource
    from airl.learning.irl_model import outside_cost

    c = make_controller(f"irl:{checkpoint}", track="B")
    assert isinstance(c.source, IrlSource) and c.privileged is False
    assert c.mppi.cost_names == ["SpeedCost", "ImageCost"]
    assert c.mppi.config.target_ess == 0.0
    u = c(_obs(TrackEnv("B")))
    assert u.shape == (2,) and np.all(np.abs(u) <= 1.0)
    assert c.costmap.dtype == np.float32 and c.costmap.shape == (128, 160)
    assert len(np.unique(c.costmap)) > 100 and c.costmap.min() >= 0.0  # a value per pixel, no threshold
    learned = outside_cost(checkpoint)
    assert learned == pytest.approx(np.log1p(np.exp(2.0)), rel=1e-6)
    record = settings_in_force(f"irl:{checkpoint}")
    assert record["image.outside_cost"] == pytest.approx(learned, rel=1e-6) and record["image.footprint"] is True
    assert not any(k.startswith(("crash.", "clearance.")) for k in record)
    assert c.settings_in_force["image.outside_cost"] == record["image.outside_cost"]
    with pytest.raises(ObservationError, match="never the pose"):
        c({**_obs(TrackEnv("B")), "pose": np.zeros(3)})


def test_the_callers_settings_win_over_the_checkpoints(checkpoint):
    c = make_controller(f"irl:{checkpoint}", track="B", settings={"image.outside_cost": 3.0, "image.footprint": False})
    assert settings_in_force(f"irl:{checkpoint}", {"image.outside_cost": 3.0})["image.outside_cost"] == 3.0
    assert c.settings_in_force["image.outside_cost"] == 3.0 and c.settings_in_force["image.footprint"] is False


def test_a_checkpoints_drive_settings_are_driven_with_and_yield_to_the_callers(checkpoint, tmp_path):
    from pathlib import Path

    from airl.learning.irl_model import drive_settings, with_drive_settings

    assert drive_settings(checkpoint) == {} and settings_in_force(f"irl:{checkpoint}")["image.coeff"] == 1.0
    scaled = str(with_drive_settings(checkpoint, tmp_path / "scaled", {"image.coeff": 3}))
    assert Path(scaled + ".safetensors").read_bytes() == Path(checkpoint + ".safetensors").read_bytes()
    assert drive_settings(scaled) == {"image.coeff": 3.0}
    assert settings_in_force(f"irl:{scaled}")["image.coeff"] == 3.0
    assert settings_in_force(f"irl:{scaled}", {"image.coeff": 5.0})["image.coeff"] == 5.0
    c = make_controller(f"irl:{scaled}", track="B")
    assert c.settings_in_force["image.coeff"] == 3.0
    assert c.settings_in_force["image.outside_cost"] == settings_in_force(f"irl:{checkpoint}")["image.outside_cost"]


@pytest.mark.parametrize("drive, match", [({"image.outside_cost": 1.0}, "learned with the costmap"),
                                          ({"image.footprint": 0}, "learned with the costmap"),
                                          ({"extractor.layer": 1}, "heatmap"),
                                          ({"image.coeff": "ten"}, "finite number"),
                                          ({"image.coeff": True}, "finite number"),
                                          ({"image.coeff": float("nan")}, "finite number"),
                                          ([1.0], "must map")])
def test_a_drive_setting_the_checkpoint_may_not_carry_is_refused_naming_it(checkpoint, tmp_path, drive, match):
    import json

    from airl.learning.irl_model import with_drive_settings

    with pytest.raises(ValueError, match=match):
        with_drive_settings(checkpoint, tmp_path / "copy", drive)
    assert not (tmp_path / "copy.json").exists()
    written = with_drive_settings(checkpoint, tmp_path / "hand", {"image.coeff": 2.0})
    meta = json.loads(written.with_suffix(".json").read_text())
    meta["drive"] = drive
    written.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=match):
        make_controller(f"irl:{written}", track="B")


def test_a_drive_setting_the_planner_does_not_know_is_refused_by_name(checkpoint, tmp_path):
    import json

    from airl.learning.irl_model import with_drive_settings

    written = with_drive_settings(checkpoint, tmp_path / "hand", {"image.coeff": 2.0})
    meta = json.loads(written.with_suffix(".json").read_text())
    meta["drive"] = {"image.cof": 2.0}
    written.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="image.cof"):
        make_controller(f"irl:{written}", track="B")


def test_an_unknown_irl_checkpoint_is_a_value_error_naming_it(tmp_path):
    with pytest.raises(ValueError, match="no such IRL costmap"):
        make_controller("irl:nope", track="B")
    (tmp_path / "other.json").write_text('{"format": "airl-checkpoint"}')
    (tmp_path / "other.safetensors").write_bytes(b"")
    with pytest.raises(ValueError, match="not an airl IRL"):
        make_controller(f"irl:{tmp_path / 'other'}", track="B")


def test_crash_coeff_0_leaves_the_crash_term_out_and_image_coeff_adds_the_image_term():
    env = TrackEnv("B")
    plain = make_controller("oracle", track=env.track)
    assert "ImageCrashCost" in plain.mppi.cost_names and "ImageCost" not in plain.mppi.cost_names
    swapped = make_controller("oracle", track=env.track, settings={"crash.coeff": 0.0, "image.coeff": 0.5})
    assert "ImageCrashCost" not in swapped.mppi.cost_names and "ImageCost" in swapped.mppi.cost_names
    assert swapped.settings_in_force["image.coeff"] == 0.5
    with pytest.raises(ValueError, match="image"):
        make_controller("oracle", track=env.track, costs=[], settings={"image.coeff": 1.0})


def test_the_plain_method_loads_the_bundled_irl_costmap():
    import torch

    from airl.learning.irl_model import drive_settings, load_irl, outside_cost
    from airl.learning.pretrained import IRL_NAME, bundled_irl, bundled, weights_path

    assert IRL_NAME in bundled_irl() and IRL_NAME not in bundled()  # not an E2E network
    want = load_irl(weights_path(IRL_NAME)).state_dict()
    got = make_controller("irl", track="B").source.model.state_dict()
    assert all(torch.equal(got[k], v) for k, v in want.items())
    assert settings_in_force("irl")["image.outside_cost"] == pytest.approx(outside_cost(weights_path(IRL_NAME)), rel=1e-6)
    # The default drives at the scale chosen for it on validation (figure irl-scale); the
    # paper's protocol's costmap stays loadable by name, at the method's own scale.
    assert settings_in_force("irl")["image.coeff"] == drive_settings(weights_path(IRL_NAME))["image.coeff"] > 1.0
    assert "irl-head-A" in bundled_irl() and settings_in_force("irl:irl-head-A")["image.coeff"] == 1.0

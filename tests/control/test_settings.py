"""One settings tree: the record matches what was built, every recorded ``--set`` replays, and
no setting given beside the object it would set is ignored."""

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings as hsettings, strategies as st

from airl.control import ImageMppiController, make_controller
from airl.control.methods import METHODS, settings_in_force

REPO = Path(__file__).parents[2]


class BlankCostmap:
    privileged = False

    def reset(self):
        pass

    def __call__(self, obs, info=None):
        return np.zeros((128, 160), np.float32)


def _costs():
    from airl.costs import ImageCrashCost, SpeedCost

    return [SpeedCost(desired_speed=3.0), ImageCrashCost(coeff=2.0)]


@pytest.mark.parametrize("method", [*METHODS, "airl:conv4:adaptive", "airl:pool3:otsu::auto"])
@pytest.mark.parametrize("with_costs", [False, True])
def test_the_record_is_what_make_controller_builds_for_every_method(method, with_costs):
    import airl

    track = airl.Track.named("B")
    costs = _costs() if with_costs else None
    if with_costs and not METHODS[method.split(":")[0]].image_space:  # no planner to take them
        with pytest.raises(TypeError, match="costs: the method"):
            make_controller(method, track=track, costs=costs)
        with pytest.raises(ValueError, match="costs: .*not an image-space method"):
            settings_in_force(method, costs=costs)
        return
    controller = make_controller(method, track=track, **({"costs": costs} if with_costs else {}))
    built = getattr(controller, "settings_in_force", {})
    record = settings_in_force(method, costs=costs, desired_speed=None if with_costs else track.desired_speed)
    assert record == built
    if with_costs and record:
        assert not any(k.startswith("clearance.") for k in record)  # no clearance term is in force
        assert record["crash.coeff"] == 2.0 and len(record["costs"]) == 2


def _recorded_settings():
    """Every ``--set``/``--planner`` item and ``--variants NAME=KEY=VALUE,...`` recorded in the
    figure registry and the records, placeholders (``V``, ``{work}``, ``KEY``, a mask file) aside."""
    texts = [REPO / "research/figures.toml", *(REPO / "docs/results").glob("*.md"), *(REPO / "docs/research").glob("*.md"),
             *(REPO / "docs").glob("*.md"), REPO / "README.md"]
    items = set()
    item = re.compile(r"^[a-z_]+(\.[a-z_]+)?=[^\s`\"|{}]+$")
    for path in texts:
        for flag, body in re.findall(r"--(set|planner|variants) ([^`\"|\n]*)", path.read_text()):
            for word in body.split():
                if word.startswith("--"):
                    break
                if flag == "variants":
                    parts = word.partition("=")[2].split(",") if word.count("=") > 1 else []
                else:
                    parts = [word]
                items.update(p for p in parts if item.match(p) and not re.search(r"=[A-Z]+$", p) and not p.startswith("crash.ego_mask=") and "..." not in p)
    return sorted(items)


def test_every_recorded_setting_replays():
    from airl.settings import RENAMED, parse_settings

    recorded = _recorded_settings()
    assert len(recorded) > 30 and "model=dynamic" in recorded and "clearance.weight=0" in recorded
    old = []
    for item in recorded:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            parsed = parse_settings([item])
        key = item.partition("=")[0]
        if key in RENAMED:
            old.append(key)
            assert [str(w.message) for w in caught if issubclass(w.category, DeprecationWarning)], item
            assert list(parsed) == [RENAMED[key]]
        else:
            assert not caught and list(parsed) == [key]
    assert old, "the records keep some old names; they must still parse"


#: Settings of each object with a value other than the default, and where the built planner shows it.
CHANGED = {
    "mppi.target_ess": 100.0, "mppi.iterations": 2, "mppi.num_samples": 512, "mppi.horizon": 30,
    "model.name": "dynamic", "model.integrator": "rk4",
    "speed.coeff": 0.5, "speed.desired_speed": 3.5,
    "crash.coeff": 5.0, "crash.memory": 3, "crash.outside_cost": 2.0, "crash.footprint": False,
    "clearance.weight": 1.0, "clearance.reach": 1.5,
}
#: The object given beside the settings, and the prefixes of the settings it replaces.
OBJECTS = {"costs": ("speed.", "crash.", "clearance."), "mppi_config": ("mppi.",), "model": ("model.",)}


def _object(name):
    import airl

    return {"costs": _costs, "mppi_config": airl.MppiConfig, "model": airl.BicycleModel}[name]()


@hsettings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(keys=st.sets(st.sampled_from(sorted(CHANGED)), max_size=4), objects=st.sets(st.sampled_from(sorted(OBJECTS))),
       old=st.booleans())
def test_a_setting_beside_the_object_it_sets_is_refused_or_else_takes_effect(keys, objects, old):
    """Drawn settings beside drawn ``costs=``, ``mppi_config=`` and ``model=``: a setting one
    of them replaces is a ValueError naming both; any other takes effect in the built planner
    (under its old name too, with a warning)."""
    from airl.settings import RENAMED

    new_to_old = {v: k for k, v in RENAMED.items()}
    given_settings = {(new_to_old.get(k, k) if old else k): CHANGED[k] for k in keys}
    clash = sorted(k for k in keys for o in objects if k.startswith(OBJECTS[o]))
    kwargs = {o: _object(o) for o in objects}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        if clash:
            with pytest.raises(ValueError) as error:
                ImageMppiController(BlankCostmap(), settings=given_settings, **kwargs)
            for key in clash:
                assert key in str(error.value)
            return
        c = ImageMppiController(BlankCostmap(), settings=given_settings, **kwargs)
    record = c.settings_in_force
    for key in keys:
        if key == "crash.footprint":
            assert record[key] is CHANGED[key]
        else:
            assert record[key] == pytest.approx(CHANGED[key]) if isinstance(CHANGED[key], float) else record[key] == CHANGED[key], key
    for o in objects:  # what the object given holds is what runs
        if o == "model":
            assert record["model.name"] == "kinematic"
        if o == "mppi_config":
            assert record["mppi.num_samples"] == 2048
        if o == "costs":
            assert record["crash.coeff"] == 2.0 and not any(k.startswith("clearance.") for k in record)

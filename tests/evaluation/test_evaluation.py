"""`airl eval`: the grid, the outputs, resume, and bad input."""

import csv
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import torch  # noqa: F401

from airl.evaluation import FIELDS, evaluate, plan, read_rows  # noqa: E402


@pytest.mark.slow
def test_eval_smoke_writes_csv_table_and_figures_and_resumes(tmp_path):
    specs = plan(["airl", "e2e", "expert"], ["B", "random:3"], ["ccw"], attempts=1, laps=0.05)
    rows = evaluate(specs, tmp_path, workers=1, progress=False)
    assert len(rows) == 6 and set(rows[0]) == set(FIELDS)
    table = (tmp_path / "table.md").read_text()
    assert "| B | airl | 1 |" in table and "| random:3 | expert | 1 |" in table
    for fig in ("travel_distance.png", "costmaps.png"):
        assert (tmp_path / fig).stat().st_size > 5000
    # Interrupted after two runs: the rest is redone, and redone runs equal the first ones.
    lines = (tmp_path / "runs.csv").read_text().splitlines(keepends=True)
    (tmp_path / "runs.csv").write_text("".join(lines[:3]))
    again = evaluate(specs, tmp_path, workers=1, progress=False)
    key = lambda r: (r["method"], r["track"], r["attempt"])  # noqa: E731
    strip = lambda r: {k: v for k, v in r.items() if not k.startswith("latency")}  # noqa: E731
    assert sorted(map(strip, again), key=key) == sorted(map(strip, rows), key=key)
    assert len(read_rows(tmp_path / "runs.csv")) == 6
    # Killed while writing a row: the torn row is cut and run again.
    text = (tmp_path / "runs.csv").read_text()
    (tmp_path / "runs.csv").write_text(text[: len(text) - 25])
    third = evaluate(specs, tmp_path, workers=1, progress=False)
    assert sorted(map(strip, third), key=key) == sorted(map(strip, rows), key=key)


def test_the_grid_is_methods_tracks_directions_attempts():
    specs = plan(["airl:conv4:adaptive", "e2e"], ["A", "C"], ["ccw", "cw"], attempts=3, laps=1)
    assert len(specs) == 2 * 2 * 2 * 3
    # Every method meets the same starts.
    seeds = {(s.track, s.direction, s.attempt): set() for s in specs}
    for s in specs:
        seeds[(s.track, s.direction, s.attempt)].add(s.seed)
    assert all(len(v) == 1 for v in seeds.values())


@pytest.mark.parametrize("args,match", [
    (["--methods", "acp2"], "unknown method"),
    (["--tracks", "Z"], "unknown track"),
    (["--tracks", "random:x"], "integer seed"),
    (["--attempts", "0"], "attempts"),
])
def test_eval_bad_input(tmp_path, args, match):
    done = subprocess.run([sys.executable, "-m", "airl.cli", "eval", "--out", str(tmp_path / "e"), *args, "--quiet"], capture_output=True, text=True)
    assert done.returncode == 2 and match in done.stderr


@pytest.mark.slow
def test_eval_refuses_to_resume_other_settings(tmp_path):
    base = [sys.executable, "-m", "airl.cli", "eval", "--out", str(tmp_path), "--methods", "expert", "--tracks", "B",
            "--directions", "ccw", "--attempts", "1", "--laps", "0.02", "--workers", "1", "--quiet"]
    assert subprocess.run(base, capture_output=True, text=True).returncode == 0
    other = subprocess.run(base[:-1] + ["--seed", "9", "--quiet"], capture_output=True, text=True)
    assert other.returncode == 2 and "other settings" in other.stderr


@pytest.mark.slow
def test_eval_extends_with_more_attempts_and_methods(tmp_path):
    """The runs already written stay; only the new cells run."""
    base = [sys.executable, "-m", "airl.cli", "eval", "--out", str(tmp_path), "--tracks", "B", "--directions", "ccw",
            "--laps", "0.02", "--workers", "1", "--quiet"]
    assert subprocess.run(base + ["--methods", "expert", "--attempts", "1"], capture_output=True, text=True).returncode == 0
    first = read_rows(tmp_path / "runs.csv")
    more = subprocess.run(base + ["--methods", "expert", "oracle", "--attempts", "2"], capture_output=True, text=True)
    assert more.returncode == 0, more.stderr
    rows = read_rows(tmp_path / "runs.csv")
    assert rows[0] == first[0] and len(rows) == 4
    assert sorted((r["method"], r["attempt"]) for r in rows) == [("expert", 0), ("expert", 1), ("oracle", 0), ("oracle", 1)]
    # A narrower evaluation (a figure's earlier step, resumed) runs nothing new; its table is
    # of the runs it names, and the folder keeps the union.
    fewer = subprocess.run(base + ["--methods", "oracle", "--attempts", "1"], capture_output=True, text=True)
    assert fewer.returncode == 0, fewer.stderr
    assert read_rows(tmp_path / "runs.csv") == rows
    table = (tmp_path / "table.md").read_text()
    assert "| oracle |" in table and "| expert |" not in table
    config = json.loads((tmp_path / "eval.json").read_text())
    assert config["methods"] == ["expert", "oracle"] and config["attempts"] == 2
    assert set(json.loads((tmp_path / "settings.json").read_text())["methods"]) == {"expert", "oracle"}
    # The wider one again still finds every run done.
    again = subprocess.run(base + ["--methods", "expert", "oracle", "--attempts", "2"], capture_output=True, text=True)
    assert again.returncode == 0 and read_rows(tmp_path / "runs.csv") == rows
    # Any other setting is refused beside a narrower one, whichever side names it.
    planner = subprocess.run(base + ["--methods", "oracle", "--attempts", "1", "--planner", "iterations=2"], capture_output=True, text=True)
    assert planner.returncode == 2 and "other settings" in planner.stderr
    made_with = [*base[:5], str(tmp_path / "p"), *base[6:]]
    assert subprocess.run(made_with + ["--methods", "expert", "--attempts", "1", "--planner", "iterations=2"], capture_output=True).returncode == 0
    without = subprocess.run(made_with + ["--methods", "expert", "--attempts", "1"], capture_output=True, text=True)
    assert without.returncode == 2 and "other settings" in without.stderr


@pytest.mark.slow
def test_the_same_sweep_runs_on_a_local_ray_instance(tmp_path):
    import ray
    specs = plan(["expert", "e2e"], ["B"], ["ccw"], attempts=1, laps=0.03)
    try:
        rows = evaluate(specs, tmp_path / "ray", ray_address="local", progress=False)
    finally:
        ray.shutdown()
    local = evaluate(specs, tmp_path / "pool", workers=1, progress=False)
    strip = lambda r: {k: v for k, v in r.items() if not k.startswith("latency")}  # noqa: E731
    assert sorted(map(strip, rows), key=lambda r: r["method"]) == sorted(map(strip, local), key=lambda r: r["method"])


def _processes_with(marker: str) -> list[int]:
    import os
    from pathlib import Path

    found = []
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            if marker.encode() in (proc / "environ").read_bytes():
                found.append(int(proc.name))
        except OSError:
            pass
    return [p for p in found if p != os.getpid()]


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigterm_stops_the_sweep_and_its_workers_and_keeps_the_runs(tmp_path):
    import os
    import signal
    import time
    import uuid

    marker = f"AIRL_TEST_{uuid.uuid4().hex}"
    cmd = [sys.executable, "-m", "airl.cli", "eval", "--out", str(tmp_path), "--methods", "expert", "--tracks", "B",
           "--directions", "ccw", "cw", "--attempts", "20", "--laps", "0.05", "--workers", "2", "--quiet"]
    proc = subprocess.Popen(cmd, env={**os.environ, marker: "1"}, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    csv_path = tmp_path / "runs.csv"
    deadline = time.time() + 120
    while time.time() < deadline and (not csv_path.exists() or len(csv_path.read_text().splitlines()) < 3):
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    t0 = time.time()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "resume" in err
    # The queued runs are dropped, not run to the end (that took 30 s and more).
    assert time.time() - t0 < 15
    time.sleep(1.0)
    assert _processes_with(marker) == []
    kept = read_rows(csv_path)
    assert 2 <= len(kept) < 40


def test_the_table_counts_a_finished_open_course_as_a_lap():
    from airl import Track
    from airl.evaluation.report import table

    length = Track.preset("C").length
    row = dict(method="expert", track="C", direction="ccw", attempt=0, seed=0, distance=length, progress=length, laps=0, crashed=0,
               seconds=13.0, mean_cross_track=0.01, max_cross_track=0.04, latency_p50_ms=3.0, latency_p99_ms=9.0, faults=0, safe_stops=0)
    half = {**row, "attempt": 1, "distance": length / 2, "progress": length / 2, "crashed": 1}
    assert "| C | expert | 2 | " in table([row, half]) and " | 0.50 | 1/2 | " in table([row, half])


def test_planner_overrides_are_typed_and_checked():
    from airl.evaluation.experiment import plan
    from airl.settings import parse_planner

    assert parse_planner(["crash.footprint=0", "mppi.target_ess=200", "mppi.iterations=2", "model.name=dynamic"]) == {
        "crash.footprint": False, "mppi.target_ess": 200.0, "mppi.iterations": 2, "model.name": "dynamic"}
    for bad, match in ((["speed=3"], "KEY one of crash.footprint"), (["crash.footprint=maybe"], "not a bool"),
                       (["mppi.iterations=two"], "not an int"), (["mppi.target_ess"], "expected KEY=VALUE"),
                       (["mppi.noise_std=0.3"], "2 comma-separated numbers"), (["mppi.seed=3"], "KEY one of"),
                       (["speed.desired_speed=fast"], "not a number"), (["crash.memory=1", "crash.memory=2"], "given twice")):
        with pytest.raises(ValueError, match=match):
            parse_planner(bad)
    specs = plan(["oracle"], ["B"], ["ccw"], 1, 1.0, planner={"mppi.target_ess": 100.0, "mppi.noise_std": [0.3, 0.2]})
    assert specs[0].planner == (("mppi.noise_std", (0.3, 0.2)), ("mppi.target_ess", 100.0))  # hashable: the cache's key
    hash(specs[0])


def test_old_setting_names_still_work_with_a_warning_naming_the_new_key():
    from airl.settings import RENAMED, canonical, parse_settings

    with pytest.warns(DeprecationWarning, match="'footprint' is now 'crash.footprint'"):
        assert parse_settings(["footprint=0", "target_ess=200"]) == {"crash.footprint": False, "mppi.target_ess": 200.0}
    with pytest.warns(DeprecationWarning), pytest.raises(ValueError, match="given twice"):
        parse_settings(["clearance=1", "clearance.weight=2"])
    with pytest.warns(DeprecationWarning), pytest.raises(ValueError, match="one setting"):
        canonical({"model": "dynamic", "model.name": "dynamic"})
    assert set(RENAMED.values()) <= set(__import__("airl.settings", fromlist=["x"]).setting_names())


def test_eval_cli_old_planner_option_warns_and_may_not_repeat_a_set_key(tmp_path, capsys):
    from airl.cli import main

    args = ["eval", "--out", str(tmp_path / "e"), "--methods", "oracle", "--tracks", "B", "--attempts", "0"]
    with pytest.warns(DeprecationWarning, match="--planner is now --set"):
        assert main([*args, "--planner", "crash.footprint=0", "--set", "crash.footprint=1"]) == 2
    assert "given twice" in capsys.readouterr().err and not (tmp_path / "e").exists()


def test_set_changes_what_the_controller_uses_and_refuses_what_does_not_apply():
    from airl.control.methods import make_controller, settings_in_force
    from airl import settings
    from airl.settings import parse_settings, setting_names

    given = parse_settings(["mppi.num_samples=256", "mppi.noise_std=0.2,0.1", "crash.coeff=0.5", "speed.coeff=2.5",
                            "speed.desired_speed=3", "extractor.layer=conv6", "extractor.binarize=otsu", "mppi.target_ess=100",
                            "mppi.actuator_lag=0.1", "extractor.border=4", "extractor.islands=200"])
    c = make_controller("airl", settings=given, desired_speed=5.0)
    cfg = c.mppi.config
    assert cfg.num_samples == 256 and cfg.target_ess == 100.0 and np.allclose(cfg.noise_std, [0.2, 0.1])
    assert np.isclose(cfg.actuator_lag, 0.1)
    assert (c.source.extractor.layer, c.source.extractor.binarize, c.source.extractor.border) == ("conv6", "otsu", 4)
    assert c.source.extractor.islands == 200
    speed, crash, clearance = c.costs
    assert np.isclose(speed.coeff, 2.5) and np.isclose(speed.desired_speed, 3.0)  # given, it wins over the track's
    assert clearance.weight == settings.IMAGE_PLANNER["clearance.weight"]
    assert np.isclose(crash.coeff, 0.5) and crash.footprint is None  # AIRL's own: the CG
    assert len(make_controller("airl", settings={"clearance.weight": 0.0}, desired_speed=5.0).costs) == 2
    # Nothing given: the frozen values, read from the Rust defaults.
    plain = make_controller("airl", desired_speed=5.0)
    assert plain.mppi.config.num_samples == setting_names()["mppi.num_samples"] == 2048
    frozen = (plain.source.extractor.layer, plain.source.extractor.binarize, plain.source.extractor.border)
    assert frozen == (settings.AIRL_LAYER, settings.AIRL_BINARIZE, settings.AIRL_BORDER) == ("pool3", "otsu", 0)
    assert plain.source.extractor.islands == settings.AIRL_ISLANDS == 0
    assert plain.source.extractor.runtime == settings.AIRL_RUNTIME == "torch"
    if importlib.util.find_spec("onnxruntime") and importlib.util.find_spec("onnx"):
        ort = make_controller("airl", settings={"extractor.runtime": "onnxruntime"}, desired_speed=5.0)
        assert ort.source.extractor._ort is not None and ort.settings_in_force["extractor.runtime"] == "onnxruntime"
    force = settings_in_force("airl:conv4:otsu", {"crash.coeff": 0.5})
    assert force["extractor.layer"] == "conv4" and force["crash.coeff"] == 0.5 and force["crash.footprint"] is False
    assert "extractor.layer" not in settings_in_force("acp") and settings_in_force("e2e") == {}
    for method, bad, match in (("acp", {"extractor.layer": "conv6"}, "no feature extractor"),
                               ("airl:conv4:otsu", {"extractor.layer": "conv6"}, "already names it"),
                               ("e2e", {"crash.coeff": 0.5}, "not an image-space method"),
                               ("airl", {"nope": 1}, "unknown"),
                               ("airl", {"extractor.runtime": "tvm"}, "runtime: expected one of torch, onnxruntime")):
        with pytest.raises(ValueError, match=match):
            make_controller(method, settings=bad, desired_speed=5.0)


def test_the_planners_motion_model_and_arithmetic_are_settings():
    from airl.control.methods import make_controller
    from airl.settings import parse_settings

    plain = make_controller("oracle", desired_speed=5.0, track="A")
    assert plain.mppi.model.kind == "kinematic" and plain.mppi.config.arithmetic == "fast"
    given = parse_settings(["model.name=dynamic", "model.integrator=midpoint", "mppi.arithmetic=exact"])
    c = make_controller("oracle", settings=given, desired_speed=5.0, track="A")
    assert (c.mppi.model.kind, c.mppi.model.integrator, c.mppi.config.arithmetic) == ("dynamic", "midpoint", "exact")
    # The dynamic planner's own default: the midpoint rule (the simulator steps RK4).
    dyn = make_controller("oracle", settings=parse_settings(["model.name=dynamic"]), desired_speed=5.0, track="A")
    assert dyn.mppi.model.integrator == "midpoint"
    # The kinematic model keeps its semi-implicit Euler unless model.integrator is given: then it
    # takes effect there too (the old dynamic_integrator was ignored on the kinematic model).
    assert make_controller("oracle", desired_speed=5.0, track="A").mppi.model.integrator == "semi_implicit_euler"
    kin = make_controller("oracle", settings=parse_settings(["model.integrator=midpoint"]), desired_speed=5.0, track="A")
    assert kin.mppi.model.integrator == "midpoint"
    for bad, match in ((["model.name=dynamic", "model.integrator=rk5"], "model.integrator"), (["mppi.arithmetic=quick"], "arithmetic"),
                       (["model.name=boat"], "model.name")):
        with pytest.raises(ValueError, match=match):
            make_controller("oracle", settings=parse_settings(bad), desired_speed=5.0, track="A")


@pytest.mark.slow
def test_eval_set_records_the_settings_and_refuses_other_ones(tmp_path):
    import json

    base = [sys.executable, "-m", "airl.cli", "eval", "--out", str(tmp_path), "--methods", "oracle", "expert", "--tracks", "B",
            "--directions", "ccw", "--attempts", "1", "--laps", "0.02", "--workers", "1", "--quiet"]
    done = subprocess.run([*base, "--set", "mppi.num_samples=512", "crash.coeff=0.8"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert json.loads((tmp_path / "eval.json").read_text())["planner"] == {"mppi.num_samples": 512, "crash.coeff": 0.8}
    record = json.loads((tmp_path / "settings.json").read_text())["methods"]
    assert record["oracle"]["mppi.num_samples"] == 512 and record["oracle"]["crash.footprint"] is True and record["expert"] == {}
    other = subprocess.run([*base, "--set", "mppi.num_samples=256"], capture_output=True, text=True)
    assert other.returncode == 2 and "other settings" in other.stderr
    unknown = subprocess.run([*base[:5], str(tmp_path / "new"), *base[6:], "--set", "mppi.samples=5"], capture_output=True, text=True)
    assert unknown.returncode == 2 and "mppi.num_samples" in unknown.stderr and not (tmp_path / "new").exists()


def test_the_report_pairs_copies_with_their_originals():
    from airl.evaluation.report import table

    rows = [dict(method=m, track=t, direction="ccw", attempt=0, seed=0, distance=10.0, progress=10.0, laps=0, crashed=0, seconds=2.0,
                 mean_cross_track=0.1, max_cross_track=0.2, latency_p50_ms=1.0, latency_p99_ms=2.0, faults=0, safe_stops=0)
            for t in ("A", "B", "C", "D", "E") for m in ("airl", "expert")]
    text = table(rows)
    order = [line.split("|")[1].strip() for line in text.splitlines()[2:] if line.startswith("| ")]
    assert order == ["A", "A", "E", "E", "B", "B", "D", "D", "C", "C"], order
    assert "D is B's geometry in another look" in text and "E is A's geometry" in text
    assert "population" in text and "max of runs" in text


def test_the_costmap_score_is_one_for_the_truth_and_low_precision_for_all_ones(tmp_path):
    import airl
    from airl.evaluation.costmap_score import expert_frames, near_field, score

    frames = expert_frames("B", 6)
    labels = [f["labels"] for f in frames]
    mask = near_field(airl.Camera())
    from airl.sim.labels import true_costmap

    from airl.evaluation.costmap_score import lane

    ahead = lane(airl.Camera())
    truth = score([true_costmap(lab).astype(np.float32) for lab in labels], labels, mask, lane_mask=ahead)
    assert truth["precision"] == 1.0 and truth["recall"] == 1.0 and truth["iou"] == 1.0 and truth["lane_false_cost"] == 0.0
    ones = score([np.ones_like(lab, np.float32) for lab in labels], labels, mask, lane_mask=ahead)
    assert ones["recall"] == 1.0 and ones["precision"] < 0.5 and ones["cost_share"] == 1.0 and ones["lane_false_cost"] == 1.0
    # Cost on the lane alone: all of its drivable ground, and under half of the near field.
    blocked = score([ahead.astype(np.float32)] * len(labels), labels, mask, lane_mask=ahead)
    assert blocked["lane_false_cost"] == 1.0 and blocked["cost_share"] < 0.5
    assert np.isnan(score([ahead.astype(np.float32)], labels[:1], mask)["lane_false_cost"])


def test_frames_off_the_path_move_the_car_sideways_and_the_truth_with_it():
    import airl
    from airl.evaluation.costmap_score import expert_frames, near_field
    from airl.sim.labels import true_costmap

    on, left, right = (expert_frames("B", 4, offset=o) for o in (0.0, 0.9, -0.9))
    mask = near_field(airl.Camera())
    half = mask.shape[1] // 2
    for a, l, r in zip(on, left, right):
        heading = np.array([-np.sin(a["info"]["state"][2]), np.cos(a["info"]["state"][2])])
        assert np.allclose(l["info"]["state"][:2] - a["info"]["state"][:2], 0.9 * heading)
        assert np.allclose(r["info"]["state"][:2] - a["info"]["state"][:2], -0.9 * heading)
        assert not np.array_equal(l["obs"]["image"], a["obs"]["image"])
        # Nearer the left border, more of the image's left half is cost; nearer the right, the right half.
        cost = lambda f, cols: float((true_costmap(f["labels"]) & mask)[:, cols].sum())  # noqa: E731
        assert cost(l, slice(0, half)) > cost(a, slice(0, half)) and cost(r, slice(half, None)) > cost(a, slice(half, None))
    # Offset 0 is the path itself, bit for bit.
    assert all(np.array_equal(a["obs"]["image"], b["obs"]["image"]) for a, b in zip(on, expert_frames("B", 4)))
    with pytest.raises(ValueError, match="offset"):
        expert_frames("B", 1, offset=2.5)


def test_frames_either_way_round_start_on_the_same_line_and_part():
    from airl.evaluation.costmap_score import expert_frames

    ccw, cw = expert_frames("B", 6), expert_frames("B", 6, direction="cw")
    assert np.allclose(ccw[0]["info"]["state"][:2], cw[0]["info"]["state"][:2])
    # Facing the other way: the headings differ by half a turn, and the car moves off the other way.
    turn = np.angle(np.exp(1j * (ccw[0]["info"]["state"][2] - cw[0]["info"]["state"][2])))
    assert abs(abs(turn) - np.pi) < 0.3
    moved = [f[-1]["info"]["state"][:2] - f[0]["info"]["state"][:2] for f in (ccw, cw)]
    assert np.dot(*moved) < 0
    with pytest.raises(ValueError, match="direction"):
        expert_frames("B", 1, direction="random")


@pytest.mark.slow
def test_costmap_score_cli_writes_its_files_and_refuses_bad_input(tmp_path):
    out = tmp_path / "score"
    done = subprocess.run([sys.executable, "-m", "airl.cli", "costmap-score", "--methods", "airl", "oracle", "--tracks", "B",
                           "--frames", "4", "--shift", "0", "3", "--offset", "0", "-0.5", "--out", str(out), "--quiet"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader(open(out / "costmap_score.csv")))
    assert {(r["method"], r["shift"], r["offset"]) for r in rows} == {(m, k, o) for m in ("airl", "oracle") for k in ("0", "3") for o in ("0.0", "-0.5")}
    rows = [r for r in rows if r["offset"] == "0.0"]
    # The truth does not depend on the look; AIRL's costmap does.
    assert all(float(r["iou"]) == 1.0 for r in rows if r["method"] == "oracle")
    airl = {r["shift"]: r for r in rows if r["method"] == "airl"}
    assert airl["0"]["iou"] != airl["3"]["iou"]
    assert (out / "costmap_score.png").stat().st_size > 1000
    for bad, match in ((["--methods", "nope"], "unknown method"), (["--tracks", "Z"], "unknown track"), (["--frames", "0"], "frames"),
                       (["--methods", "e2e"], "makes no costmap"), (["--shift", "-1"], "shift"), (["--shift", "7"], "shift"),
                       (["--shift", "1.5"], "invalid int"), (["--shift"], "expected at least one"), (["--offset", "2.5"], "offset"),
                       (["--offset", "nan"], "offset"), (["--offset", "x"], "invalid float"),
                       (["--set", "footprint=0"], "only the extractor"), (["--set", "extractor.islands=-1"], "islands")):
        target = tmp_path / f"bad-{bad[0][2:]}"
        r = subprocess.run([sys.executable, "-m", "airl.cli", "costmap-score", "--out", str(target), "--quiet", *bad], capture_output=True, text=True)
        assert r.returncode == 2 and match in r.stderr, (bad, r.stderr)
        assert not target.exists()


@pytest.mark.slow
def test_costmap_score_set_reaches_the_extractor_and_leaves_the_others(tmp_path):
    rows = {}
    for name, extra in (("plain", []), ("islands", ["--set", "extractor.islands=20480"])):
        done = subprocess.run([sys.executable, "-m", "airl.cli", "costmap-score", "--methods", "airl", "oracle", "--tracks", "B",
                               "--frames", "6", "--out", str(tmp_path / name), "--quiet", *extra], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        rows[name] = {r["method"]: r for r in csv.DictReader(open(tmp_path / name / "costmap_score.csv"))}
    # Clearing islands only ever removes cost; the oracle has no extractor and is the same.
    assert float(rows["islands"]["airl"]["cost_share"]) <= float(rows["plain"]["airl"]["cost_share"])
    assert rows["islands"]["oracle"] == rows["plain"]["oracle"]


def test_the_shift_ladder_runs_and_reads_old_csvs(tmp_path):
    specs = plan(["expert", "e2e"], ["B"], ["ccw"], attempts=1, laps=0.03, shifts=[0, 2])
    assert {(s.shift, s.seed) for s in specs} == {(0, 0), (2, 0)}  # the same starts on every rung
    rows = evaluate(specs, tmp_path, workers=1, progress=False)
    by = {(r["method"], r["shift"]): r for r in rows}
    # The expert reads the map, never the image: the same run at every shift.
    assert by[("expert", 0)]["distance"] == by[("expert", 2)]["distance"]
    assert "B (shift 2)" in (tmp_path / "table.md").read_text()
    assert (tmp_path / "generalisation.png").stat().st_size > 5000
    # An evaluation written before the ladder (no shift column) is read as shift 0 and extended.
    old = tmp_path / "old"
    old.mkdir()
    lines = (tmp_path / "runs.csv").read_text().splitlines()
    header = lines[0].split(",")
    i = header.index("shift")
    keep = [",".join(c for j, c in enumerate(line.split(",")) if j != i) for line in lines if line.split(",")[i] in ("shift", "0")]
    (old / "runs.csv").write_text("\n".join(keep) + "\n")
    assert {r["shift"] for r in read_rows(old / "runs.csv")} == {0}
    again = evaluate(specs, old, workers=1, progress=False)
    assert len(again) == 4 and (old / "runs.csv").read_text().splitlines()[0].split(",")[2] == "shift"
    with pytest.raises(ValueError, match="shift"):
        plan(["expert"], ["B"], ["ccw"], attempts=1, laps=0.03, shifts=[9])
    with pytest.raises(TypeError, match="shift"):
        plan(["expert"], ["B"], ["ccw"], attempts=1, laps=0.03, shifts=[1.5])


def test_observers_see_every_step_of_a_run_and_leave_it_as_it_was():
    from airl.evaluation.experiment import run_one

    spec = plan(["airl"], ["B"], ["ccw"], attempts=1, laps=0.05, seed=1)[0]

    class Counter:
        def __init__(self, env):
            self.env, self.steps, self.closed, self.costmaps = env, [], False, 0

        def add(self, step, obs, info, controller, **_):
            self.steps.append(step)
            self.costmaps += getattr(controller, "costmap", None) is not None

        def close(self):
            self.closed = True

    seen = []
    watched = run_one(spec, observers=lambda env: seen.append(Counter(env)) or seen)
    plain = run_one(spec)
    timing = ("latency_p50_ms", "latency_p99_ms")
    assert {k: v for k, v in watched.items() if k not in timing} == {k: v for k, v in plain.items() if k not in timing}
    (c,) = seen
    assert c.closed and c.steps == list(range(len(c.steps))) and c.costmaps == len(c.steps)
    assert len(c.steps) == round(watched["seconds"] / 0.02)


CRASH_FRAMES = str(Path(__file__).resolve().parents[2] / "research" / "crash_frames.py")


@pytest.mark.slow
def test_crash_frames_scores_the_costmaps_the_loop_planned_on(tmp_path):
    out = tmp_path / "runs.csv"
    done = subprocess.run([sys.executable, CRASH_FRAMES, "--methods", "oracle", "airl", "--tracks", "B", "--attempts", "1",
                           "--laps", "0.05", "--workers", "1", "--csv", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    rows = {(r["method"], r["direction"]): r for r in csv.DictReader(open(out))}
    assert set(rows) == {(m, d) for m in ("oracle", "airl") for d in ("ccw", "cw")}
    # The oracle plans on the truth: every true cost pixel marked, none in the free lane.
    assert all(float(rows[("oracle", d)]["recall"]) == 1.0 and float(rows[("oracle", d)]["lane_false_cost"]) == 0.0 for d in ("ccw", "cw"))
    assert all(0.0 <= float(rows[("airl", d)]["recall"]) < 1.0 for d in ("ccw", "cw"))
    # Stopped after one run (its row kept, a torn row after it), it resumes to the same table.
    whole = out.read_text()
    lines = whole.splitlines(keepends=True)
    out.write_text("".join(lines[:2]) + lines[2][:10])
    again = subprocess.run([sys.executable, CRASH_FRAMES, "--methods", "oracle", "airl", "--tracks", "B", "--attempts", "1",
                            "--laps", "0.05", "--workers", "1", "--csv", str(out)], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert out.read_text() == whole and again.stdout == done.stdout
    bad = subprocess.run([sys.executable, CRASH_FRAMES, "--methods", "e2e", "--csv", str(tmp_path / "x.csv")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "makes no costmap" in bad.stderr


@pytest.mark.slow
def test_eval_suite_gives_its_cells_and_scores_them(tmp_path):
    import json

    from airl.evaluation.experiment import plan

    # The shift seed reaches the specs (the env's look), and only there.
    specs = plan(["expert"], ["random:200"], ["ccw"], attempts=1, laps=1, shifts=[2], shift_seed=1)
    assert specs[0].shift_seed == 1 and specs[0].key == ("expert", "random:200", 2, "ccw", 0)
    cmd = [sys.executable, "-m", "airl.cli", "eval", "--suite", "validation", "--out", str(tmp_path), "--methods", "expert",
           "--tracks", "random:200", "--shift", "2", "--directions", "ccw", "--attempts", "1", "--workers", "1", "--quiet"]
    short = subprocess.run([*cmd, "--laps", "0.02"], capture_output=True, text=True)
    assert short.returncode == 0, short.stderr
    config = json.loads((tmp_path / "eval.json").read_text())
    assert (config["suite"], config["shift_seed"], config["seed"], config["shifts"]) == ("validation", 1, 1, [2])
    assert not (tmp_path / "suite_score.json").exists()  # partial laps: no suite score
    assert "--suite" in subprocess.run([sys.executable, "-m", "airl.cli", "eval", "--help"], capture_output=True, text=True).stdout
    bad = subprocess.run([*cmd[:4], "--suite", "train", *cmd[6:]], capture_output=True, text=True)
    assert bad.returncode == 2 and "validation" in bad.stderr


def test_the_pool_runs_attempt_by_attempt_and_the_longest_runs_first_within_one():
    from airl import Track
    from airl.evaluation.experiment import longest_first

    specs = plan(["airl", "acp"], ["B", "A", "random:7"], ["ccw", "cw"], attempts=3, laps=1)
    order = longest_first(specs)
    assert sorted(order, key=lambda s: s.key) == sorted(specs, key=lambda s: s.key)
    assert [s.attempt for s in order] == sorted(s.attempt for s in specs)
    lengths = {n: Track.named(n).length / Track.named(n).desired_speed for n in ("A", "B", "random:7")}
    for a in range(3):
        within = [lengths[s.track] for s in order if s.attempt == a]
        assert within == sorted(within, reverse=True) and within[0] > within[-1]
    # Laps count: two laps of B outlast one of A.
    mixed = plan(["airl"], ["A"], ["ccw"], 1, laps=1) + plan(["airl"], ["B"], ["ccw"], 1, laps=3)
    assert [s.track for s in longest_first(mixed)] == ["B", "A"]


def test_the_sweeps_workers_share_the_cores_among_their_rayon_pools(monkeypatch):
    import os

    from airl.evaluation.experiment import _pool

    monkeypatch.delenv("RAYON_NUM_THREADS", raising=False)
    with _pool(2) as pool:
        seen = pool.map(os.getenv, ["RAYON_NUM_THREADS"] * 2)
    assert seen == [str(max(1, (os.cpu_count() or 1) // 2))] * 2
    # The caller's own setting stands.
    monkeypatch.setenv("RAYON_NUM_THREADS", "3")
    with _pool(2) as pool:
        assert pool.map(os.getenv, ["RAYON_NUM_THREADS"] * 2) == ["3", "3"]


@pytest.mark.parametrize("content", ["[1, 2]", "{\"methods\": 3, \"attempts\": 1}", "{\"attempts\": true}", "{\"tracks\": \"B\"}", "{"])
def test_a_damaged_eval_json_is_a_clear_error(tmp_path, content):
    from airl.evaluation.experiment import write_config

    (tmp_path / "eval.json").write_text(content)
    with pytest.raises(ValueError, match="damaged"):
        write_config(tmp_path, {"methods": ["expert"], "tracks": ["B"], "directions": ["ccw"], "attempts": 1, "laps": 1.0, "seed": 0})

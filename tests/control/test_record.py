"""Rerun recordings: `airl drive --record`, `airl eval --record-failures`, and the sampled
rollouts they draw."""

import subprocess
import sys

import numpy as np
import pytest

from airl.control.record import ENTITIES, IMAGE_SPACE_ENTITIES, entity_paths


def airl_cli(*args):
    return subprocess.run([sys.executable, "-m", "airl.cli", *args], capture_output=True, text=True)


@pytest.mark.slow
def test_a_drive_recording_holds_the_named_entities(tmp_path):
    out = tmp_path / "run.rrd"
    done = airl_cli("drive", "--track", "B", "--method", "airl", "--seconds", "0.4", "--no-video", "--quiet", "--record", str(out))
    assert done.returncode == 0, done.stderr
    assert set(ENTITIES) | set(IMAGE_SPACE_ENTITIES) <= entity_paths(out), sorted(entity_paths(out))
    e2e = tmp_path / "e2e.rrd"
    done = airl_cli("drive", "--track", "B", "--method", "e2e", "--seconds", "0.2", "--no-video", "--quiet", "--record", str(e2e))
    assert done.returncode == 0, done.stderr
    paths = entity_paths(e2e)
    assert set(ENTITIES) <= paths and "camera/costmap" not in paths and "latency/network" in paths


@pytest.mark.slow
def test_a_recording_path_that_cannot_be_written_is_refused_before_the_run(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    for path, match in ((blocker / "sub" / "x.rrd", "cannot write"), (tmp_path / "x.mp4", "expected a .rrd path")):
        done = airl_cli("drive", "--method", "e2e", "--seconds", "0.1", "--no-video", "--quiet", "--record", str(path))
        assert done.returncode == 2 and match in done.stderr, done.stderr


@pytest.mark.slow
def test_eval_records_the_crashed_runs_and_only_those(tmp_path):
    rec = tmp_path / "failures"
    done = airl_cli("eval", "--out", str(tmp_path / "e"), "--methods", "airl", "expert", "--tracks", "C", "--directions", "ccw",
                    "--attempts", "1", "--laps", "1", "--workers", "1", "--quiet", "--record-failures", str(rec),
                    # without the clearance term, and with the noise and arithmetic this start
                    # was found with: with today's defaults AIRL laps C from here
                    "--set", "clearance.weight=0", "mppi.sampler=box_muller", "mppi.arithmetic=exact")
    assert done.returncode == 0, done.stderr
    files = sorted(p.name for p in rec.glob("*.rrd"))
    assert files == ["airl_C_s0_ccw_0.rrd"], files  # AIRL crashes on C; the expert does not
    assert {"world/car", "camera/image/rollouts"} <= entity_paths(rec / files[0])


def test_sampled_rollouts_are_drawn_from_the_last_command():
    import airl

    mppi = airl.Mppi(airl.MppiConfig(num_samples=64, horizon=20), camera=airl.Camera())
    with pytest.raises(ValueError, match="no command yet"):
        mppi.sampled_rollouts([0])
    costmap = np.zeros((airl.Camera().height, airl.Camera().width), np.float32)
    mppi.command(np.array([0, 0, 0, 0, 3.0, 0, 0]), costmap)
    r = mppi.sampled_rollouts([0, 5, 63])
    assert r.shape == (3, 20, 7) and np.isfinite(r).all()
    for bad, error in (([64], ValueError), ([-1], (ValueError, TypeError)), ("ab", TypeError), (3, TypeError), ([1.5], TypeError)):
        with pytest.raises(error):
            mppi.sampled_rollouts(bad)

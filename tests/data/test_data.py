import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from airl.data import DatasetError, DatasetReader, DatasetWriter
from airl.data.collect import collect


def frame(i: int) -> dict:
    rng = np.random.default_rng(i)
    return dict(
        image=rng.integers(0, 255, (128, 160, 3), dtype=np.uint8),
        wheel_speeds=rng.normal(size=4).astype(np.float32),
        state=rng.normal(size=7).astype(np.float32),
        expert=rng.uniform(-1, 1, 2).astype(np.float32),
        applied=rng.uniform(-1, 1, 2).astype(np.float32),
        episode=i // 10,
        step=i % 10,
        track="A",
        seed=7,
    )


def test_round_trip(tmp_path):
    w = DatasetWriter(tmp_path / "d", {"x": 1}, shard_frames=8)
    for i in range(20):
        w.append(**frame(i))
    w.close()
    r = DatasetReader(tmp_path / "d")
    assert len(r) == 20 and r.meta == {"x": 1}
    for i in (0, 7, 8, 19, -1):
        want = frame(i % 20)
        got = r[i]
        for k, v in want.items():
            np.testing.assert_array_equal(got[k], v)
    assert r.field("step").shape == (20,)
    with pytest.raises(IndexError):
        r[20]


def test_resume_after_a_crash_mid_write(tmp_path):
    root = tmp_path / "d"
    w = DatasetWriter(root, {"x": 1}, shard_frames=8)
    for i in range(21):  # two shards on disk, five frames in flight
        w.append(**frame(i))
    # The process dies here: no close(); a shard was half written.
    (root / ".tmp-shard-000002").mkdir()
    (root / ".tmp-shard-000002" / "image.npy").write_bytes(b"\x93NUMPY garbage")
    del w
    w = DatasetWriter(root, {"x": 1}, shard_frames=8)
    assert w.frames == 16  # what was in flight is lost, nothing else
    assert not (root / ".tmp-shard-000002").exists()
    for i in range(16, 30):
        w.append(**frame(i))
    w.close()
    r = DatasetReader(root)
    assert len(r) == 30
    np.testing.assert_array_equal(r[16]["image"], frame(16)["image"])


def test_folders_that_are_not_ours_are_refused(tmp_path):
    other = tmp_path / "photos"
    other.mkdir()
    (other / "cat.jpg").write_bytes(b"meow")
    with pytest.raises(DatasetError, match="other content"):
        DatasetWriter(other, {})
    assert (other / "cat.jpg").read_bytes() == b"meow"  # untouched
    w = DatasetWriter(tmp_path / "d", {"tracks": ["A"]})
    w.append(**frame(0))
    w.close()
    with pytest.raises(DatasetError, match="other settings"):
        DatasetWriter(tmp_path / "d", {"tracks": ["B"]})
    (tmp_path / "notjson").mkdir()
    (tmp_path / "notjson" / "manifest.json").write_text("{")
    with pytest.raises(DatasetError, match="manifest"):
        DatasetReader(tmp_path / "notjson")
    with pytest.raises(DatasetError, match="no airl dataset"):
        DatasetReader(tmp_path / "nothing")


def test_a_truncated_shard_is_a_clear_error(tmp_path):
    w = DatasetWriter(tmp_path / "d", {}, shard_frames=4)
    for i in range(4):
        w.append(**frame(i))
    w.close()
    path = tmp_path / "d" / "shard-000000" / "image.npy"
    path.write_bytes(path.read_bytes()[: 1000])
    with pytest.raises(DatasetError, match="image.npy"):
        DatasetReader(tmp_path / "d")


def test_collect_writes_and_resumes(tmp_path):
    out = tmp_path / "expert"
    kw = dict(tracks=["B", "C"], num_samples=128, episode_seconds=0.6, shard_frames=16, progress=False)
    first = collect(str(out), frames=40, **kw)
    assert first["frames"] == 40 and first["fps"] > 0
    again = collect(str(out), frames=70, **kw)
    assert again["frames"] == 70 and again["new_frames"] == 30
    r = DatasetReader(out)
    assert len(r) == 70
    assert set(r.field("track")) == {"B", "C"}
    labels, applied = r.field("expert"), r.field("applied")
    assert np.all(np.abs(labels) <= 1) and not np.allclose(labels, applied)  # noise injected
    assert json.loads((out / "manifest.json").read_text())["meta"]["tracks"] == ["B", "C"]


@pytest.mark.slow
def test_collect_across_looks_draws_each_episode_from_the_training_split_and_resumes(tmp_path):
    from airl.splits import TrainingLooks, is_training_look

    kw = dict(looks="across", num_samples=64, episode_seconds=0.3, shard_frames=16, progress=False, seed=3)
    whole = collect(str(tmp_path / "whole"), frames=75, **kw)
    collect(str(tmp_path / "cut"), frames=29, **kw)  # stops in the middle of an episode
    collect(str(tmp_path / "cut"), frames=75, **kw)
    a, b = _fields(tmp_path / "whole"), _fields(tmp_path / "cut")
    for k, v in a.items():
        assert np.array_equal(b[k], v), f"{k} differs after resuming"
    looks = [TrainingLooks().draw(3, e) for e in range(whole["episodes"])]
    assert all(is_training_look(lk) for lk in looks)
    # Each frame was driven on its episode's drawn track (the look is recomputed from the seed).
    assert list(a["track"]) == [looks[e].track for e in a["episode"]]
    assert len({lk.track for lk in looks}) > 3
    meta = json.loads((tmp_path / "whole" / "manifest.json").read_text())["meta"]
    assert meta["looks"]["name"] == "across" and meta["tracks"] == []
    with pytest.raises(ValueError, match="tracks"):
        collect(str(tmp_path / "x"), frames=5, looks="across", tracks=["A"], progress=False)
    with pytest.raises(ValueError, match="looks"):
        collect(str(tmp_path / "x"), frames=5, looks="everywhere", progress=False)


def test_dagger_hook_mixes_the_learner_in(tmp_path):
    calls = []

    def learner(obs):
        calls.append(obs["v_x"])
        return np.array([0.2, 0.0])

    collect(str(tmp_path / "dagger"), tracks=["B"], frames=30, num_samples=64, learner=learner, learner_share=0.6, progress=False)
    assert 5 < len(calls) < 30
    with pytest.raises(ValueError, match="learner"):
        collect(str(tmp_path / "x"), frames=5, learner_share=0.5, progress=False)


def test_torch_dataset(tmp_path):
    import torch
    from airl.data.torch_dataset import ExpertDataset

    w = DatasetWriter(tmp_path / "d", {})
    for i in range(5):
        w.append(**frame(i))
    w.close()
    ds = ExpertDataset(str(tmp_path / "d"))
    image, speeds, label = ds[3]
    assert image.shape == (3, 128, 160) and image.dtype == torch.uint8
    assert torch.equal(label, torch.from_numpy(frame(3)["expert"]))
    batch = next(iter(torch.utils.data.DataLoader(ds, batch_size=5)))
    assert batch[0].shape == (5, 3, 128, 160)


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "airl.cli", *args], capture_output=True, text=True)


def test_cli_help_and_errors(tmp_path):
    assert run_cli("--help").returncode == 0
    for cmd in ("collect", "show-track", "expert-lap", "train", "heatmaps", "export"):
        assert run_cli(cmd, "--help").returncode == 0
    assert run_cli().returncode != 0
    bad = run_cli("show-track", "Z")
    assert bad.returncode != 0 and "unknown track" in bad.stderr
    other = tmp_path / "other"
    other.mkdir()
    (other / "x.txt").write_text("x")
    refused = run_cli("collect", "--out", str(other), "--frames", "5", "--quiet")
    assert refused.returncode == 2 and "not an airl dataset" in refused.stderr


def test_show_track_writes_a_figure(tmp_path):
    out = tmp_path / "b.png"
    done = run_cli("show-track", "B", "--out", str(out), "--frames", "2")
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 10_000


def _fields(root):
    r = DatasetReader(root)
    return {k: r.field(k) for k in ("image", "state", "expert", "applied", "episode", "step", "seed", "track")}


def test_collect_resumed_or_repaired_equals_one_uninterrupted_run(tmp_path):
    """Stopped mid-episode and extended, or with a shard truncated or deleted, the dataset
    ends up frame for frame as one run that was never interrupted."""
    kw = dict(tracks=["B"], num_samples=64, episode_seconds=1.0, shard_frames=16, progress=False)
    collect(str(tmp_path / "whole"), frames=90, **kw)
    whole = _fields(tmp_path / "whole")
    collect(str(tmp_path / "cut"), frames=37, **kw)  # stops in the middle of an episode
    collect(str(tmp_path / "cut"), frames=90, **kw)
    for damage in ("truncate", "delete"):
        root = tmp_path / damage
        collect(str(root), frames=90, **kw)
        victim = root / "shard-000002"
        if damage == "truncate":
            (victim / "image.npy").write_bytes((victim / "image.npy").read_bytes()[:999])
        else:
            shutil.rmtree(victim)
        with pytest.raises(DatasetError, match="shard-000002"):
            DatasetReader(root)
        again = collect(str(root), frames=90, **kw)
        assert again["new_frames"] == 90 - 32, again
    for name in ("cut", "truncate", "delete"):
        got = _fields(tmp_path / name)
        for k, v in whole.items():
            assert np.array_equal(got[k], v), f"{name}: {k} differs"


@pytest.mark.parametrize("content", [b"\xff\xfe\x00garbage", b"[1, 2, 3]", b"[" * 200_000, b'{"format": "airl-dataset", "version": 1, "meta": {}, "shards": [{"name": "../other/shard-000000", "frames": 4}]}'])
def test_a_damaged_manifest_is_a_dataset_error_with_its_path(tmp_path, content):
    root = tmp_path / "d"
    root.mkdir()
    (root / "manifest.json").write_bytes(content)
    with pytest.raises(DatasetError, match="manifest.json"):
        DatasetReader(root)
    with pytest.raises(DatasetError, match="manifest.json"):
        DatasetWriter(root, {})

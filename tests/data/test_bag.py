"""`airl import-bag`: ROS 1 and ROS 2 bags written here with rosbags, into the dataset format,
then one training step on them."""

import importlib
import json
import subprocess
import sys

import numpy as np
import pytest

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from airl.data.bag import AUTORALLY_MSGS


def _store(kind):
    store = get_typestore(Stores.ROS1_NOETIC if kind == "ros1" else Stores.LATEST)
    types = {}
    for name, text in AUTORALLY_MSGS.items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


def write_bag(path, kind="ros2", seconds=2.0, gap_at=None, compressed=True, skip=(), encoding="rgb8"):
    """A small AutoRally-like bag: a 30 Hz camera (a gradient that moves), 70 Hz wheel
    speeds in m/s and 50 Hz commands; ``gap_at`` drops 0.5 s of every series there."""
    import cv2

    store = _store(kind)
    T = store.types
    Writer = importlib.import_module("rosbags.rosbag1" if kind == "ros1" else "rosbags.rosbag2").Writer
    writer = Writer(path) if kind == "ros1" else Writer(path, version=9)
    serialize = store.serialize_ros1 if kind == "ros1" else store.serialize_cdr

    def header(t):
        stamp = T["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int((t % 1) * 1e9))
        return T["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id="") if kind == "ros1" else T["std_msgs/msg/Header"](stamp=stamp, frame_id="")

    image_type = "sensor_msgs/msg/CompressedImage" if compressed else "sensor_msgs/msg/Image"
    topics = {"/left_camera/image_color/compressed": image_type, "/wheelSpeeds": "autorally_msgs/msg/wheelSpeeds",
              "/chassisState": "autorally_msgs/msg/chassisState"}
    with writer:
        conns = {t: writer.add_connection(t, m, typestore=store) for t, m in topics.items() if t not in skip}
        events = []
        for rate, topic in ((30, "/left_camera/image_color/compressed"), (70, "/wheelSpeeds"), (50, "/chassisState")):
            events += [(k / rate, topic) for k in range(int(seconds * rate))]
        for t, topic in sorted(events):
            if topic in skip or (gap_at is not None and gap_at <= t < gap_at + 0.5):
                continue
            t0 = 100.0 + t
            if topic == "/wheelSpeeds":
                msg = T[topics[topic]](header=header(t0), lfSpeed=2.0 + t, rfSpeed=2.0 + t, lbSpeed=2.0 + t, rbSpeed=2.0 + t)
            elif topic == "/chassisState":
                msg = T[topics[topic]](header=header(t0), throttleRelayEnabled=True, autonomousEnabled=False, runstopMotionEnabled=True,
                                       steeringCommander="joystick", steering=np.sin(t), throttleCommander="joystick", throttle=0.5,
                                       frontBrakeCommander="joystick", frontBrake=0.0)
            else:
                img = np.zeros((64, 80, 3), np.uint8)
                img[:, :, 0] = (np.arange(80) * 3 + int(t * 100)) % 256
                if compressed:
                    data = np.frombuffer(cv2.imencode(".png", img[:, :, ::-1])[1].tobytes(), np.uint8)
                    msg = T[image_type](header=header(t0), format="png", data=data)
                else:  # rgb8, or an encoding that cannot become RGB (a depth image)
                    data = img.ravel() if encoding == "rgb8" else np.zeros(64 * 80 * 4, np.uint8)
                    step = 80 * 3 if encoding == "rgb8" else 80 * 4
                    msg = T[image_type](header=header(t0), height=64, width=80, encoding=encoding, is_bigendian=0, step=step, data=data)
            writer.write(conns[topic], int(t0 * 1e9), serialize(msg, topics[topic]))
    return path


def airl_cli(*args):
    return subprocess.run([sys.executable, "-m", "airl.cli", *args], capture_output=True, text=True)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["ros1", "ros2"])
def test_a_bag_round_trip_bag_dataset_and_one_training_step(tmp_path, kind):
    from airl import Camera

    bag = write_bag(tmp_path / ("run.bag" if kind == "ros1" else "run"), kind=kind, seconds=3.0, gap_at=1.4)
    out = tmp_path / "data"
    done = airl_cli("import-bag", str(bag), "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert "a gap of 0.5" in done.stderr and "split" in done.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["episodes"] == 2  # the gap splits the bag
    shard = out / manifest["shards"][0]["name"]
    image, wheels, expert = (np.load(shard / f"{k}.npy") for k in ("image", "wheel_speeds", "expert"))
    camera = Camera()
    assert image.shape[1:] == (camera.height, camera.width, 3) and image.dtype == np.uint8
    # Wheel speeds: m/s of the rim -> rad/s; commands held from 50 Hz at the 50 Hz ticks.
    from airl import VehicleParams

    assert np.allclose(wheels[0], (2.0 + 0.0) / VehicleParams().wheel_radius, rtol=1e-3)
    assert np.allclose(expert[:, 0], 0.5) and np.abs(expert[:, 1]).max() <= 1.0
    steps = np.load(shard / "step.npy")
    assert steps[0] == 0 and np.all(np.diff(steps[: 20]) == 1)
    assert not (tmp_path / "data.part").exists()
    # airl train runs on it: one epoch, the last episode held out.
    run = tmp_path / "run-out"
    trained = airl_cli("train", "--data", str(out), "--out", str(run), "--preset", "cpu", "--epochs", "1", "--batch-size", "8", "--quiet")
    assert trained.returncode == 0, trained.stderr
    assert json.loads((run / "train_state.json").read_text())["history"][0]["epoch"] == 1


def test_raw_images_convert_and_bad_bags_are_refused_without_leaving_anything(tmp_path):
    from airl.data.bag import BagTopics, import_bag

    raw = write_bag(tmp_path / "raw", compressed=False)
    r = import_bag([raw], tmp_path / "ok", progress=False)
    assert r["frames"] > 50 and r["episodes"] == 1
    cases = [
        (write_bag(tmp_path / "nowheels", skip=("/wheelSpeeds",)), {}, "no topic /wheelSpeeds"),
        (write_bag(tmp_path / "depth", compressed=False, encoding="32FC1"), {}, "image"),
        (raw, {"topics": BagTopics(throttle_field="gas")}, "gas"),
        (raw, {"wheel_speed_units": "rpm"}, "wheel_speed_units"),
        (raw, {"min_seconds": 100.0}, "nothing to import"),
    ]
    for i, (bag, kwargs, match) in enumerate(cases):
        target = tmp_path / f"bad{i}"
        with pytest.raises(ValueError, match=match):
            import_bag([bag], target, progress=False, **kwargs)
        assert not target.exists() and not target.with_name(target.name + ".part").exists()
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"not a bag")
    done = airl_cli("import-bag", str(junk), "--out", str(tmp_path / "j"))
    assert done.returncode == 2 and "unreadable" in done.stderr and not (tmp_path / "j").exists()
    again = airl_cli("import-bag", str(raw), "--out", str(tmp_path / "ok"))
    assert again.returncode == 2 and "exists" in again.stderr

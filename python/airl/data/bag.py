"""ROS bags in (``airl import-bag``): ROS 1 and ROS 2 bags to the dataset format, so that
``airl train`` runs on logged driving. It uses the ``rosbags`` and ``rosbags-image`` packages
(pure Python, no ROS install; ``pip install 'airl[ros]'``).

Topics and fields are flags, with AutoRally's names as the defaults: the camera
(``sensor_msgs/Image`` or ``CompressedImage``), the wheel speeds (``autorally_msgs/wheelSpeeds``:
lfSpeed, rfSpeed, lbSpeed, rbSpeed, in m/s of the wheel's rim unless told they are rad/s), the
commands (``autorally_msgs/chassisState``: throttle, steering, which label the frames) and,
optionally, the state (``nav_msgs/Odometry``). Every series is resampled to the 50 Hz control
period: the newest camera image and command at or before each tick (what a controller would
have had), the wheel speeds and state interpolated. A gap in any series longer than
``max_gap`` splits the bag into episodes and is logged; a piece shorter than ``min_seconds``
is skipped. Images are resized to the network's input. Without a state topic the state is
NaN (it is used only to re-render labels of this project's tracks). The dataset is written
into a temporary folder and renamed at the end: a refusal or a crash leaves nothing.
"""

from __future__ import annotations

import shutil
import sys
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

#: AutoRally's messages (github.com/AutoRally/autorally, autorally_msgs/msg), for ROS 2 bags
#: that do not carry their definitions; a ROS 1 bag carries its own.
AUTORALLY_MSGS = {
    "autorally_msgs/msg/wheelSpeeds": "std_msgs/Header header\nfloat64 lfSpeed\nfloat64 rfSpeed\nfloat64 lbSpeed\nfloat64 rbSpeed\n",
    "autorally_msgs/msg/chassisState": (
        "std_msgs/Header header\nbool throttleRelayEnabled\nbool autonomousEnabled\nbool runstopMotionEnabled\n"
        "string steeringCommander\nfloat64 steering\nstring throttleCommander\nfloat64 throttle\n"
        "string frontBrakeCommander\nfloat64 frontBrake\n"),
    "autorally_msgs/msg/chassisCommand": "std_msgs/Header header\nstring sender\nfloat64 throttle\nfloat64 steering\nfloat64 frontBrake\n",
}


@dataclass(frozen=True)
class BagTopics:
    """Where the frames come from in a bag: topics and message fields (AutoRally's names)."""

    image: str = "/left_camera/image_color/compressed"
    wheel_speeds: str = "/wheelSpeeds"
    commands: str = "/chassisState"
    state: str | None = None  # nav_msgs/Odometry, e.g. AutoRally's /pose_estimate
    wheel_fields: tuple[str, str, str, str] = ("lfSpeed", "rfSpeed", "lbSpeed", "rbSpeed")  # FL FR RL RR
    throttle_field: str = "throttle"
    steering_field: str = "steering"


def typestore():
    """The ROS 2 message types with AutoRally's registered."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.LATEST)
    types: dict = {}
    for name, text in AUTORALLY_MSGS.items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


def _require_rosbags() -> None:
    try:
        import rosbags.highlevel  # noqa: F401
        import rosbags.image  # noqa: F401
    except ImportError:
        raise ValueError("import-bag needs the rosbags and rosbags-image packages: pip install 'airl[ros]'") from None


def _read(bags: Sequence[Path], topics: BagTopics, wheel_scale: float, log: Callable[[str], None]) -> list[dict]:
    """Per bag: the timestamps (s) and values of each series; images as raw messages, decoded later."""
    from rosbags.highlevel import AnyReader

    store = typestore()
    out = []
    for bag in bags:
        try:
            reader = AnyReader([bag], default_typestore=store)
            reader.open()
        except Exception as e:  # rosbags raises its own errors for every kind of damage
            raise ValueError(f"bag {bag}: unreadable ({type(e).__name__}: {str(e)[:200]})") from None
        try:
            present = {c.topic: c for c in reader.connections}
            wanted = {"image": topics.image, "wheel_speeds": topics.wheel_speeds, "commands": topics.commands}
            if topics.state:
                wanted["state"] = topics.state
            missing = {k: t for k, t in wanted.items() if t not in present}
            if missing:
                raise ValueError(f"bag {bag}: no topic {', '.join(f'{t} ({k})' for k, t in missing.items())}; "
                                 f"it has {', '.join(sorted(present)) or 'none'} (set them with --image-topic, --wheel-topic, "
                                 "--command-topic, --state-topic)")
            series: dict[str, Any] = {k: ([], []) for k in wanted}
            by_connection = {present[t].id: k for k, t in wanted.items()}
            for connection, stamp, raw in reader.messages(connections=[present[t] for t in wanted.values()]):
                kind = by_connection[connection.id]
                msg = reader.deserialize(raw, connection.msgtype)
                value = _value(kind, msg, topics, wheel_scale, connection.msgtype)
                series[kind][0].append(stamp * 1e-9)
                series[kind][1].append(value)
        finally:
            reader.close()
        for kind, (t, _) in series.items():
            if len(t) < 2:
                raise ValueError(f"bag {bag}: topic {wanted[kind]} has {len(t)} message(s); at least 2 are needed")
        out.append({"bag": bag, **{k: (np.asarray(t), v) for k, (t, v) in series.items()}})
        log(f"{bag}: " + ", ".join(f"{len(v[0])} {k}" for k, v in series.items()))
    return out


def _value(kind: str, msg: Any, topics: BagTopics, wheel_scale: float, msgtype: str) -> Any:
    try:
        if kind == "image":
            return msg  # decoded only for the ticks that use it
        if kind == "wheel_speeds":
            return np.array([float(getattr(msg, f)) for f in topics.wheel_fields]) * wheel_scale
        if kind == "commands":
            return np.array([float(getattr(msg, topics.throttle_field)), float(getattr(msg, topics.steering_field))])
        pose, twist = msg.pose.pose, msg.twist.twist  # nav_msgs/Odometry
        q = pose.orientation
        yaw = np.arctan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        return np.array([pose.position.x, pose.position.y, yaw, 0.0, twist.linear.x, twist.linear.y, twist.angular.z])
    except AttributeError as e:
        raise ValueError(f"topic for {kind} ({msgtype}): {e}; set the field names with the import-bag flags") from None


def _pieces(series: dict, dt: float, max_gap: float, min_seconds: float, log: Callable[[str], None]) -> list[np.ndarray]:
    """The 50 Hz ticks of each piece of the bag where no series has a gap longer than ``max_gap``."""
    kinds = [k for k in series if k != "bag"]
    start = max(series[k][0][0] for k in kinds)
    end = min(series[k][0][-1] for k in kinds)
    if end - start < min_seconds:
        log(f"{series['bag']}: the series overlap for {max(0.0, end - start):.2f} s; skipped")
        return []
    ticks = start + dt * np.arange(int(np.floor((end - start) / dt)) + 1)
    bad = np.zeros(len(ticks), bool)
    for k in kinds:
        t = series[k][0]
        gaps = np.nonzero(np.diff(t) > max_gap)[0]
        for g in gaps:
            log(f"{series['bag']}: a gap of {t[g + 1] - t[g]:.2f} s in {k} at {t[g] - start:.2f} s; the bag is split there")
            bad |= (ticks > t[g]) & (ticks < t[g + 1])
    pieces, run = [], []
    for i, b in enumerate(bad):
        if not b:
            run.append(i)
        if (b or i == len(bad) - 1) and run:
            if len(run) * dt >= min_seconds:
                pieces.append(ticks[run])
            else:
                log(f"{series['bag']}: a piece of {len(run) * dt:.2f} s is shorter than {min_seconds} s; skipped")
            run = []
    return pieces


def _held(t: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Index of the newest sample at or before each tick."""
    return np.clip(np.searchsorted(t, at, side="right") - 1, 0, len(t) - 1)


def _interpolated(t: np.ndarray, values: Sequence[np.ndarray], at: np.ndarray) -> np.ndarray:
    v = np.stack(values)
    return np.stack([np.interp(at, t, v[:, j]) for j in range(v.shape[1])], axis=1)


def _image(msg: Any, size: tuple[int, int]) -> np.ndarray:
    import cv2
    from rosbags.image import message_to_cvimage

    try:
        img = message_to_cvimage(msg, "rgb8")
    except Exception as e:  # an unknown encoding, a corrupt JPEG
        raise ValueError(f"image: cannot convert to RGB ({type(e).__name__}: {str(e)[:160]})") from None
    img = np.asarray(img)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"image: expected 3 colour channels after conversion, got shape {img.shape}")
    height, width = size
    if img.shape[:2] != (height, width):
        img = cv2.resize(img, (width, height), interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(img, dtype=np.uint8)


def import_bag(bags: Sequence[str | Path], out: str | Path, topics: BagTopics = BagTopics(), wheel_speed_units: str = "m/s",
               wheel_radius: float | None = None, image_size: tuple[int, int] | None = None, max_gap: float = 0.25,
               min_seconds: float = 1.0, progress: bool = True) -> dict:
    """Imports ROS bags into a new dataset at ``out``; returns frames, episodes and what was
    skipped. ``image_size`` is (height, width), by default the camera's (``airl.Camera()``)."""
    import airl
    from airl import _check
    from airl.data.format import DatasetWriter

    _require_rosbags()
    bags = [Path(b) for b in bags]
    if not bags:
        raise ValueError("bags: expected at least one bag")
    for b in bags:
        if not b.exists():
            raise ValueError(f"bag {b}: no such file or folder")
    out = Path(out)
    if out.exists():
        raise ValueError(f"out {out}: exists; import-bag writes a new dataset")
    if wheel_speed_units not in ("m/s", "rad/s"):
        raise ValueError(f"wheel_speed_units: expected 'm/s' or 'rad/s', got {wheel_speed_units!r}")
    radius = _check.real(wheel_radius if wheel_radius is not None else airl.VehicleParams().wheel_radius, "wheel_radius", 0.0, 10.0,
                         lo_open=True)
    max_gap = _check.real(max_gap, "max_gap", 0.0, 3600.0, lo_open=True)
    min_seconds = _check.real(min_seconds, "min_seconds", 0.0, 1e6)
    camera = airl.Camera()
    size = image_size or (camera.height, camera.width)
    size = (_check.integer(size[0], "image height", 1, 16384), _check.integer(size[1], "image width", 1, 16384))
    notes: list[str] = []

    def log(line: str) -> None:
        notes.append(line)
        if progress:
            print(line, file=sys.stderr, flush=True)

    series = _read(bags, topics, 1.0 / radius if wheel_speed_units == "m/s" else 1.0, log)
    tmp = out.with_name(out.name + ".part")
    shutil.rmtree(tmp, ignore_errors=True)
    meta = {"source": "ros bags", "bags": [b.name for b in bags], "topics": asdict(topics), "wheel_speed_units": wheel_speed_units,
            "wheel_radius": radius, "image_size": list(size), "dt": airl.DT, "max_gap": max_gap}
    frames = 0
    try:
        writer = DatasetWriter(tmp, meta)
        for s in series:
            for ticks in _pieces(s, airl.DT, max_gap, min_seconds, log):
                episode = writer.new_episode()
                t_img, images = s["image"]
                chosen = _held(t_img, ticks)
                cmd = np.stack(s["commands"][1])[_held(s["commands"][0], ticks)]
                wheels = _interpolated(*s["wheel_speeds"], ticks)
                state = _interpolated(*s["state"], ticks) if "state" in s else np.full((len(ticks), 7), np.nan)
                decoded: dict[int, np.ndarray] = {}
                for step in range(len(ticks)):
                    k = int(chosen[step])
                    if k not in decoded:
                        decoded = {k: _image(images[k], size)}  # ticks move forward: keep the last one
                    writer.append(image=decoded[k], wheel_speeds=wheels[step], state=state[step], expert=cmd[step],
                                  applied=cmd[step], episode=episode, step=step, track=f"bag:{s['bag'].stem}"[:16], seed=0)
                frames += len(ticks)
        if frames == 0:
            raise ValueError(f"bags: no piece of {min_seconds} s or longer without a gap over {max_gap} s; nothing to import")
        writer.close()
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {"out": str(out), "frames": frames, "episodes": writer.episodes, "notes": notes}

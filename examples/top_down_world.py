"""Bring your own world: the whole AIRL pipeline (expert data, imitation training, the forward
heatmap as costmap, image-space MPPI) on a small top-down world of its own, through the public
API alone.

    python examples/top_down_world.py [--out DIR] [--episodes 24] [--epochs 8] [--seconds 30]

It writes ``DIR/report.json`` and ``DIR/costmaps.png`` (camera, AIRL's costmap, the truth on
the unseen ribbon), committed as ``docs/results/top_down_world.json`` and
``docs/results/figures/top_down_world.png`` (``airl reproduce top-down-world``), in about 2
minutes on 2 cores.

The world: a ribbon road drawn with OpenCV on a textured field, seen by a top-down camera
that moves with the car (96 x 96 pixels, forward up, 6 px/m, the car drawn on the image). The
car is ``airl.BicycleModel("kinematic")`` stepped from Python. Its speed input is one number,
the mean wheel speed in rad/s, not AutoRally's four, so the network's ``speed_inputs`` is 1.

1. **Collect.** The world's own expert (pure pursuit on the centre line; it may see the
   pose) drives from random starts with noise injected into the applied steering; the labels
   are its clean commands. ``airl.data.dataset_from_arrays`` writes the dataset.
2. **Train.** ``airl.learning.train`` takes the image size and the speed input's width from
   the data.
3. **Extract.** ``CostmapExtractor`` on the trained network gives 96 x 96 costmaps (the
   network's own size).
4. **Drive.** ``make_controller("airl", network=..., camera=Camera.top_down(...), costs=...)``
   plans on them, with ``ImageCrashCost(ego_mask=...)`` so the car's own pixels are not
   cost; E2E IL (the network's output) and the oracle (the true labels through a ``labels=``
   callable) drive beside it.

Everything is seeded: the same arguments give the same numbers. The frozen AIRL settings are
used as they are (chosen on this project's Track A, never on this world).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np

import airl
from airl.control import make_controller
from airl.costs import ImageCrashCost, SpeedCost

SIZE = 96  # the camera image, square
PX_PER_M = 6.0  # the camera's scale
ORIGIN = (48.0, 70.0)  # the car's CG in the image (col, row): 11.7 m ahead, 8 m to each side
MAP_PX_PER_M = 6.0  # the world drawing's scale
ROAD_WIDTH = 3.5  # m
CAR = (0.9, 0.5)  # the drawn body, length x width in m
SPEED = 3.0  # m/s, the expert's and the planners' desired speed


class RibbonWorld:
    """A closed ribbon road r(t) = R (1 + a sin(3t + p) + b cos(2t + q)), its shape and
    texture drawn from ``seed``, on a textured field; a crash is the CG leaving the road."""

    def __init__(self, seed: int = 0, radius: float = 18.0):
        rng = np.random.default_rng(seed)
        t = np.linspace(0, 2 * np.pi, 720, endpoint=False)
        a, b, phase = rng.uniform(0.08, 0.16), rng.uniform(0.05, 0.12), rng.uniform(0, 2 * np.pi, 2)
        r = radius * (1 + a * np.sin(3 * t + phase[0]) + b * np.cos(2 * t + phase[1]))
        self.centre = np.stack([r * np.cos(t), r * np.sin(t)], axis=1)
        d = np.diff(self.centre, axis=0, append=self.centre[:1])
        self.heading = np.arctan2(d[:, 1], d[:, 0])  # counter-clockwise round the ribbon
        self.extent = float(np.abs(self.centre).max() + 12.0)  # the drawing covers +-extent m
        n = int(2 * self.extent * MAP_PX_PER_M)
        field = rng.normal(0.0, 1.0, (n // 4, n // 4, 3)).astype(np.float32)
        field = cv2.resize(cv2.GaussianBlur(field, (0, 0), 1.5), (n, n), interpolation=cv2.INTER_CUBIC)
        self.image = np.clip(np.array([60, 130, 50], np.float32) + 25.0 * field, 0, 255).astype(np.uint8)
        pts = self.to_map(self.centre).astype(np.int32)[:, None]
        road = np.zeros((n, n), np.uint8)
        cv2.polylines(road, [pts], True, 1, thickness=int(ROAD_WIDTH * MAP_PX_PER_M), lineType=cv2.LINE_8)
        grain = rng.normal(0.0, 6.0, (n, n, 1)).astype(np.float32)
        tarmac = np.clip(np.array([105, 100, 95], np.float32) + grain, 0, 255).astype(np.uint8)
        self.image = np.where(road[..., None] == 1, tarmac, self.image)
        self.labels = np.where(road == 1, 0, 1).astype(np.uint8)  # 0 road, 1 off the road

    def to_map(self, xy: np.ndarray) -> np.ndarray:
        """World metres (x east, y north) -> drawing pixels (col, row)."""
        xy = np.asarray(xy, np.float64)
        return np.stack([(xy[..., 0] + self.extent) * MAP_PX_PER_M, (self.extent - xy[..., 1]) * MAP_PX_PER_M], axis=-1)

    def _warp(self, img: np.ndarray, pose: tuple[float, float, float], nearest: bool) -> np.ndarray:
        """The camera's view: camera pixel (c, r) sees body point (forward, left) =
        ((ORIGIN_row - r) / PX_PER_M, (ORIGIN_col - c) / PX_PER_M), pixel centres at +0.5."""
        x, y, yaw = pose
        cy, sy = np.cos(yaw), np.sin(yaw)
        k = MAP_PX_PER_M / PX_PER_M
        # The drawing's (col, row) is affine in (c, r): the rotation by yaw, scaled by k, about
        # the car's pixel. OpenCV puts pixel centres at integers, hence the -0.5 on both sides.
        a = np.array([[sy * k, -cy * k], [cy * k, sy * k]])
        offset = self.to_map(np.array([x, y])) - a @ (np.array(ORIGIN) - 0.5) - 0.5
        m = np.hstack([a, offset[:, None]])
        flags = (cv2.INTER_NEAREST if nearest else cv2.INTER_LINEAR) | cv2.WARP_INVERSE_MAP
        return cv2.warpAffine(img, m, (SIZE, SIZE), flags=flags, borderMode=cv2.BORDER_REFLECT)

    def camera_image(self, pose: tuple[float, float, float]) -> np.ndarray:
        view = self._warp(self.image, pose, nearest=False)
        h, w = CAR[0] * PX_PER_M, CAR[1] * PX_PER_M
        c, r = ORIGIN
        cv2.rectangle(view, (int(c - w / 2), int(r - h / 2)), (int(c + w / 2), int(r + h / 2)), (200, 30, 30), -1)
        return view

    def view_labels(self, pose: tuple[float, float, float]) -> np.ndarray:
        """The truth in the camera's view (0 road, 1 off the road), for the oracle."""
        return self._warp(self.labels, pose, nearest=True)

    def nearest(self, x: float, y: float) -> int:
        return int(np.argmin(np.hypot(*(self.centre - [x, y]).T)))

    def off_road(self, x: float, y: float) -> bool:
        return float(np.min(np.hypot(*(self.centre - [x, y]).T))) > 0.5 * ROAD_WIDTH


def ego_mask() -> np.ndarray:
    """The car's own pixels (with a pixel of margin): the crash term does not care there."""
    mask = np.zeros((SIZE, SIZE), bool)
    h, w = CAR[0] * PX_PER_M / 2 + 1, CAR[1] * PX_PER_M / 2 + 1
    c, r = ORIGIN
    mask[int(r - h) : int(np.ceil(r + h)), int(c - w) : int(np.ceil(c + w))] = True
    return mask


def camera() -> airl.Camera:
    return airl.Camera.top_down((PX_PER_M, PX_PER_M), ORIGIN, (SIZE, SIZE))


def sensors(state: np.ndarray) -> dict:
    """The car's own sensors; one speed input (the mean wheel speed, rad/s)."""
    radius = airl.VehicleParams().wheel_radius
    return {"wheel_speeds": np.array([state[4] / radius], np.float32), "v_x": np.float32(state[4]),
            "v_y": np.float32(state[5]), "yaw_rate": np.float32(state[6]), "roll": np.float32(state[3])}


def expert(world: RibbonWorld, state: np.ndarray, lookahead: float = 3.0) -> np.ndarray:
    """Pure pursuit on the centre line (privileged: it reads the pose) and a speed P-law."""
    p = airl.VehicleParams()
    x, y, yaw, v = state[0], state[1], state[2], state[4]
    i = world.nearest(x, y)
    step = float(np.mean(np.hypot(*np.diff(world.centre[:2], axis=0).T)))
    gx, gy = world.centre[(i + int(lookahead / step)) % len(world.centre)]
    alpha = np.arctan2(gy - y, gx - x) - yaw
    steer = np.arctan2(2 * p.wheelbase * np.sin(alpha), lookahead) / p.max_steer
    throttle = 0.6 * (SPEED - v) + 0.15
    return np.clip([throttle, steer], -1.0, 1.0).astype(np.float32)


def collect(world: RibbonWorld, episodes: int, steps: int, seed: int) -> dict:
    """Noisy expert episodes from random starts: applied = clean + OU noise on steering."""
    rng = np.random.default_rng(seed)
    car = airl.BicycleModel("kinematic")
    out: dict[str, list] = {"images": [], "wheel_speeds": [], "commands": [], "episodes": []}
    for e in range(episodes):
        i = int(rng.integers(len(world.centre)))
        (x, y), yaw = world.centre[i], world.heading[i]
        side = rng.uniform(-0.6, 0.6)
        state = np.array([x - side * np.sin(yaw), y + side * np.cos(yaw), yaw + rng.uniform(-0.25, 0.25), 0.0,
                          rng.uniform(0.0, SPEED), 0.0, 0.0])
        noise = 0.0
        for _ in range(steps):
            label = expert(world, state)
            out["images"].append(world.camera_image(tuple(state[:3])))
            out["wheel_speeds"].append(sensors(state)["wheel_speeds"])
            out["commands"].append(label)
            out["episodes"].append(e)
            noise = 0.9 * noise + 0.12 * rng.normal()
            applied = np.clip(label + [0.0, noise], -1.0, 1.0)
            state = np.asarray(car.step(state, applied, airl.DT))
            if world.off_road(state[0], state[1]):
                break
    return {k: np.stack(v) if k != "episodes" else np.array(v) for k, v in out.items()}


def drive(world: RibbonWorld, controller, seconds: float, start: int = 0) -> dict:
    """One closed-loop run from centre-line point ``start``; a vision controller sees only the
    camera image and the car's sensors."""
    car = airl.BicycleModel("kinematic")
    (x, y), yaw = world.centre[start], world.heading[start]
    state = np.array([x, y, yaw, 0.0, 0.0, 0.0, 0.0])
    if hasattr(controller, "reset"):
        controller.reset()
    distance, crashed, steps = 0.0, False, int(seconds / airl.DT)
    for step in range(steps):
        obs = {"image": world.camera_image(tuple(state[:3])), **sensors(state)}
        info = {"pose": tuple(state[:3])}
        control = controller(obs, info) if getattr(controller, "privileged", False) else controller(obs)
        before = state[:2].copy()
        state = np.asarray(car.step(state, control, airl.DT))
        distance += float(np.hypot(*(state[:2] - before)))
        if world.off_road(state[0], state[1]):
            crashed = True
            break
    return {"distance": round(distance, 2), "seconds": round((step + 1) * airl.DT, 2), "crashed": crashed}


def costmap_agreement(world: RibbonWorld, extractor, poses: list) -> float:
    """The share of pixels where the costmap (cost >= 0.5) and the true off-road label agree."""
    hits = [np.mean((extractor(world.camera_image(p)) >= 0.5) == (world.view_labels(p) == 1)) for p in poses]
    return float(np.mean(hits))


def ahead_mask() -> np.ndarray:
    """The car's next metre and a half, straight ahead: free in every expert frame."""
    mask = np.zeros((SIZE, SIZE), bool)
    c, r = ORIGIN
    nose = r - CAR[0] * PX_PER_M / 2 - 1
    mask[int(nose - 1.5 * PX_PER_M) : int(nose), int(c - 2) : int(c + 2)] = True
    return mask


#: The closed-loop choice of AIRL's layer and rule (as the project's own ablation does).
CANDIDATES = tuple((layer, rule) for layer in ("conv4", "conv6", "pool3") for rule in ("positive", "otsu"))


def run(out: str | Path, episodes: int = 24, steps: int = 250, epochs: int = 8, seconds: float = 30.0, seed: int = 0,
        tune_seconds: float = 10.0, candidates: tuple = CANDIDATES, progress: bool = True) -> dict:
    from airl.data import dataset_from_arrays
    from airl.learning.calibrate import cost_sign
    from airl.learning.train import TrainConfig, train

    out = Path(out)
    world, unseen = RibbonWorld(seed), RibbonWorld(seed + 1)  # train and tune on one, evaluate on the other
    data = out / "data"
    if not data.exists():  # collect once; a rerun trains on (or resumes from) the same data
        frames = collect(world, episodes, steps, seed)
        dataset_from_arrays(data, frames["images"], frames["wheel_speeds"], frames["commands"], frames["episodes"],
                            meta={"world": "ribbon", "seed": seed})
    result = train(TrainConfig(data=[str(data)], epochs=epochs, seed=seed), out / "run", progress=progress)
    network = result["best"]

    # The costmap's sign for each layer and rule (each reads its own), from the demonstrations
    # alone (no costmap labels): the car's next metre is free in the expert's frames.
    from airl.data import DatasetReader

    images = DatasetReader(data).field("image")[::20]
    signs = {f"{layer}:{rule}": cost_sign(airl.CostmapExtractor(network, layer=layer, binarize=rule), images, ahead_mask())
             for layer, rule in candidates}
    costs = [SpeedCost(desired_speed=SPEED), ImageCrashCost(outside_cost=1.0, ego_mask=ego_mask())]

    def airl_controller(layer: str, rule: str, inverted: bool):
        return make_controller(f"airl:{layer}:{rule}", seed=seed, network=network, invert=inverted,
                               camera=camera(), costs=costs)

    # The layer and rule, on tuning starts of the training world (never on the unseen one).
    starts = [len(world.centre) * k // 4 for k in range(1, 4)]
    tuning = {}
    for layer, rule in candidates:
        runs = [drive(world, airl_controller(layer, rule, signs[f"{layer}:{rule}"]), tune_seconds, start) for start in starts]
        tuning[f"{layer}:{rule}"] = round(sum(r["distance"] for r in runs), 2)
    layer, rule = max(candidates, key=lambda c: tuning[f"{c[0]}:{c[1]}"])  # the first of equals: the candidates' order
    invert = signs[f"{layer}:{rule}"]

    extractor = airl.CostmapExtractor(network, layer=layer, binarize=rule, invert=invert)
    poses = [tuple(np.r_[unseen.centre[i], unseen.heading[i]]) for i in range(0, len(unseen.centre), 60)]
    report = {"val_l1": result["history"][-1]["val_loss"], "invert": invert, "signs": signs, "tuning": tuning, "chosen": f"{layer}:{rule}",
              "costmap_shape": list(extractor(unseen.camera_image(poses[0])).shape),
              "costmap_agreement": round(costmap_agreement(unseen, extractor, poses), 4), "runs": {}}
    controllers = {
        "airl": airl_controller(layer, rule, invert),
        "airl (frozen settings)": make_controller("airl", seed=seed, network=network, camera=camera(), costs=costs),
        "e2e": make_controller("e2e", network=network),
        "oracle": make_controller("oracle", seed=seed, labels=lambda info: unseen.view_labels(info["pose"]),
                                  camera=camera(), costs=costs),
    }
    for name, controller in controllers.items():
        report["runs"][name] = drive(unseen, controller, seconds)
    (out / "report.json").write_text(json.dumps(report, indent=1))
    # What AIRL plans on: the camera, the costmap and the truth on the unseen ribbon.
    rows = [np.hstack([unseen.camera_image(p), *(np.repeat(m[..., None] * 255, 3, axis=2).astype(np.uint8)
                                                for m in (extractor(unseen.camera_image(p)), unseen.view_labels(p)))])
            for p in poses[1:4]]
    cv2.imwrite(str(out / "costmaps.png"), cv2.resize(np.vstack(rows), None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST)[..., ::-1])
    return report


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="top_down_world", help="the folder of the data, the training run and report.json")
    ap.add_argument("--episodes", type=int, default=24, help="expert episodes to collect (default 24)")
    ap.add_argument("--steps", type=int, default=250, help="steps per episode at 50 Hz (default 250)")
    ap.add_argument("--epochs", type=int, default=8, help="training epochs (default 8)")
    ap.add_argument("--seconds", type=float, default=30.0, help="each closed-loop run's length (default 30)")
    ap.add_argument("--tune-seconds", type=float, default=10.0, help="each tuning run's length (default 10)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quiet", action="store_true", help="no training progress")
    args = ap.parse_args()
    r = run(args.out, args.episodes, args.steps, args.epochs, args.seconds, args.seed, args.tune_seconds, progress=not args.quiet)
    print(f"validation L1 {r['val_l1']:.3f}; the costmap is {'inverted' if r['invert'] else 'as it is'} (from the demonstrations); "
          f"layer and rule {r['chosen']} (tuning distances {r['tuning']})")
    print(f"on the unseen ribbon the costmap {r['costmap_shape']} agrees with the true labels on {100 * r['costmap_agreement']:.0f} % of pixels")
    for method, run_ in r["runs"].items():
        print(f"{method:>22}: {run_['distance']:6.1f} m in {run_['seconds']:.1f} s, {'crashed' if run_['crashed'] else 'no crash'}")


if __name__ == "__main__":
    main()

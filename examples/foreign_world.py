"""AIRL in a simulator of your own: an outside loop with its own car model, its own road and
a renderer stand-in, driving ``make_controller("airl")`` through the public API alone.

    python examples/foreign_world.py [--method airl|oracle] [--seconds 20]

What a foreign simulator must hand the controller, every 20 ms (``airl.DT``):
- ``image``: uint8 RGB (128, 160, 3) from a camera like ``airl.Camera()`` (AutoRally's,
  scaled), the network's input;
- ``wheel_speeds``: 4 angular speeds in rad/s, front-left, front-right, rear-left, rear-right;
- ``v_x``, ``v_y`` (m/s, body frame, forward and left), ``yaw_rate`` (rad/s, counter-clockwise
  positive), ``roll`` (rad, right side down positive).
It gets ``[throttle, steering]`` in [-1, 1] back. Here the car is a kinematic bicycle written
out in numpy, its speed law matched to the controller's model with
``VehicleParams().longitudinal_force``; the road is an ellipse of its own; the camera image
comes from ``airl.Renderer`` on that road (a stand-in for the foreign renderer). The oracle
gets the truth through a ``labels=`` callable of the loop's own ``info``, with no project
track in the controller.
"""

from __future__ import annotations

import argparse

import numpy as np

import airl
from airl.control import make_controller


class ForeignCar:
    """The outside simulator's car: a kinematic bicycle at the CG, Euler in 4 substeps."""

    def __init__(self, params: airl.VehicleParams):
        self.p = params
        self.x = self.y = self.yaw = self.v = self.yaw_rate = 0.0

    def step(self, throttle: float, steering: float, dt: float, substeps: int = 4) -> None:
        p, h = self.p, dt / substeps
        delta = float(np.clip(steering, -1, 1)) * p.max_steer
        for _ in range(substeps):
            self.v = max(0.0, self.v + p.longitudinal_force(float(np.clip(throttle, -1, 1)), self.v) / p.mass * h)
            beta = np.arctan(p.lr / p.wheelbase * np.tan(delta))  # the CG's slip angle
            self.yaw_rate = self.v * np.cos(beta) * np.tan(delta) / p.wheelbase
            self.x += self.v * np.cos(self.yaw + beta) * h
            self.y += self.v * np.sin(self.yaw + beta) * h
            self.yaw += self.yaw_rate * h

    def sensors(self) -> dict:
        p = self.p
        v_x = self.v  # the CG's speed, nearly all forward at these slip angles
        half = 0.5 * p.track_width
        left, right = v_x - self.yaw_rate * half, v_x + self.yaw_rate * half
        wheels = np.array([left, right, left, right], np.float32) / p.wheel_radius  # FL FR RL RR
        return {"wheel_speeds": wheels, "v_x": np.float32(v_x), "v_y": np.float32(0.0),
                "yaw_rate": np.float32(self.yaw_rate), "roll": np.float32(0.0)}


class ForeignWorld:
    """An elliptic road, 3 m wide; a crash is the CG leaving it."""

    def __init__(self, a: float = 14.0, b: float = 9.0, width: float = 3.0):
        t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
        self.centre = np.stack([a * np.cos(t), b * np.sin(t)], axis=1)
        self.half_width = 0.5 * width
        # The renderer stand-in: this project's renderer on the same road.
        self.renderer = airl.Renderer(airl.Track(self.centre, closed=True, width=width, name="foreign"))

    def start(self, car: ForeignCar) -> None:
        car.x, car.y, car.yaw = float(self.centre[0, 0]), float(self.centre[0, 1]), np.pi / 2

    def off_road(self, car: ForeignCar) -> bool:
        return float(np.min(np.hypot(*(self.centre - [car.x, car.y]).T))) > self.half_width

    def camera_image(self, car: ForeignCar, frame: int) -> np.ndarray:
        return self.renderer.render((car.x, car.y, car.yaw), roll=0.0, frame=frame)[0]

    def labels(self, info: dict) -> np.ndarray:
        """The truth for the oracle: the renderer's label codes at the car's pose."""
        return self.renderer.render(info["pose"], roll=0.0)[1]


def run(method: str = "airl", seconds: float = 20.0, speed: float = 4.0, seed: int = 0) -> dict:
    world, car = ForeignWorld(), ForeignCar(airl.VehicleParams())
    world.start(car)
    extra = {"labels": world.labels} if method == "oracle" else {}
    controller = make_controller(method, desired_speed=speed, seed=seed, **extra)
    distance, crashed = 0.0, False
    for step in range(int(seconds / airl.DT)):
        obs = {"image": world.camera_image(car, step), **car.sensors()}
        info = {"pose": (car.x, car.y, car.yaw)}
        throttle, steering = controller(obs, info) if controller.privileged else controller(obs)
        before = (car.x, car.y)
        car.step(throttle, steering, airl.DT)
        distance += float(np.hypot(car.x - before[0], car.y - before[1]))
        if world.off_road(car):
            crashed = True
            break
    return {"method": method, "distance": distance, "seconds": (step + 1) * airl.DT, "crashed": crashed}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--method", default="airl", choices=["airl", "oracle"])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--speed", type=float, default=4.0, help="desired speed, m/s (default 4)")
    args = ap.parse_args()
    r = run(args.method, args.seconds, args.speed)
    print(f"{r['method']} in the foreign world: {r['distance']:.1f} m in {r['seconds']:.1f} s, {'crashed' if r['crashed'] else 'no crash'}")


if __name__ == "__main__":
    main()

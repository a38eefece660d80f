"""``TrackEnv``: a 1/5-scale car on a track at 50 Hz, seen through its camera.

The true vehicle is the dynamic bicycle (Pacejka tyres), with process noise on the body
velocities and an actuation delay. The observation is what the car's own sensors give: the
camera image, four wheel speeds, v_x, v_y, yaw rate and roll. ``info`` carries what a vision
controller must never see: the pose, progress along the centre line, distance, laps, the
cross-track error and the crash flag.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from airl import DT, Appearance, BicycleModel, Camera, Renderer, Track, VehicleParams, _check

#: Body footprint (m): AutoRally's 1.0 x 0.6 m, centred between the axles.
BODY_LENGTH, BODY_WIDTH = 1.0, 0.6
_CORNERS = np.array([[sx * BODY_LENGTH / 2, sy * BODY_WIDTH / 2] for sx in (-1, 1) for sy in (-1, 1)])


def body_footprint(params: VehicleParams | None = None) -> dict:
    """The simulator's body as a cost term's footprint: ``ImageCrashCost(**body_footprint())``.
    Its centre lies (lf - lr) / 2 ahead of the CG, the state's reference point."""
    p = params or VehicleParams()
    return {"footprint": (BODY_LENGTH, BODY_WIDTH), "footprint_offset": 0.5 * (p.lf - p.lr)}


#: The observation's physical limits, far beyond what the car reaches (top speed 27 m/s):
#: wheel speeds in rad/s (FL, FR, RL, RR), v_x and v_y in m/s, the yaw rate in rad/s and the
#: roll in rad. The observation space and the vision controllers' check both use them.
OBSERVATION_LIMITS = {"wheel_speeds": 1000.0, "v_x": 60.0, "v_y": 60.0, "yaw_rate": 50.0, "roll": np.pi / 2}


def _scalar_box(limit: float) -> spaces.Box:
    return spaces.Box(-limit, limit, shape=(), dtype=np.float32)


class TrackEnv(gym.Env):
    """Drive a track from the camera. Actions are ``[throttle, steering]`` in [-1, 1].

    Args:
        track: a track name (a preset "A"-"E" or "random:SEED") or a :class:`airl.Track`.
        appearance: how it looks; by default the track's own (``Track.appearance``: the
            preset's record, or for ``Track.random(seed)`` the random look of the same seed).
        direction: "ccw" (the track's own direction), "cw", or "random" (drawn per episode).
        start: arc length (m) of the start point, or "random" (drawn per episode).
        start_speed: initial forward speed (m/s).
        process_noise: standard deviations added to v_x, v_y (m/s) and yaw rate (rad/s) per step.
        actuation_delay: seconds between a command and its effect (whole steps of ``airl.DT``).
        params: vehicle parameters of the true car.
        camera: the car's camera (AutoRally's at ``airl.IMAGE_WIDTH`` x ``IMAGE_HEIGHT`` by default).
        render_mode: "rgb_array" renders the camera image.
        shift: moves the look away from its own by this many steps (0-6, 4 is strong):
            ``Appearance.shifted``, for the generalisation ladder (``airl eval --shift``).
        shift_seed: the directions of the shift.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(
        self,
        track: str | Track = "A",
        appearance: Appearance | None = None,
        direction: str = "random",
        start: float | str = "random",
        start_speed: float = 0.0,
        process_noise: tuple[float, float, float] = (0.02, 0.02, 0.02),
        actuation_delay: float = DT,
        params: VehicleParams | None = None,
        camera: Camera | None = None,
        render_mode: str | None = None,
        shift: int = 0,
        shift_seed: int = 0,
    ):
        if isinstance(track, str):
            track = Track.named(track)
        elif not isinstance(track, Track):
            raise TypeError(f"track: expected a preset name or an airl.Track, got {type(track).__name__}")
        if direction not in ("ccw", "cw", "random"):
            raise ValueError(f"direction: expected 'ccw', 'cw' or 'random', got {direction!r}")
        if not (start == "random" or isinstance(start, (int, float))):
            raise ValueError(f"start: expected an arc length in metres or 'random', got {start!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        noise = np.asarray(process_noise, dtype=np.float64)
        if noise.shape != (3,) or not np.all(np.isfinite(noise)) or np.any(noise < 0):
            raise ValueError(f"process_noise: expected three finite values >= 0, got {process_noise!r}")
        if not (np.isfinite(actuation_delay) and 0 <= actuation_delay <= 1.0):
            raise ValueError(f"actuation_delay: expected seconds in [0, 1], got {actuation_delay!r}")
        self.track = track
        self.camera = camera or Camera()
        # A shifted look: the track's own (or the given one) moved `shift` steps away along
        # named axes (Appearance.shifted); 0 is the look itself.
        self.shift = _check.integer(shift, "shift", 0, Appearance.MAX_SHIFT)
        if self.shift:
            appearance = (appearance or track.appearance).shifted(self.shift, _check.integer(shift_seed, "shift_seed", 0, 2**64 - 1))
        self.renderer = Renderer(track, appearance, self.camera)
        self.model = BicycleModel("dynamic", params)
        self.params = self.model.params
        self.direction, self.start, self.start_speed = direction, start, float(start_speed)
        self.process_noise = noise
        self.delay_steps = int(round(actuation_delay / DT))
        self.render_mode = render_mode
        h, w = self.camera.height, self.camera.width
        self.observation_space = spaces.Dict(
            {
                "image": spaces.Box(0, 255, shape=(h, w, 3), dtype=np.uint8),
                "wheel_speeds": spaces.Box(-OBSERVATION_LIMITS["wheel_speeds"], OBSERVATION_LIMITS["wheel_speeds"], shape=(4,), dtype=np.float32),
                **{k: _scalar_box(OBSERVATION_LIMITS[k]) for k in ("v_x", "v_y", "yaw_rate", "roll")},
            }
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._state = np.zeros(7)
        self._image: np.ndarray | None = None

    # -- gymnasium API -------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = options or {}
        direction = options.get("direction", self.direction)
        if direction == "random":
            direction = "ccw" if self.np_random.random() < 0.5 else "cw"
        if direction not in ("ccw", "cw"):
            raise ValueError(f"direction: expected 'ccw' or 'cw', got {direction!r}")
        self._sign = 1.0 if direction == "ccw" else -1.0
        start = options.get("start", self.start)
        t = self.track
        if start == "random":
            start = float(self.np_random.uniform(0.0, t.length)) if t.closed else (0.0 if self._sign > 0 else t.length)
        start = float(start)
        if not np.isfinite(start):
            raise ValueError(f"start: expected a finite arc length, got {start!r}")
        i = int(round((start % t.length if t.closed else np.clip(start, 0.0, t.length)) / t.length * (len(t.centre) - (0 if t.closed else 1)))) % len(t.centre)
        x, y = t.centre[i]
        yaw = float(t.headings[i]) + (0.0 if self._sign > 0 else np.pi)
        self._state = np.array([x, y, yaw, 0.0, self.start_speed, 0.0, 0.0])
        self._pending = deque([np.zeros(2)] * self.delay_steps)
        self._applied = np.zeros(2)
        # Camera noise differs per episode and per frame, and follows the seed.
        self._noise_seed = int(self.np_random.integers(1 << 31))
        self._s_last = float(t.locate(self._state[None, :2])["s"][0])
        self._progress = 0.0
        self._distance = 0.0
        self._steps = 0
        self._crashed = False
        obs = self._observe()
        return obs, self._info()

    def step(self, action):
        if not hasattr(self, "_pending"):
            raise gym.error.ResetNeeded("TrackEnv.step: call reset() first (gymnasium's order)")
        try:
            action = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"action: expected [throttle, steering], two finite values, got {action!r}") from None
        if action.shape != (2,) or not np.all(np.isfinite(action)):
            raise ValueError(f"action: expected [throttle, steering], two finite values, got {action!r}")
        action = np.clip(action, -1.0, 1.0)
        self._pending.append(action)
        applied = self._pending.popleft()
        self._applied = applied
        before = self._state
        state = self.model.step(before, applied, DT).astype(np.float64)
        state[4:7] += self.np_random.normal(0.0, 1.0, 3) * self.process_noise
        self._state = state
        self._steps += 1
        self._distance += float(np.hypot(*(state[:2] - before[:2])))
        # One lookup for the CG (progress, cross-track error) and the footprint's corners.
        where = self.track.locate(np.vstack([state[None, :2], self._corners(state)]))
        s = float(where["s"][0])
        ds = s - self._s_last
        if self.track.closed:  # unwrap across the start line
            ds = (ds + 0.5 * self.track.length) % self.track.length - 0.5 * self.track.length
        self._s_last = s
        gained = self._sign * ds
        self._progress += gained
        self._crashed = bool(np.any(where["signed_distance"][1:] < 0.0))
        finished = not self.track.closed and (s >= self.track.length - 0.05 if self._sign > 0 else s <= 0.05)
        obs = self._observe()
        info = self._info(cross_track_error=float(where["lateral"][0]))
        info["finished"] = bool(finished)
        return obs, float(gained), bool(self._crashed or finished), False, info

    def render(self):
        if self.render_mode == "rgb_array":
            return self._image if self._image is not None else self._observe()["image"]
        return None

    # -- helpers ------------------------------------------------------------------------
    def _corners(self, state: np.ndarray) -> np.ndarray:
        """World positions (4, 2) of the body footprint's corners."""
        x, y, yaw = state[:3]
        p = self.params
        c, s = np.cos(yaw), np.sin(yaw)
        centre = np.array([x, y]) + 0.5 * (p.lf - p.lr) * np.array([c, s])
        return centre + _CORNERS @ np.array([[c, s], [-s, c]])

    def _wheel_speeds(self, state: np.ndarray) -> np.ndarray:
        """Angular speeds (rad/s) of front-left, front-right, rear-left, rear-right."""
        p = self.params
        vx, vy, r = state[4], state[5], state[6]
        half = 0.5 * p.track_width
        rear = np.array([vx - r * half, vx + r * half])
        # The front wheels roll along their own heading, steered by the applied command.
        delta = float(self._applied[1]) * p.max_steer
        v_front = vx * np.cos(delta) + (vy + p.lf * r) * np.sin(delta)
        front = np.array([v_front - r * half, v_front + r * half])
        return (np.concatenate([front, rear]) / p.wheel_radius).astype(np.float32)

    def _observe(self) -> dict[str, Any]:
        st = self._state
        image, _ = self.renderer.render(st[:3], roll=float(st[3]), frame=(self._noise_seed << 24) + self._steps)
        self._image = image
        return {
            "image": image,
            "wheel_speeds": self._wheel_speeds(st),
            "v_x": np.array(st[4], dtype=np.float32),
            "v_y": np.array(st[5], dtype=np.float32),
            "yaw_rate": np.array(st[6], dtype=np.float32),
            "roll": np.array(st[3], dtype=np.float32),
        }

    def _info(self, cross_track_error: float | None = None) -> dict[str, Any]:
        st = self._state
        if cross_track_error is None:
            cross_track_error = float(self.track.locate(st[None, :2])["lateral"][0])
        return {
            "pose": st[:3].copy(),
            "state": st.copy(),
            "progress": self._progress,
            "distance": self._distance,
            "laps": int(self._progress // self.track.length) if self.track.closed else 0,
            "cross_track_error": cross_track_error,
            "crashed": self._crashed,
            "direction": "ccw" if self._sign > 0 else "cw",
        }

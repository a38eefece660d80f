"""
The extension module. Declarative, so that pyo3's introspection sees every class and
constant and `maturin generate-stubs` writes `_core.pyi` from it.
"""

from _typeshed import Incomplete
from typing import Any, Final, final
DT: Final[float]
IMAGE_HEIGHT: Final[int]
IMAGE_WIDTH: Final[int]
__version__: Final[str]

@final
class Appearance:
    """
    How a track looks: surface, border kind, lighting, camera noise. `Appearance.preset("C")`,
    then `.replace(border="none", ...)` for variants.
    """
    MAX_SHIFT: Final[int]
    """
    The largest shift of a look (`shifted`, `airl eval --shift`).
    """
    def __repr__(self, /) -> str: ...
    @staticmethod
    def preset(name: str) -> Appearance: ...
    @staticmethod
    def random(seed: "int") -> Appearance:
        """
        A random look from a seed (an int >= 0), for unseen tracks.
        """
    def replace(self, /, **changes) -> Appearance:
        """
        A copy with some fields changed, by keyword (the names of `to_dict`).
        """
    def shifted(self, /, shift: "int", seed: "int | None" = None) -> Appearance:
        """
        This look moved `shift` steps away from itself (0 unchanged, 4 strong, at most 6) along
        ground, track and border colour, light, sun, sky, exposure, noise and blur; the
        directions come from `seed`. The geometry and the true costmap never change.
        """
    def to_dict(self, /) -> dict:
        """
        All fields as a dict.
        """

@final
class BicycleModel:
    """
    The vehicle model MPPI rolls out: `BicycleModel("kinematic")` or `BicycleModel("dynamic")`.
    """
    def __new__(cls, /, kind: str = "kinematic", params: VehicleParams | None = None, integrator: Incomplete | None = None, substeps: Any | None = None) -> BicycleModel: ...
    def __repr__(self, /) -> str: ...
    def derivative(self, /, state: Any, control: Any) -> Incomplete:
        """
        The state derivative.
        """
    @property
    def integrator(self, /) -> str: ...
    @property
    def kind(self, /) -> str: ...
    @property
    def params(self, /) -> VehicleParams:
        """
        A read-only copy of the parameters.
        """
    def rollout(self, /, states: Any, controls: Any, dt: "float" = ...) -> Incomplete:
        """
        Rolls control sequences out. `states` (7,) with `controls` (T, 2) gives (T, 7);
        `states` (N, 7) with `controls` (N, T, 2) gives (N, T, 7), in parallel, without the GIL.
        """
    def step(self, /, state: Any, control: Any, dt: "float" = ...) -> Incomplete:
        """
        The state after one step of `dt` seconds.
        """
    @property
    def substeps(self, /) -> int: ...

@final
class Camera:
    """
    A camera: a pinhole with a mount pose on the vehicle (AutoRally's by default), or any 3x4
    projection matrix through `Camera.from_matrix`.

    Pixels are continuous (col, row) coordinates with the origin at the top-left corner of the
    image: pixel (i, j) covers [i, i + 1) x [j, j + 1) and its centre is (i + 0.5, j + 0.5). The
    renderer casts each pixel's ray through its centre and a costmap lookup truncates to the
    pixel that holds the point, so the two agree. (OpenCV puts pixel centres at integers: the
    same numbers, read half a pixel apart.) The vehicle frame is x forward, y left, z up, at the
    CG on the ground.
    """
    def __new__(cls, /, width: "int" = ..., height: "int" = ..., *, fx: "float" = ..., fy: "float" = ..., cx: "float" = ..., cy: "float" = ..., mount_x: "float" = ..., mount_y: "float" = ..., mount_height: "float" = ..., pitch: "float" = ..., yaw: "float" = ...) -> Camera:
        """
        Intrinsics left out default to AutoRally's 1280x1024 camera scaled to width x height
        (an argument given as None is refused: leave it out).
        The mount is in the vehicle frame (m, rad): forward of the CG, left, height above the
        ground, downward pitch, leftward yaw.
        """
    def __repr__(self, /) -> str: ...
    @property
    def extrinsics(self, /) -> tuple[Incomplete, Incomplete] | None:
        """
        Pinhole cameras: the extrinsics (R 3x3, t 3) from the vehicle frame to OpenCV's camera
        frame, as `cv2.projectPoints` takes them (after `cv2.Rodrigues(R)`).
        """
    @staticmethod
    def from_matrix(matrix: Any, width: "int", height: "int") -> Camera:
        """
        A camera from any 3x4 matrix `matrix` mapping homogeneous vehicle-frame points (x, y, z, 1)
        to homogeneous pixels (col, row, 1), for an image of `width` x `height`: affine and
        top-down cameras included (give a top-down camera a zero z column: the planner's points
        lie on the ground). Pixels follow the class's convention (centres at +0.5).
        """
    def ground_points(self, /, pixels: Any, roll: "float | None" = None) -> tuple[Incomplete, Incomplete]:
        """
        Casts pixels (N, 2) as (col, row) to the ground plane. Returns `(points (N, 3), valid
        (N,))` in the vehicle frame; pixels above the horizon are not valid.
        """
    @property
    def height(self, /) -> int: ...
    @property
    def intrinsics(self, /) -> Incomplete | None:
        """
        Pinhole cameras: the intrinsic matrix K (3x3); None for a matrix camera.
        """
    @property
    def matrix(self, /) -> Incomplete:
        """
        The 3x4 projection matrix at zero roll.
        """
    def matrix_with_roll(self, /, roll: "float | None" = None) -> Incomplete:
        """
        The 3x4 projection matrix with the body rolled by `roll` rad.
        """
    def project(self, /, points: Any, roll: "float | None" = None, pose: Any | None = None) -> tuple[Incomplete, Incomplete]:
        """
        Projects points (N, 3) to pixels. Points are in the vehicle frame, or in the world
        frame when `pose = (x, y, yaw)` of the vehicle is given. Returns `(pixels (N, 2),
        valid (N,))`: valid means in front of the camera and inside the image; points behind
        the camera give NaN pixels.
        """
    @staticmethod
    def top_down(px_per_m: "tuple[float, float]", origin_px: "tuple[float, float]", size: "tuple[int, int]") -> Camera:
        """
        A top-down camera over the ground, for a world drawn from above: the car's CG at pixel
        `origin_px = (col, row)`, forward up the image and left to the left, `px_per_m =
        (forward, sideways)` pixels per metre, an image of `size = (width, height)`; z is
        ignored, as on the ground. `Camera.top_down((10, 10), (48, 80), (96, 96))` sees 8 m
        ahead and 4.8 m to each side of a car near the bottom of a 96 x 96 image.
        """
    def visitation(self, /, paths: Any, weights: Any | None = None, *, roll: "float | None" = None, footprint: "tuple[float, float] | None" = None, footprint_offset: "float | None" = None, min_weight: "float | None" = None) -> tuple[Incomplete, float, float]:
        """
        Where trajectories put the car in this camera's image: `paths` (N, T, 3) or (T, 3) of
        (x, y, yaw) in the vehicle frame at the image's pose (the frame `Mppi`'s image-mode
        rollouts use), trajectory k weighing `weights[k]` (default 1 each). Counts the points
        `Mppi.visitation()` and `ImageCost` use: returns the same `(visits (H, W) float32,
        outside, skipped)`. `min_weight` is 0 unless given: every path counts (an expert's
        weighs 1, not a planner's share of 1).
        """
    @property
    def width(self, /) -> int: ...

@final
class ClearanceCost:
    """
    Either mode: `weight (1 - d / reach)^2` per step at the reference point, d (m) its distance
    on the ground from the nearest cost (a costmap pixel, or a map value, at or above
    `threshold`), 0 beyond `reach`. Once per command the costmap goes onto a metric grid of
    `resolution` m cells, [-extent, extent) m about the car; a cell the camera cannot see is
    not cost. A rollout is read at every `stride`-th step, each lookup counted `stride` times.
    """
    def __eq__(self, other: object, /) -> bool: ...
    def __new__(cls, /, *, weight: "float | None" = None, reach: "float | None" = None, threshold: "float | None" = None, resolution: "float | None" = None, extent: "float | None" = None, stride: "int | None" = None) -> ClearanceCost: ...
    def __repr__(self, /) -> str: ...
    @property
    def extent(self, /) -> float: ...
    @property
    def reach(self, /) -> float: ...
    @property
    def resolution(self, /) -> float: ...
    @property
    def stride(self, /) -> int: ...
    @property
    def threshold(self, /) -> float | None:
        """
        None: 0.5 in image mode, 1.0 (the border) in world mode.
        """
    @property
    def weight(self, /) -> float: ...

@final
class ImageCost:
    """
    Image mode: `coeff` times the costmap's value under the car at every step, the mean over
    the checked points (the reference point, or the outline with `footprint=(length, width)`);
    a point out of view reads `outside_cost`. Linear in the costmap: the cost a learned
    costmap is fitted to, whose gradient per pixel is `Mppi.visitation()`.
    """
    def __eq__(self, other: object, /) -> bool: ...
    def __new__(cls, /, *, coeff: "float | None" = None, outside_cost: "float | None" = None, footprint: "tuple[float, float] | None" = None, footprint_offset: "float | None" = None) -> ImageCost: ...
    def __repr__(self, /) -> str: ...
    @property
    def coeff(self, /) -> float: ...
    @property
    def footprint(self, /) -> tuple[float, float] | None: ...
    @property
    def footprint_offset(self, /) -> float: ...
    @property
    def outside_cost(self, /) -> float: ...

@final
class ImageCrashCost:
    """
    Image mode: C_crash where a checked point (the reference point, or the car's outline with
    `footprint=(length, width)`) lands on a costmap pixel at or above `threshold`.
    """
    def __eq__(self, other: object, /) -> bool: ...
    def __new__(cls, /, *, coeff: "float | None" = None, threshold: "float | None" = None, outside_cost: "float | None" = None, sticky: "bool | None" = None, footprint: "tuple[float, float] | None" = None, footprint_offset: "float | None" = None, memory: "int | None" = None, ego_mask: Any | None = None) -> ImageCrashCost: ...
    def __repr__(self, /) -> str: ...
    @property
    def coeff(self, /) -> float: ...
    @property
    def ego_mask(self, /) -> Incomplete | None:
        """
        The do-not-care pixels (H, W) of bool, or None: a checked point there is free.
        """
    @property
    def footprint(self, /) -> tuple[float, float] | None:
        """
        `(length, width)` in metres, or None for the reference point alone.
        """
    @property
    def footprint_offset(self, /) -> float: ...
    @property
    def memory(self, /) -> int: ...
    @property
    def outside_cost(self, /) -> float: ...
    @property
    def sticky(self, /) -> bool: ...
    @property
    def threshold(self, /) -> float: ...

@final
class Mppi:
    """
    MPPI. With a `camera` it plans in image space on a costmap given to every `command`; with
    a `world_map` it plans on the metric track map (the expert); with neither, on speed alone.

    One `Mppi` may be shared by threads: calls are serialised by a lock (waited for without
    the GIL), so they run one at a time and property reads wait for a running command.
    """
    def __new__(cls, /, config: MppiConfig | None = None, model: BicycleModel | None = None, camera: Camera | None = None, world_map: WorldMap | None = None, costs: Any | None = None, *, keep_rollouts: "bool | None" = None) -> Mppi: ...
    def __repr__(self, /) -> str: ...
    def command(self, /, state: Any, costmap: Any | None = None) -> Incomplete:
        """
        One control step: returns `[throttle, steering]` (float32). `state` is
        `[x, y, yaw, roll, v_x, v_y, yaw_rate]`; in image mode only roll, v_x, v_y and yaw rate
        are read, and `costmap` (float32, (height, width) of the camera, C-contiguous, values
        finite) is required. The costmap is copied (80 kB at 160x128) before the GIL is
        released, so another Python thread may write it meanwhile.
        """
    @property
    def config(self, /) -> MppiConfig:
        """
        A read-only copy of the settings in use (build a new `Mppi` to change them).
        """
    @property
    def cost_names(self, /) -> list[str]:
        """
        The names of the cost terms, in the order they are summed.
        """
    @property
    def effective_sample_size(self, /) -> float:
        """
        1 / sum(w_k^2) of the last iteration: from 1 (one rollout dominates) to K.
        """
    @property
    def keep_rollouts(self, /) -> bool:
        """
        Whether the controller keeps its rollouts for `visitation()`.
        """
    @property
    def mode(self, /) -> str:
        """
        'image', 'world' or 'speed'.
        """
    @property
    def model(self, /) -> BicycleModel: ...
    @property
    def nominal_pixels(self, /) -> Incomplete:
        """
        Image mode: the nominal trajectory as pixels (T, 2) of (col, row); NaN where a point
        falls outside the image. Empty in world mode.
        """
    @property
    def nominal_trajectory(self, /) -> Incomplete:
        """
        The last command's plan rolled out without noise (T, 7): in the vehicle frame of the
        image pose in image mode, in the world frame otherwise. Empty before the first command.
        """
    @property
    def plan(self, /) -> Incomplete:
        """
        The current plan (T, 2), already shifted for the next step.
        """
    def reset(self, /) -> None:
        """
        Forgets the plan and the executed controls.
        """
    @property
    def sample_costs(self, /) -> Incomplete: ...
    def sampled_rollouts(self, /, indices: "Sequence[int]") -> Incomplete:
        """
        The sampled rollouts `indices` (ints < K, at most K of them) of the last iteration,
        (n, T, 7): re-rolled from the controls they were priced on, the trajectories behind
        `sample_costs`; in the frame of the image pose in image mode, as
        `nominal_trajectory` (to within float rounding). For drawing a subsample coloured by cost.
        """
    def set_costs(self, /, costs: Any) -> None:
        """
        Replaces every cost term (a list, as `costs=` takes), keeping the plan: the next command
        is warm-started as before. For terms whose parameters change between steps (a desired
        speed, a learned out-of-view cost); a term of the other mode is a ValueError.
        """
    @property
    def simd(self, /) -> str:
        """
        The SIMD path its rollouts run on (`airl.build_info()["simd"]`, the process's).
        """
    @property
    def temperature(self, /) -> float:
        """
        The temperature lambda of the last iteration: the config's, or the one chosen for
        `target_ess`.
        """
    def visitation(self, /, *, footprint: "tuple[float, float] | None" = None, footprint_offset: "float | None" = None, min_weight: "float | None" = None) -> tuple[Incomplete, float, float]:
        """
        Rollout costs S_k of the last iteration (K,).
        Image mode, with `keep_rollouts=True`: where the last command's last iteration put the
        car in the costmap, each rollout weighted as MPPI weighed it (the weights sum to 1),
        counting the reference point or the `footprint`'s outline at every step, each point
        1 / points. Returns `(visits (H, W) float32, outside, skipped)`: the weight out of view,
        and that of the rollouts lighter than `min_weight`, left out. The visits and `outside`
        sum to horizon * (1 - skipped). With `ImageCost(footprint=...)` of the same footprint,
        the visits are the gradient of the weighted mean cost per pixel, over `coeff`.
        """

@final
class MppiConfig:
    """
    MPPI's optimiser settings, with the paper's defaults; any field can be given by keyword.
    The cost terms carry their own parameters (`airl.costs`).
    """
    def __eq__(self, other: object, /) -> bool: ...
    def __new__(cls, /, **kwargs) -> MppiConfig:
        """
        The defaults; any field can be given by keyword.
        """
    def __repr__(self, /) -> str: ...
    @property
    def actuator_lag(self, /) -> float:
        """
        The actuators' first-order lag (s; 0: none): rollouts apply the commands through it.
        """
    @actuator_lag.setter
    def actuator_lag(self, /, value: Any) -> None: ...
    @property
    def arithmetic(self, /) -> str:
        """
        How the rollouts step the model: 'fast' (the planners': divisions by parameters as
        products, the steering angle's sine and cosine unreduced), or 'exact' (the
        simulator's operations, the map expert's bits).
        """
    @arithmetic.setter
    def arithmetic(self, /, value: Any) -> None: ...
    @property
    def control_max(self, /) -> list[float]:
        """
        Upper bounds of [throttle, steering].
        """
    @control_max.setter
    def control_max(self, /, value: Any) -> None: ...
    @property
    def control_min(self, /) -> list[float]:
        """
        Lower bounds of [throttle, steering].
        """
    @control_min.setter
    def control_min(self, /, value: Any) -> None: ...
    @property
    def delay_steps(self, /) -> int:
        """
        Plan from the state this many steps ahead (the actuation delay).
        """
    @delay_steps.setter
    def delay_steps(self, /, value: Any) -> None: ...
    @property
    def dt(self, /) -> float:
        """
        Step length (s).
        """
    @dt.setter
    def dt(self, /, value: Any) -> None: ...
    @property
    def horizon(self, /) -> int:
        """
        Steps per rollout (T).
        """
    @horizon.setter
    def horizon(self, /, value: Any) -> None: ...
    @property
    def iterations(self, /) -> int:
        """
        Optimisation iterations per control step.
        """
    @iterations.setter
    def iterations(self, /, value: Any) -> None: ...
    @property
    def noise_std(self, /) -> list[float]:
        """
        Standard deviation of the control noise, [throttle, steering].
        """
    @noise_std.setter
    def noise_std(self, /, value: Any) -> None: ...
    @property
    def num_samples(self, /) -> int:
        """
        Sampled control sequences per iteration (K).
        """
    @num_samples.setter
    def num_samples(self, /, value: Any) -> None: ...
    @property
    def num_threads(self, /) -> int:
        """
        Worker threads; 0 uses all cores. The result never depends on it.
        """
    @num_threads.setter
    def num_threads(self, /, value: Any) -> None: ...
    @property
    def pure_noise_fraction(self, /) -> float:
        """
        Share of rollouts that are pure noise around zero.
        """
    @pure_noise_fraction.setter
    def pure_noise_fraction(self, /, value: Any) -> None: ...
    @property
    def sampler(self, /) -> str:
        """
        How the control noise is drawn: 'fast' (the planners'), or 'box_muller' (the bits
        the map expert's datasets were collected with).
        """
    @sampler.setter
    def sampler(self, /, value: Any) -> None: ...
    @property
    def seed(self, /) -> int:
        """
        Seed of the noise: the same seed and inputs give bit-identical commands.
        """
    @seed.setter
    def seed(self, /, value: Any) -> None: ...
    @property
    def target_ess(self, /) -> float:
        """
        Adapt lambda each iteration to this effective sample size (0: keep `temperature`).
        """
    @target_ess.setter
    def target_ess(self, /, value: Any) -> None: ...
    @property
    def temperature(self, /) -> float:
        """
        Temperature lambda of the weights exp(-(S - min S) / lambda).
        """
    @temperature.setter
    def temperature(self, /, value: Any) -> None: ...
    def to_dict(self, /) -> dict:
        """
        Every field, by name.
        """

@final
class Renderer:
    """
    Renders a track through a camera: first-person images with per-pixel labels, and
    top-down views.
    """
    BORDER: Final[int]
    DRIVABLE: Final[int]
    OFF_TRACK: Final[int]
    SKY: Final[int]
    def __new__(cls, /, track: Track, appearance: Appearance | None = None, camera: Camera | None = None) -> Renderer:
        """
        `appearance` defaults to the track's own (`Track.appearance`).
        """
    @property
    def appearance(self, /) -> Appearance: ...
    @property
    def camera(self, /) -> Camera: ...
    def render(self, /, pose: Any, roll: "float | None" = None, frame: "int | None" = None) -> tuple[Incomplete, Incomplete]:
        """
        The camera image (H, W, 3) uint8 and labels (H, W) uint8 seen from `pose = (x, y,
        yaw)` with body `roll`; `frame` seeds the camera noise.
        """
    def top_down(self, /, centre: Any, resolution: "float | None" = None, size: "tuple[int, int] | None" = None) -> Incomplete:
        """
        A top-down view of `size = (width, height)` pixels of `resolution` m around `centre`.
        """

@final
class SpeedCost:
    """
    C_speed (v_d - v_x)^2 per step: `SpeedCost(desired_speed=5.0, coeff=1.8)`.
    """
    def __eq__(self, other: object, /) -> bool: ...
    def __new__(cls, /, *, desired_speed: "float | None" = None, coeff: "float | None" = None) -> SpeedCost: ...
    def __repr__(self, /) -> str: ...
    @property
    def coeff(self, /) -> float: ...
    @property
    def desired_speed(self, /) -> float: ...

@final
class Track:
    """
    A track: a smooth centre line with a width profile, closed or open, with its look and
    desired speed. `Track.named("A")` (or `Track.preset("A")`) for the paper's tracks A-E,
    `Track.random(seed)` (or `Track.named("random:SEED")`) for unseen ones.
    """
    def __new__(cls, /, points: Any, closed: bool = True, width: "float | None" = None, name: str = "custom", *, appearance: Appearance | None = None, desired_speed: "float | None" = None) -> Track:
        """
        A track through control points (M, 2) in metres, with a constant width (m), its look
        (default: A's) and its desired speed (default: the paper's off-road 5 m/s).
        """
    def __repr__(self, /) -> str: ...
    @property
    def appearance(self, /) -> Appearance:
        """
        How it looks: the preset's record, a random track's own random look, else A's.
        """
    @property
    def arc_length(self, /) -> Incomplete:
        """
        Arc length of each centre-line point (N,).
        """
    def borders(self, /) -> tuple[Incomplete, Incomplete]:
        """
        The (left, right) borders, (N, 2) each, left of the driving direction first.
        """
    @property
    def centre(self, /) -> Incomplete:
        """
        Centre-line points (N, 2), 5 cm apart in arc length.
        """
    @property
    def closed(self, /) -> bool: ...
    @property
    def copy_of(self, /) -> str | None:
        """
        The preset whose geometry this one shares under another look ("B" for D, "A" for E),
        else None.
        """
    @property
    def desired_speed(self, /) -> float:
        """
        The desired speed v_d on this track (m/s): the preset's record, else 5 m/s.
        """
    @property
    def half_widths(self, /) -> Incomplete:
        """
        Half the width at each centre-line point (N,), m.
        """
    @property
    def headings(self, /) -> Incomplete:
        """
        Heading of the centre line (N,), rad.
        """
    @property
    def length(self, /) -> float:
        """
        Centre-line length (m).
        """
    def locate(self, /, points: Any) -> dict:
        """
        Where points (N, 2) lie: a dict of (N,) arrays `s` (progress, m), `lateral` (signed,
        left positive), `half_width`, `heading`, `signed_distance` (to the nearer border,
        positive on the track) and `cost` (0 centre, 1 border).
        """
    @property
    def name(self, /) -> str: ...
    @staticmethod
    def named(name: str) -> Track:
        """
        A track by name: a preset ("A"-"E") or "random:SEED" (`Track.random(SEED)`).
        """
    @staticmethod
    def preset(name: str) -> Track:
        """
        One of the paper's tracks: "A" (training), "B", "C", "D", "E".
        """
    @staticmethod
    def presets() -> list[str]:
        """
        The names of the presets.
        """
    @staticmethod
    def random(seed: "int", length: "float | None" = None, width: "float | None" = None) -> Track:
        """
        A random closed track from a seed (an int >= 0), of about `length` m (default 120) and
        `width` m (default 3), with its own random look.
        """
    def world_map(self, /, resolution: "float | None" = None, margin: "float | None" = None) -> WorldMap:
        """
        The metric costmap for the map-based expert (0 centre, 1 border, above 1 off track).
        """

@final
class VehicleParams:
    """
    Physical parameters, AutoRally-like by default (see PAPER.md, "The AutoRally platform").
    Each is checked against a physical range; `wheelbase` is lf + lr.
    """
    def __eq__(self, other: object, /) -> bool: ...
    def __new__(cls, /, **kwargs) -> VehicleParams:
        """
        The defaults; any field can be given by keyword.
        """
    def __repr__(self, /) -> str: ...
    @property
    def cg_height(self, /) -> float:
        """
        CG height above the ground (m).
        """
    @cg_height.setter
    def cg_height(self, /, value: Any) -> None: ...
    @property
    def drag(self, /) -> float:
        """
        Aerodynamic drag: force = drag * v_x |v_x| (N s^2 / m^2).
        """
    @drag.setter
    def drag(self, /, value: Any) -> None: ...
    @property
    def friction(self, /) -> float:
        """
        Tyre-road friction coefficient mu.
        """
    @friction.setter
    def friction(self, /, value: Any) -> None: ...
    @property
    def iz(self, /) -> float:
        """
        Yaw moment of inertia (kg m^2).
        """
    @iz.setter
    def iz(self, /, value: Any) -> None: ...
    @property
    def lf(self, /) -> float:
        """
        CG to front axle (m).
        """
    @lf.setter
    def lf(self, /, value: Any) -> None: ...
    def longitudinal_force(self, /, throttle: "float", v_x: "float") -> float:
        """
        The net longitudinal force (N) the models apply, for a foreign car model to match:
        `max_drive_force * throttle` for throttle >= 0, else `max_brake_force * throttle *
        s` (brakes, never reverses), minus `drag * v_x |v_x|` and `rolling_resistance *
        mass * 9.81 * s`, where `s = v_x / sqrt(v_x^2 + 0.01)` is a smooth sign.
        `throttle` in [-1, 1], `v_x` in m/s. The acceleration is this over `mass`.
        """
    @property
    def low_speed(self, /) -> float:
        """
        Below this forward speed (m/s) the dynamic model blends into the kinematic one.
        """
    @low_speed.setter
    def low_speed(self, /, value: Any) -> None: ...
    @property
    def lr(self, /) -> float:
        """
        CG to rear axle (m).
        """
    @lr.setter
    def lr(self, /, value: Any) -> None: ...
    @property
    def mass(self, /) -> float:
        """
        Mass (kg).
        """
    @mass.setter
    def mass(self, /, value: Any) -> None: ...
    @property
    def max_brake_force(self, /) -> float:
        """
        Braking force at throttle = -1 (N).
        """
    @max_brake_force.setter
    def max_brake_force(self, /, value: Any) -> None: ...
    @property
    def max_drive_force(self, /) -> float:
        """
        Longitudinal force at throttle = 1 (N).
        """
    @max_drive_force.setter
    def max_drive_force(self, /, value: Any) -> None: ...
    @property
    def max_steer(self, /) -> float:
        """
        Front wheel angle at steering = 1 (rad).
        """
    @max_steer.setter
    def max_steer(self, /, value: Any) -> None: ...
    @property
    def roll_damping(self, /) -> float:
        """
        Roll damping (N m s / rad).
        """
    @roll_damping.setter
    def roll_damping(self, /, value: Any) -> None: ...
    @property
    def roll_stiffness(self, /) -> float:
        """
        Roll stiffness (N m / rad).
        """
    @roll_stiffness.setter
    def roll_stiffness(self, /, value: Any) -> None: ...
    @property
    def rolling_resistance(self, /) -> float:
        """
        Rolling resistance coefficient: force = c * m * g.
        """
    @rolling_resistance.setter
    def rolling_resistance(self, /, value: Any) -> None: ...
    def to_dict(self, /) -> dict:
        """
        Every field, by name.
        """
    @property
    def track_width(self, /) -> float:
        """
        Track width (m).
        """
    @track_width.setter
    def track_width(self, /, value: Any) -> None: ...
    @property
    def tyre_b(self, /) -> float:
        """
        Magic-formula stiffness factor B (1/rad).
        """
    @tyre_b.setter
    def tyre_b(self, /, value: Any) -> None: ...
    @property
    def tyre_c(self, /) -> float:
        """
        Magic-formula shape factor C.
        """
    @tyre_c.setter
    def tyre_c(self, /, value: Any) -> None: ...
    @property
    def wheel_radius(self, /) -> float:
        """
        Wheel radius (m).
        """
    @wheel_radius.setter
    def wheel_radius(self, /, value: Any) -> None: ...
    @property
    def wheelbase(self, /) -> float:
        """
        lf + lr (m).
        """

@final
class WorldMap:
    """
    A metric grid map for world mode: `data[j, i]` is the value at world point
    `(origin[0] + i * resolution, origin[1] + j * resolution)`, in the AutoRally convention
    (0 on the centre line, 1 on the border, above 1 off the track).
    """
    def __new__(cls, /, data: Any, origin: Any, resolution: "float", outside_value: "float | None" = None) -> WorldMap: ...
    def __repr__(self, /) -> str: ...
    @property
    def origin(self, /) -> tuple[float, float]: ...
    @property
    def outside_value(self, /) -> float: ...
    @property
    def resolution(self, /) -> float: ...
    @property
    def shape(self, /) -> tuple[int, int]: ...
    def value(self, /, points: Any) -> Incomplete:
        """
        Bilinear values at world points (N, 2).
        """

@final
class WorldMapCost:
    """
    World mode: `track_coeff` times the map value per step, and C_crash where the map value at
    the reference point (or anywhere on the `footprint` outline) reaches `threshold`.
    """
    def __eq__(self, other: object, /) -> bool: ...
    def __new__(cls, /, *, track_coeff: "float | None" = None, coeff: "float | None" = None, threshold: "float | None" = None, sticky: "bool | None" = None, footprint: "tuple[float, float] | None" = None, footprint_offset: "float | None" = None) -> WorldMapCost: ...
    def __repr__(self, /) -> str: ...
    @property
    def coeff(self, /) -> float: ...
    @property
    def footprint(self, /) -> tuple[float, float] | None: ...
    @property
    def footprint_offset(self, /) -> float: ...
    @property
    def sticky(self, /) -> bool: ...
    @property
    def threshold(self, /) -> float: ...
    @property
    def track_coeff(self, /) -> float: ...

def build_info() -> dict:
    """
    What this build runs on: `{"version", "arch", "simd", "simd_supported"}`. `simd` is the
    path of the rollout kernels, chosen at import from the CPU (AVX2 where it has it, else the
    baseline) or forced by the environment variable `AIRL_SIMD`; every path gives the same bits.
    """

def __getattr__(name: str) -> Incomplete: ...

"""Type stubs for the Rust extension ``airl._core``. They match the pyo3 signatures."""

from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[npt.NDArray[np.float32], npt.NDArray[np.float64], Sequence[float], Sequence[Sequence[float]]]

class VehicleParams:
    """Physical parameters of the car (SI units), AutoRally-like by default."""

    mass: float
    iz: float
    lf: float
    lr: float
    cg_height: float
    wheel_radius: float
    track_width: float
    max_steer: float
    max_drive_force: float
    max_brake_force: float
    drag: float
    rolling_resistance: float
    tyre_b: float
    tyre_c: float
    friction: float
    roll_stiffness: float
    roll_damping: float
    low_speed: float
    def __init__(self, **kwargs: float) -> None: ...
    @property
    def wheelbase(self) -> float: ...
    def __eq__(self, other: object) -> bool: ...

class BicycleModel:
    """A kinematic or dynamic (Pacejka-tyre) bicycle. State [x, y, yaw, roll, v_x, v_y, yaw_rate],
    control [throttle, steering] in [-1, 1]."""

    def __init__(
        self,
        kind: str = "kinematic",
        params: Optional[VehicleParams] = None,
        integrator: Optional[str] = None,
        substeps: Optional[int] = None,
    ) -> None: ...
    @property
    def kind(self) -> str: ...
    @property
    def params(self) -> VehicleParams: ...
    @property
    def integrator(self) -> str: ...
    @property
    def substeps(self) -> int: ...
    def step(self, state: ArrayLike, control: ArrayLike, dt: float = 0.02) -> npt.NDArray[np.float32]: ...
    def derivative(self, state: ArrayLike, control: ArrayLike) -> npt.NDArray[np.float32]: ...
    def rollout(self, states: ArrayLike, controls: Any, dt: float = 0.02) -> npt.NDArray[np.float32]: ...

class Camera:
    """A pinhole camera on the vehicle (AutoRally's, scaled, by default) or any 3x4 projection."""

    def __init__(
        self,
        width: int = 160,
        height: int = 128,
        *,
        fx: Optional[float] = None,
        fy: Optional[float] = None,
        cx: Optional[float] = None,
        cy: Optional[float] = None,
        mount_x: float = 0.17,
        mount_y: float = 0.0,
        mount_height: float = 0.33,
        pitch: float = 0.0,
        yaw: float = 0.0,
    ) -> None: ...
    @staticmethod
    def from_matrix(matrix: ArrayLike, width: int, height: int) -> Camera: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def matrix(self) -> npt.NDArray[np.float64]: ...
    def matrix_with_roll(self, roll: float = 0.0) -> npt.NDArray[np.float64]: ...
    @property
    def intrinsics(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def extrinsics(self) -> Optional[Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]: ...
    def project(
        self, points: ArrayLike, roll: float = 0.0, pose: Optional[ArrayLike] = None
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]: ...
    def ground_points(
        self, pixels: ArrayLike, roll: float = 0.0
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]: ...

class WorldMap:
    """A metric grid map, 0 on the centre line, 1 on the border, above 1 off the track."""

    def __init__(
        self,
        data: npt.NDArray[np.float32],
        origin: ArrayLike,
        resolution: float,
        outside_value: float = 2.0,
    ) -> None: ...
    @property
    def shape(self) -> Tuple[int, int]: ...
    @property
    def origin(self) -> Tuple[float, float]: ...
    @property
    def resolution(self) -> float: ...
    @property
    def outside_value(self) -> float: ...
    def value(self, points: ArrayLike) -> npt.NDArray[np.float32]: ...

class MppiConfig:
    """MPPI settings with the paper's defaults (K=2048, T=60, dt=0.02, ...)."""

    num_samples: int
    horizon: int
    dt: float
    noise_std: list[float]
    temperature: float
    iterations: int
    target_ess: float
    delay_steps: int
    pure_noise_fraction: float
    control_min: list[float]
    control_max: list[float]
    seed: int
    num_threads: int
    def __init__(self, **kwargs: Any) -> None: ...
    def __eq__(self, other: object) -> bool: ...

class Mppi:
    """MPPI in image mode (camera), world mode (world_map) or on speed alone."""

    def __init__(
        self,
        config: Optional[MppiConfig] = None,
        model: Optional[BicycleModel] = None,
        camera: Optional[Camera] = None,
        world_map: Optional[WorldMap] = None,
        costs: Optional[Sequence[SpeedCost | ImageCrashCost | WorldMapCost]] = None,
    ) -> None: ...
    def command(
        self, state: ArrayLike, costmap: Optional[npt.NDArray[np.float32]] = None
    ) -> npt.NDArray[np.float32]: ...
    def reset(self) -> None: ...
    @property
    def mode(self) -> str: ...
    @property
    def config(self) -> MppiConfig: ...
    @property
    def model(self) -> BicycleModel: ...
    @property
    def plan(self) -> npt.NDArray[np.float32]: ...
    @property
    def nominal_trajectory(self) -> npt.NDArray[np.float32]: ...
    @property
    def nominal_pixels(self) -> npt.NDArray[np.float32]: ...
    @property
    def sample_costs(self) -> npt.NDArray[np.float32]: ...
    @property
    def effective_sample_size(self) -> float: ...
    @property
    def temperature(self) -> float: ...
    @property
    def cost_names(self) -> list[str]: ...

class SpeedCost:
    """C_speed (v_d - v_x)^2 per step."""

    def __init__(self, *, desired_speed: Optional[float] = None, coeff: Optional[float] = None) -> None: ...
    @property
    def desired_speed(self) -> float: ...
    @property
    def coeff(self) -> float: ...
    def __eq__(self, other: object) -> bool: ...

class ImageCrashCost:
    """Image mode: C_crash where a checked point (the CG, or the outline) lands on cost."""

    def __init__(
        self,
        *,
        coeff: Optional[float] = None,
        threshold: Optional[float] = None,
        outside_cost: Optional[float] = None,
        sticky: Optional[bool] = None,
        footprint: Optional[Tuple[float, float]] = None,
        footprint_offset: Optional[float] = None,
        memory: Optional[int] = None,
    ) -> None: ...
    @property
    def coeff(self) -> float: ...
    @property
    def threshold(self) -> float: ...
    @property
    def outside_cost(self) -> float: ...
    @property
    def sticky(self) -> bool: ...
    @property
    def footprint(self) -> Optional[Tuple[float, float]]: ...
    @property
    def footprint_offset(self) -> float: ...
    @property
    def memory(self) -> int: ...
    def __eq__(self, other: object) -> bool: ...

class WorldMapCost:
    """World mode: track_coeff times the map value, and C_crash at the threshold."""

    def __init__(
        self,
        *,
        track_coeff: Optional[float] = None,
        coeff: Optional[float] = None,
        threshold: Optional[float] = None,
        sticky: Optional[bool] = None,
        footprint: Optional[Tuple[float, float]] = None,
        footprint_offset: Optional[float] = None,
    ) -> None: ...
    @property
    def track_coeff(self) -> float: ...
    @property
    def coeff(self) -> float: ...
    @property
    def threshold(self) -> float: ...
    @property
    def sticky(self) -> bool: ...
    @property
    def footprint(self) -> Optional[Tuple[float, float]]: ...
    @property
    def footprint_offset(self) -> float: ...
    def __eq__(self, other: object) -> bool: ...

class Track:
    """A smooth centre line with a width profile, closed or open: the paper's A-E or random."""

    def __init__(self, points: ArrayLike, closed: bool = True, width: float = 3.0, name: str = "custom") -> None: ...
    @staticmethod
    def preset(name: str) -> Track: ...
    @staticmethod
    def presets() -> list[str]: ...
    @staticmethod
    def random(seed: int, length: float = 120.0, width: float = 3.0) -> Track: ...
    @property
    def name(self) -> str: ...
    @property
    def closed(self) -> bool: ...
    @property
    def length(self) -> float: ...
    @property
    def centre(self) -> npt.NDArray[np.float32]: ...
    @property
    def arc_length(self) -> npt.NDArray[np.float32]: ...
    @property
    def headings(self) -> npt.NDArray[np.float32]: ...
    @property
    def half_widths(self) -> npt.NDArray[np.float32]: ...
    def borders(self) -> Tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]: ...
    def locate(self, points: ArrayLike) -> dict[str, npt.NDArray[np.float32]]: ...
    def world_map(self, resolution: float = 0.1, margin: float = 2.0) -> WorldMap: ...

class Appearance:
    """How a track looks: surface, border kind, lighting, camera noise (presets A-E)."""

    @staticmethod
    def preset(name: str) -> Appearance: ...
    @staticmethod
    def random(seed: int) -> Appearance: ...
    def to_dict(self) -> dict[str, Any]: ...
    def replace(self, **changes: Any) -> Appearance: ...

class Renderer:
    """First-person images with per-pixel labels, and top-down views, of a track."""

    DRIVABLE: int
    BORDER: int
    OFF_TRACK: int
    SKY: int
    def __init__(self, track: Track, appearance: Optional[Appearance] = None, camera: Optional[Camera] = None) -> None: ...
    @property
    def appearance(self) -> Appearance: ...
    @property
    def camera(self) -> Camera: ...
    def render(
        self, pose: ArrayLike, roll: float = 0.0, frame: int = 0
    ) -> Tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]: ...
    def top_down(
        self, centre: ArrayLike, resolution: float = 0.1, size: Tuple[int, int] = (480, 480)
    ) -> npt.NDArray[np.uint8]: ...

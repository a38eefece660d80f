"""The dataset format: numpy shards with a JSON manifest.

A dataset is a folder::

    manifest.json           {"format": "airl-dataset", "version": 1, "meta": {...},
                             "shards": [{"name": "shard-000000", "frames": 500}, ...]}
    shard-000000/
        image.npy           uint8   (N, H, W, 3)  camera images
        wheel_speeds.npy    float32 (N, k)        the speed input: rad/s, FL FR RL RR (k = 4, AutoRally)
        state.npy           float32 (N, 7)        true state [x, y, yaw, roll, v_x, v_y, yaw_rate] (NaN if unknown)
        expert.npy          float32 (N, 2)        the expert's [throttle, steering]: the label
        applied.npy         float32 (N, 2)        what was executed (noise, DAgger mixing)
        episode.npy         int64   (N,)          episode number
        step.npy            int64   (N,)          step within the episode
        track.npy           <U16    (N,)          track name
        seed.npy            int64   (N,)          episode seed

Why this format: plain ``.npy`` files need nothing beyond numpy, memory-map for random
access from a torch ``Dataset`` without loading everything, and are read by any tool. Each
shard is written to a temporary folder and renamed into place, and the manifest is replaced
atomically after it: an interrupted run loses at most the shard in flight and never leaves a
half-written shard in the manifest. zarr or HDF5 would add a dependency for no gain here.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

FORMAT, VERSION = "airl-dataset", 1
#: The widest speed input a dataset and a network may carry (AutoRally's is 4 wheel speeds).
MAX_SPEED_INPUTS = 64

FIELDS = {
    "image": np.uint8,
    "wheel_speeds": np.float32,
    "state": np.float32,
    "expert": np.float32,
    "applied": np.float32,
    "episode": np.int64,
    "step": np.int64,
    "track": "<U16",
    "seed": np.int64,
}


#: What a frame from outside this project's simulator may leave out, and what is stored then.
OPTIONAL: dict[str, Any] = {"state": np.full(7, np.nan, np.float32), "applied": None, "track": "", "seed": 0}


class DatasetError(ValueError):
    """A dataset folder that is missing, foreign, inconsistent or truncated."""


def _read_manifest(root: Path) -> dict[str, Any] | None:
    path = root / "manifest.json"
    if not path.exists():
        return None
    try:
        manifest = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, ValueError, RecursionError) as e:  # JSON and Unicode errors are ValueErrors
        raise DatasetError(f"{path}: not a readable manifest ({type(e).__name__}: {str(e)[:200]})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise DatasetError(f"{path}: not an airl dataset (format {manifest.get('format') if isinstance(manifest, dict) else None!r})")
    if manifest.get("version") != VERSION:
        raise DatasetError(f"{path}: format version {manifest.get('version')}, this airl reads {VERSION}")
    shards, meta, episodes = manifest.get("shards"), manifest.get("meta"), manifest.get("episodes", 0)
    if not isinstance(shards, list) or not isinstance(meta, dict) or not _is_count(episodes):
        raise DatasetError(f"{path}: a damaged manifest (expected a list of shards, a dict of meta and a count of episodes)")
    for i, shard in enumerate(shards):
        # A shard is named by its place, so a manifest can never point outside its folder.
        if not (isinstance(shard, dict) and shard.get("name") == f"shard-{i:06d}" and _is_count(shard.get("frames"))):
            raise DatasetError(f"{path}: shard {i} is damaged ({str(shard)[:100]}); expected {{'name': 'shard-{i:06d}', 'frames': N}}")
    return manifest


def _is_count(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 10**9


def _write_json_atomic(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


class DatasetWriter:
    """Appends frames to a dataset folder, shard by shard; resumes an existing one.

    ``meta`` describes how the data is made (tracks, seeds, expert settings). Resuming a
    dataset made with other ``meta`` is an error, as is writing into a folder that holds
    anything but an airl dataset.
    """

    def __init__(self, root: str | os.PathLike, meta: dict[str, Any], shard_frames: int = 500):
        self.root = Path(root)
        if shard_frames < 1:
            raise ValueError(f"shard_frames: expected >= 1, got {shard_frames}")
        self.shard_frames = shard_frames
        meta = json.loads(json.dumps(meta))  # normalise: what the manifest will hold
        if self.root.exists() and not self.root.is_dir():
            raise DatasetError(f"{self.root}: exists and is not a folder")
        manifest = _read_manifest(self.root) if self.root.exists() else None
        if manifest is None and self.root.exists():
            others = [p.name for p in self.root.iterdir() if not p.name.startswith(".tmp-")]
            if others:
                raise DatasetError(f"{self.root}: exists and holds other content ({', '.join(sorted(others)[:3])}...), not an airl dataset")
        if manifest is not None and manifest["meta"] != meta:
            raise DatasetError(f"{self.root}: holds a dataset made with other settings; use another folder\n  theirs: {manifest['meta']}\n  ours:   {meta}")
        self.root.mkdir(parents=True, exist_ok=True)
        # Shards in flight when a run was interrupted are not in the manifest: drop them.
        for p in self.root.glob(".tmp-*"):
            shutil.rmtree(p, ignore_errors=True)
        self.manifest = manifest or {"format": FORMAT, "version": VERSION, "meta": meta, "shards": [], "episodes": 0}
        # A damaged or missing shard, and every shard after it, is dropped: what they held is
        # made again by the resumed run (``repaired`` names them).
        self.repaired: list[str] = []
        shards = self.manifest["shards"]
        for i, shard in enumerate(shards):
            problem = _shard_problem(self.root, shard)
            if problem:
                self.repaired = [s["name"] for s in shards[i:]]
                self.manifest["shards"] = shards[:i]
                break
        known = {s["name"] for s in self.manifest["shards"]}
        for p in self.root.glob("shard-*"):  # renamed into place but never committed, or dropped
            if p.name not in known:
                shutil.rmtree(p, ignore_errors=True)
        if self.repaired:
            _write_json_atomic(self.root / "manifest.json", self.manifest)
        self._buffer: dict[str, list] = {k: [] for k in FIELDS}

    def last_frame(self) -> tuple[int, int] | None:
        """(episode, step) of the last frame on disk, or None for an empty dataset: where a
        resumed collection picks up."""
        if not self.manifest["shards"]:
            return None
        shard = self.root / self.manifest["shards"][-1]["name"]
        return int(np.load(shard / "episode.npy", mmap_mode="r")[-1]), int(np.load(shard / "step.npy", mmap_mode="r")[-1])

    def set_episodes(self, n: int) -> None:
        """Episodes started so far (a resumed collection redoes the last one)."""
        self.manifest["episodes"] = int(n)

    @property
    def frames(self) -> int:
        """Frames safely on disk, plus those buffered."""
        return sum(s["frames"] for s in self.manifest["shards"]) + len(self._buffer["step"])

    @property
    def episodes(self) -> int:
        """Episodes started so far (a resumed run continues the numbering)."""
        return int(self.manifest.get("episodes", 0))

    def new_episode(self) -> int:
        n = self.episodes
        self.manifest["episodes"] = n + 1
        return n

    def append(self, **frame: Any) -> None:
        """One frame. ``image``, ``wheel_speeds``, ``expert``, ``episode`` and ``step`` are
        required; the simulator's own fields are optional for data from elsewhere: ``state``
        (NaN), ``applied`` (the label itself), ``track`` (``""``) and ``seed`` (0)."""
        for k, default in OPTIONAL.items():
            if k not in frame:
                frame[k] = frame["expert"] if k == "applied" and "expert" in frame else default
        missing = set(FIELDS) - set(frame)
        if missing:
            raise ValueError(f"frame: missing fields {sorted(missing)}")
        unknown = set(frame) - set(FIELDS)
        if unknown:
            raise ValueError(f"frame: unknown fields {sorted(unknown)}; the fields are {', '.join(FIELDS)}")
        for k in FIELDS:
            self._buffer[k].append(frame[k])
        if len(self._buffer["step"]) >= self.shard_frames:
            self.flush()

    def flush(self) -> None:
        n = len(self._buffer["step"])
        if n == 0:
            _write_json_atomic(self.root / "manifest.json", self.manifest)
            return
        name = f"shard-{len(self.manifest['shards']):06d}"
        tmp = self.root / f".tmp-{name}"
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir()
        for k, dtype in FIELDS.items():
            np.save(tmp / f"{k}.npy", np.asarray(self._buffer[k], dtype=dtype))
        shutil.rmtree(self.root / name, ignore_errors=True)  # a stray of an uncommitted run
        os.replace(tmp, self.root / name)
        self.manifest["shards"].append({"name": name, "frames": n})
        _write_json_atomic(self.root / "manifest.json", self.manifest)
        self._buffer = {k: [] for k in FIELDS}

    def close(self) -> None:
        self.flush()


def _shard_problem(root: Path, shard: dict) -> str | None:
    """What is wrong with a shard on disk (missing, truncated, other lengths or types), or None."""
    for k, dtype in FIELDS.items():
        path = root / shard["name"] / f"{k}.npy"
        try:
            arr = np.load(path, mmap_mode="r")
        except (OSError, ValueError, EOFError) as e:
            return f"{path}: unreadable or truncated ({e})"
        if arr.ndim < 1 or len(arr) != shard["frames"] or arr.dtype != np.dtype(dtype):
            return f"{path}: {len(arr) if arr.ndim else 0} frames of {arr.dtype}, the manifest says {shard['frames']} of {np.dtype(dtype)}"
    return None


class DatasetReader:
    """Reads a dataset folder, memory-mapped. ``reader[i]`` is a dict of one frame's fields."""

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)
        manifest = _read_manifest(self.root) if self.root.is_dir() else None
        if manifest is None:
            raise DatasetError(f"{self.root}: no airl dataset here (no manifest.json)")
        self.manifest = manifest
        self.meta = manifest["meta"]
        self._shards = []
        for shard in manifest["shards"]:
            problem = _shard_problem(self.root, shard)
            if problem:
                raise DatasetError(f"{problem}; `airl collect` with the same settings re-collects it")
            self._shards.append({k: np.load(self.root / shard["name"] / f"{k}.npy", mmap_mode="r") for k in FIELDS})
        self._starts = np.cumsum([0] + [s["frames"] for s in manifest["shards"]])

    def __len__(self) -> int:
        return int(self._starts[-1])

    def __getitem__(self, i: int) -> dict[str, np.ndarray]:
        if not -len(self) <= i < len(self):
            raise IndexError(f"frame {i} of {len(self)}")
        i %= len(self)
        k = int(np.searchsorted(self._starts, i, side="right") - 1)
        j = i - int(self._starts[k])
        return {name: np.asarray(arr[j]) for name, arr in self._shards[k].items()}

    def field(self, name: str) -> np.ndarray:
        """One field over the whole dataset, concatenated (loads it)."""
        if name not in FIELDS:
            raise KeyError(f"no field {name!r}; fields are {sorted(FIELDS)}")
        return np.concatenate([s[name] for s in self._shards]) if self._shards else np.empty((0,), FIELDS[name])


def dataset_from_arrays(root: str | os.PathLike, images: Any, wheel_speeds: Any, commands: Any, episodes: Any = None,
                        meta: dict[str, Any] | None = None, shard_frames: int = 500) -> Path:
    """A new dataset from arrays of another simulator or a log, for ``airl train``: images
    uint8 (N, H, W, 3), the speed input (N, k): AutoRally's wheel speeds (N, 4) in rad/s (FL FR
    RL RR), or another car's k sensors (training takes k from the data), the commands that label
    them (N, 2) as [throttle, steering] in [-1, 1], and each frame's episode (N,) (default:
    one episode; training holds out the last). The simulator's own fields are left out
    (``OPTIONAL``). Every array is checked before anything is written."""
    images, wheel_speeds, commands = np.asarray(images), np.asarray(wheel_speeds, np.float32), np.asarray(commands, np.float32)
    n = len(images)
    if images.dtype != np.uint8 or images.ndim != 4 or images.shape[-1] != 3 or n == 0:
        raise ValueError(f"images: expected uint8 (N, H, W, 3) with N >= 1, got {images.dtype} {images.shape}")
    k = wheel_speeds.shape[1] if wheel_speeds.ndim == 2 and 1 <= wheel_speeds.shape[1] <= MAX_SPEED_INPUTS else "k"
    for name, arr, width in (("wheel_speeds", wheel_speeds, k), ("commands", commands, 2)):
        if arr.shape != (n, width) or not np.isfinite(arr).all():
            raise ValueError(f"{name}: expected finite numbers of shape ({n}, {width}){' with 1 <= k <= ' + str(MAX_SPEED_INPUTS) if width == 'k' else ''}, got {arr.shape}")
    if np.abs(commands).max() > 1.0:
        raise ValueError("commands: expected [throttle, steering] in [-1, 1]")
    episodes = np.zeros(n, np.int64) if episodes is None else np.asarray(episodes)
    if episodes.shape != (n,) or not np.issubdtype(episodes.dtype, np.integer) or (np.diff(episodes) < 0).any() or episodes.min() < 0:
        raise ValueError(f"episodes: expected ({n},) non-negative ints in order, got {episodes.dtype} {episodes.shape}")
    root = Path(root)
    if root.exists():
        raise DatasetError(f"{root}: exists; dataset_from_arrays writes a new dataset")
    writer = DatasetWriter(root, {"source": "arrays", **(meta or {})}, shard_frames=shard_frames)
    numbers: dict[int, int] = {}
    step = 0
    for i in range(n):
        e = int(episodes[i])
        if e not in numbers:
            numbers[e], step = writer.new_episode(), 0
        writer.append(image=images[i], wheel_speeds=wheel_speeds[i], expert=commands[i], episode=numbers[e], step=step)
        step += 1
    writer.close()
    return root

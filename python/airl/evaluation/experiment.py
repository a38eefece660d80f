"""The paper's experiment (``airl eval``): methods x tracks x directions x attempts.

Each run drives one episode from a start drawn from its seed until a crash or the lap cap,
and becomes one CSV row, appended (and flushed) as soon as it ends: an interrupted
evaluation loses only the runs in flight, and the same command resumes with the rest. Runs
are independent, so they go to a process pool, or to a Ray cluster with ``ray_address``.

Methods are ``airl``, ``acp``, ``e2e``, ``expert``, ``oracle`` (image-space MPPI on the
true costmap, privileged: the ceiling of any costmap predictor with this planner), and AIRL variants ``airl:LAYER:RULE`` for the
ablation (for example ``airl:conv4:adaptive``). Tracks are presets ``A``-``E`` or
``random:SEED``.

Parameters are fixed on Track A and then frozen: nothing here depends on the test track.
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

FIELDS = ["method", "track", "direction", "attempt", "seed", "distance", "progress", "laps", "crashed",
          "seconds", "mean_cross_track", "max_cross_track", "latency_p50_ms", "latency_p99_ms", "faults", "safe_stops"]


@dataclass(frozen=True)
class RunSpec:
    method: str
    track: str
    direction: str
    attempt: int
    seed: int
    laps: float
    threads: int = 1
    #: Overrides of the image-space planner's settings (``IMAGE_PLANNER``), as sorted items.
    planner: tuple = ()

    @property
    def key(self) -> tuple[str, str, str, int]:
        return (self.method, self.track, self.direction, int(self.attempt))


def parse_method(method: str) -> tuple[str, dict[str, str]]:
    parts = method.split(":")
    if parts[0] == "airl" and len(parts) in (1, 3):
        return "airl", ({"layer": parts[1], "binarize": parts[2]} if len(parts) == 3 else {})
    if parts[0] in ("acp", "e2e", "expert", "oracle") and len(parts) == 1:
        return parts[0], {}
    raise ValueError(f"unknown method {method!r}; use airl, airl:LAYER:RULE, acp, e2e, expert or oracle")


def make_track(name: str):
    from airl import Track

    if name.startswith("random:"):
        seed = name.split(":", 1)[1]
        if not seed.isdigit():
            raise ValueError(f"track {name!r}: expected random:SEED with an integer seed")
        return Track.random(int(seed))
    if name not in Track.presets():
        raise ValueError(f"unknown track {name!r}; choose from {', '.join(Track.presets())} or random:SEED")
    return Track.preset(name)


_CACHE: dict[Any, Any] = {}


def _controller(spec: RunSpec, track: Any, speed: float):
    """Controllers are built once per worker process and method (the network loads once)."""
    from airl.control import AcpController, AirlController, E2EController, ExpertController, OracleController
    from airl.control.controllers import airl_extractor, image_mppi, image_mppi_config, planner_settings

    kind, opts = parse_method(spec.method)
    planner = dict(spec.planner)
    if kind == "expert":  # the map expert depends on the track
        return ExpertController(track, desired_speed=speed, seed=spec.seed)
    if kind == "oracle":  # renders the true costmap of this track
        config = image_mppi_config(spec.seed, planner_settings(kind, planner), num_threads=spec.threads)
        return OracleController(track, config, desired_speed=speed, planner=planner)
    key = (spec.method, speed, spec.threads, spec.planner)
    if key not in _CACHE:
        if kind == "e2e":
            _CACHE[key] = E2EController()
        elif kind == "acp":
            _CACHE[key] = AcpController()
        else:
            config = image_mppi_config(0, planner_settings(kind, planner), num_threads=spec.threads)
            # Simulated time does not wait for the costmap: no budget, so results do not
            # depend on the machine's load. The latency is measured and reported apart.
            _CACHE[key] = AirlController(airl_extractor(**opts), config, costmap_budget_ms=1e9, desired_speed=speed, planner=planner)
    controller = _CACHE[key]
    if kind in ("airl", "acp"):  # MPPI's noise follows the run's seed
        controller.mppi = image_mppi(controller.camera, speed, spec.seed, planner=planner_settings(kind, planner), num_threads=spec.threads)
    return controller


def run_one(spec: RunSpec) -> dict:
    """One episode of one method; the row of the CSV."""
    import torch

    from airl.control import drive
    from airl.sim import TrackEnv, desired_speed

    torch.set_num_threads(1)
    track = make_track(spec.track)
    speed = desired_speed(spec.track)
    env = TrackEnv(track, direction=spec.direction)
    controller = _controller(spec, track, speed)
    max_seconds = spec.laps * track.length / speed * 1.6 + 10.0
    r = drive(env, controller, laps=spec.laps, max_seconds=max_seconds, seed=spec.seed)
    return {
        "method": spec.method, "track": spec.track, "direction": spec.direction, "attempt": spec.attempt, "seed": spec.seed,
        "distance": round(r["distance"], 3), "progress": round(r["progress"], 3), "laps": r["laps"], "crashed": int(r["crashed"]),
        "seconds": round(r["seconds"], 2), "mean_cross_track": round(r["mean_cross_track"], 4), "max_cross_track": round(r["max_cross_track"], 4),
        "latency_p50_ms": round(r["latency_ms"]["total"]["p50"], 3), "latency_p99_ms": round(r["latency_ms"]["total"]["p99"], 3),
        "faults": r["faults"], "safe_stops": r["safe_stops"],
    }


def parse_planner(items: Sequence[str]) -> dict:
    """``["footprint=0", "target_ess=200"]`` -> overrides of ``IMAGE_PLANNER``, typed as its
    values; an unknown key or a bad value is a ValueError."""
    from airl.control.controllers import IMAGE_PLANNER

    out: dict = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or key not in IMAGE_PLANNER:
            raise ValueError(f"planner setting {item!r}: expected KEY=VALUE with KEY one of {', '.join(IMAGE_PLANNER)}")
        kind = type(IMAGE_PLANNER[key])
        try:
            if kind is bool:
                if value.lower() not in ("0", "1", "true", "false"):
                    raise ValueError(value)
                out[key] = value.lower() in ("1", "true")
            else:
                out[key] = kind(value)
        except ValueError:
            raise ValueError(f"planner setting {item!r}: {value!r} is not a {kind.__name__}") from None
    return out


def plan(methods: Sequence[str], tracks: Sequence[str], directions: Sequence[str], attempts: int, laps: float, seed: int = 0, threads: int = 1,
         planner: dict | None = None) -> list[RunSpec]:
    for m in methods:
        parse_method(m)
    for t in tracks:
        make_track(t)
    for d in directions:
        if d not in ("ccw", "cw"):
            raise ValueError(f"direction {d!r}: expected ccw or cw")
    if attempts < 1 or laps <= 0:
        raise ValueError("attempts must be >= 1 and laps > 0")
    # The same start seeds for every method: the methods meet the same starts. Attempts are
    # the outer loop, so a sweep stopped early leaves every cell with about as many runs.
    overrides = tuple(sorted((planner or {}).items()))
    return [RunSpec(m, t, d, a, seed * 100_000 + a * 10 + (d == "cw"), laps, threads, overrides)
            for a in range(attempts) for t in tracks for d in directions for m in methods]


def read_rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if rows and list(rows[0]) != FIELDS:
        raise ValueError(f"{path}: a CSV with other columns; use a new --out folder")
    for r in rows:
        for k in ("distance", "progress", "seconds", "mean_cross_track", "max_cross_track", "latency_p50_ms", "latency_p99_ms"):
            r[k] = float(r[k])
        for k in ("attempt", "seed", "laps", "crashed", "faults", "safe_stops"):
            r[k] = int(r[k])
    return rows


def evaluate(specs: Sequence[RunSpec], out: str | os.PathLike, workers: int = 0, ray_address: str | None = None, progress: bool = True) -> list[dict]:
    """Runs the specs not yet in ``out/runs.csv``, appending each as it finishes; then writes
    the table and the figures. Returns every row."""
    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "runs.csv"
    done = {(r["method"], r["track"], r["direction"], r["attempt"]) for r in read_rows(path)}
    todo = [s for s in specs if s.key not in done]
    new_file = not path.exists() or path.stat().st_size == 0
    with open(path, "a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS)
        if new_file:
            writer.writeheader()

        def record(row: dict) -> None:
            writer.writerow(row)
            f.flush()
            os.fsync(f.fileno())

        bar = tqdm(total=len(specs), initial=len(specs) - len(todo), unit="run", desc="eval", disable=not progress)
        try:
            for row in _execute(todo, workers, ray_address):
                record(row)
                bar.update(1)
                bar.set_postfix_str(f"{row['method']} {row['track']} {row['distance']:.0f} m")
        finally:
            bar.close()
    rows = read_rows(path)
    keys = {s.key for s in specs}
    rows = [r for r in rows if (r["method"], r["track"], r["direction"], r["attempt"]) in keys]
    from airl.evaluation.report import write_report

    write_report(rows, out)
    return rows


def _execute(todo: Sequence[RunSpec], workers: int, ray_address: str | None) -> Iterable[dict]:
    if not todo:
        return
    if ray_address:
        import ray

        ray.init(address=None if ray_address == "local" else ray_address, ignore_reinit_error=True, log_to_driver=False)
        remote = ray.remote(run_one)
        pending = [remote.remote(s) for s in todo]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            yield ray.get(ready[0])
        return
    workers = workers or os.cpu_count() or 1
    if workers == 1:
        for s in todo:
            yield run_one(s)
        return
    import multiprocessing

    # Leaving the block (an error, Ctrl-C, SIGTERM through the CLI) terminates the workers,
    # so no run goes on computing after the sweep has stopped.
    with multiprocessing.get_context("spawn").Pool(workers) as pool:
        yield from pool.imap_unordered(run_one, todo)


def write_config(out: Path, config: dict) -> None:
    """Refuses to resume into a folder made with other settings."""
    path = out / "eval.json"
    if path.exists():
        old = json.loads(path.read_text())
        # More attempts, methods or tracks extend an evaluation (the runs already written
        # stay valid); anything else must match.
        def extends(k: str, v: Any) -> bool:
            if k == "attempts":
                return v >= old.get(k, 0)
            return k in ("methods", "tracks") and set(old.get(k, [])) <= set(v)

        diff = {k: (old.get(k), v) for k, v in config.items() if old.get(k) != v and not extends(k, v)}
        if diff:
            raise ValueError(f"{out}: holds an evaluation with other settings {diff} (was, now); use a new --out folder")
        path.write_text(json.dumps(config, indent=1))
    else:
        out.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(config, indent=1))



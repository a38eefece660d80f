"""The paper's experiment (``airl eval``): methods x tracks x directions x attempts.

Each run drives one episode from a start drawn from its seed until a crash or the lap cap,
and becomes one CSV row, appended (and flushed) as soon as it ends: an interrupted
evaluation loses only the runs in flight, and the same command resumes with the rest. Runs
are independent, so they go to a process pool, or to a Ray cluster with ``ray_address``.

Methods are the registry's (``airl.control.methods.METHODS``): ``airl``, ``acp``, ``e2e``,
``expert``, ``oracle`` (image-space MPPI on the true costmap, privileged: the ceiling of any
costmap predictor with this planner), and AIRL variants ``airl:LAYER:RULE`` for the ablation
(for example ``airl:conv4:adaptive``). Tracks are names ``Track.named`` knows: presets
``A``-``E`` or ``random:SEED``.

Parameters are frozen (``airl.settings``): nothing here depends on the test track.
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

FIELDS = ["method", "track", "shift", "direction", "attempt", "seed", "distance", "progress", "laps", "crashed",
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
    #: Overrides of the image-space planner's settings (``airl eval --set``:
    #: ``airl.settings.setting_names``), as sorted items.
    planner: tuple = ()
    #: The look's shift (``TrackEnv(shift=)``): 0 is the track's own look.
    shift: int = 0
    #: The directions of the shift (``TrackEnv(shift_seed=)``): 0 is the test's, the
    #: validation suite has its own (``airl.splits``).
    shift_seed: int = 0

    @property
    def key(self) -> tuple[str, str, int, str, int]:
        return (self.method, self.track, int(self.shift), self.direction, int(self.attempt))


def row_key(row: dict) -> tuple[str, str, int, str, int]:
    """A CSV row's run, as ``RunSpec.key`` names it."""
    return (row["method"], row["track"], int(row["shift"]), row["direction"], int(row["attempt"]))


_CACHE: dict[Any, Any] = {}


def _controller(spec: RunSpec, track: Any, speed: float):
    """A method's controller from the registry, seeded with the run's seed. Controllers that
    do not read the track are built once per worker process (the networks load once)."""
    from airl.control.methods import make_controller, parse_method

    method, _ = parse_method(spec.method)
    # Simulated time does not wait for the costmap: no budget, so results do not depend on
    # the machine's load. The latency is measured and reported apart.
    kwargs = ({"settings": dict(spec.planner), "num_threads": spec.threads, "costmap_budget_ms": None}
              if method.image_space else {})
    if method.needs_track:
        return make_controller(spec.method, track=track, desired_speed=speed, seed=spec.seed, **kwargs)
    key = (spec.method, speed, spec.threads, spec.planner)
    if key not in _CACHE:
        _CACHE[key] = make_controller(spec.method, desired_speed=speed, seed=spec.seed, **kwargs)
    controller = _CACHE[key]
    controller.reset(seed=spec.seed)
    return controller


def run_one(spec: RunSpec, record: str | Path | None = None, observers: Callable[[Any], Sequence[Any]] | None = None) -> dict:
    """One episode of one method; the row of the CSV. ``record``: also a Rerun recording.
    ``observers(env)``, called once the run's env is made, gives ``drive``'s observers."""
    import torch

    from airl import Track
    from airl.control import drive
    from airl.sim import TrackEnv

    torch.set_num_threads(1)
    track = Track.named(spec.track)
    speed = track.desired_speed
    env = TrackEnv(track, direction=spec.direction, shift=spec.shift, shift_seed=spec.shift_seed)
    controller = _controller(spec, track, speed)
    max_seconds = spec.laps * track.length / speed * 1.6 + 10.0
    r = drive(env, controller, laps=spec.laps, max_seconds=max_seconds, seed=spec.seed, record=record,
              observers=observers(env) if observers else ())
    return {
        "method": spec.method, "track": spec.track, "shift": spec.shift, "direction": spec.direction, "attempt": spec.attempt, "seed": spec.seed,
        "distance": round(r["distance"], 3), "progress": round(r["progress"], 3), "laps": r["laps"], "crashed": int(r["crashed"]),
        "seconds": round(r["seconds"], 2), "mean_cross_track": round(r["mean_cross_track"], 4), "max_cross_track": round(r["max_cross_track"], 4),
        "latency_p50_ms": round(r["latency_ms"]["total"]["p50"], 3), "latency_p99_ms": round(r["latency_ms"]["total"]["p99"], 3),
        "faults": r["faults"], "safe_stops": r["safe_stops"],
    }


def plan(methods: Sequence[str], tracks: Sequence[str], directions: Sequence[str], attempts: int, laps: float, seed: int = 0, threads: int = 1,
         planner: dict | None = None, shifts: Sequence[int] = (0,), shift_seed: int = 0) -> list[RunSpec]:
    from airl import Appearance, Track
    from airl.control.methods import parse_method

    for m in methods:
        parse_method(m)
    for t in tracks:
        Track.named(t)
    for d in directions:
        if d not in ("ccw", "cw"):
            raise ValueError(f"direction {d!r}: expected ccw or cw")
    if attempts < 1 or laps <= 0:
        raise ValueError("attempts must be >= 1 and laps > 0")
    from airl import _check

    shifts = [_check.integer(k, "shift", 0, Appearance.MAX_SHIFT) for k in shifts]
    shift_seed = _check.integer(shift_seed, "shift_seed", 0, 2**64 - 1)
    if not shifts:
        raise ValueError("shift: expected at least one shift")
    # The same start seeds for every method: the methods meet the same starts. Attempts are
    # the outer loop, so a sweep stopped early leaves every cell with about as many runs.
    # Sorted items, lists as tuples: the spec is hashable (the controller cache's key).
    overrides = tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in (planner or {}).items()))
    # The starts do not depend on the shift either: every rung of the ladder meets them.
    return [RunSpec(m, t, d, a, seed * 100_000 + a * 10 + (d == "cw"), laps, threads, overrides, k, shift_seed)
            for a in range(attempts) for t in tracks for k in shifts for d in directions for m in methods]


def _drop_torn_row(path: Path) -> None:
    """A kill while a row was being written leaves it without its newline: cut it, so the
    resumed sweep runs it again instead of reading half a row."""
    if not path.exists() or path.stat().st_size == 0:
        return
    data = path.read_bytes()
    if not data.endswith(b"\n"):
        with open(path, "r+b") as f:
            f.truncate(data.rfind(b"\n") + 1)


def _upgrade_header(path: Path) -> None:
    """An evaluation written before the shift ladder gets the shift column (0), atomically."""
    if not path.exists() or path.stat().st_size == 0:
        return
    with open(path, newline="") as f:
        header = next(csv.reader(f), [])
    if header == FIELDS:
        return
    rows = read_rows(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def read_rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    old = [f for f in FIELDS if f != "shift"]  # written before the shift ladder: all at shift 0
    if rows and list(rows[0]) == old:
        for r in rows:
            r["shift"] = 0
    elif rows and list(rows[0]) != FIELDS:
        raise ValueError(f"{path}: a CSV with other columns; use a new --out folder")
    for i, r in enumerate(rows):
        try:
            for k in ("distance", "progress", "seconds", "mean_cross_track", "max_cross_track", "latency_p50_ms", "latency_p99_ms"):
                r[k] = float(r[k])
            for k in ("shift", "attempt", "seed", "laps", "crashed", "faults", "safe_stops"):
                r[k] = int(r[k])
        except (TypeError, ValueError):
            raise ValueError(f"{path}: row {i + 2} is damaged ({str(r)[:120]}); delete that line and run the same command again") from None
    return rows


def evaluate(specs: Sequence[RunSpec], out: str | os.PathLike, workers: int = 0, ray_address: str | None = None, progress: bool = True) -> list[dict]:
    """Runs the specs not yet in ``out/runs.csv``, appending each as it finishes; then writes
    the table and the figures. Returns every row."""
    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "runs.csv"
    _drop_torn_row(path)
    _upgrade_header(path)
    done = {row_key(r) for r in read_rows(path)}
    todo = longest_first([s for s in specs if s.key not in done])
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
    rows = [r for r in rows if (r["method"], r["track"], r["shift"], r["direction"], r["attempt"]) in keys]
    from airl.evaluation.report import write_report

    write_report(rows, out)
    return rows


def longest_first(specs: Sequence[RunSpec]) -> list[RunSpec]:
    """The specs in the order the pool runs them: attempt by attempt as planned (a sweep stopped
    early leaves every cell with about as many runs), and within an attempt the longest
    possible run first (laps times the track's length over its speed), so no core waits
    idle on a long run started last. A run's row does not depend on the order."""
    from airl import Track

    seconds: dict[str, float] = {}
    for s in specs:
        if s.track not in seconds:
            t = Track.named(s.track)
            seconds[s.track] = t.length / t.desired_speed
    return sorted(specs, key=lambda s: (s.attempt, -s.laps * seconds[s.track]))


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
    # Leaving the block (an error, Ctrl-C, SIGTERM through the CLI) terminates the workers,
    # so no run goes on computing after the sweep has stopped.
    with _pool(workers) as pool:
        yield from pool.imap_unordered(run_one, todo)


def _pool(workers: int):
    """The sweep's worker processes, each with a share of the cores for its rayon pool (the
    renderer's): rayon's default of every core per worker oversubscribes the machine. A
    ``RAYON_NUM_THREADS`` set by the caller stands. Thread counts never change a run."""
    import multiprocessing

    threads = max(1, (os.cpu_count() or 1) // workers)
    return multiprocessing.get_context("spawn").Pool(workers, initializer=_worker_threads, initargs=(threads,))


def _worker_threads(threads: int) -> None:
    os.environ.setdefault("RAYON_NUM_THREADS", str(threads))


#: The keys of ``eval.json`` on which an evaluation may differ from the one in its folder:
#: the attempts, and lists of cells.
_WIDENS = ("attempts", "methods", "tracks", "shifts")
_CELL_LISTS = _WIDENS[1:]


def write_config(out: Path, config: dict) -> None:
    """Refuses to resume into a folder made with other settings."""
    path = out / "eval.json"
    if path.exists():
        try:
            old = json.loads(path.read_bytes().decode("utf-8"))
        except (ValueError, RecursionError) as e:
            raise ValueError(f"{path}: damaged ({type(e).__name__}); use a new --out folder or restore it") from None
        if not isinstance(old, dict):
            raise ValueError(f"{path}: damaged (not a JSON object); use a new --out folder or restore it")
        # Other attempts, methods, tracks or shifts extend or narrow an evaluation (a run is a
        # function of its cell, attempt and the settings, so the runs already written stay
        # valid, and the table is of the runs asked for); anything else must match. The file
        # keeps the union, so a figure's earlier, narrower step runs again on resuming after
        # a later step has extended the folder.
        was, now = {"shifts": [0], **old}, {"shifts": [0], **config}
        if isinstance(was.get("planner"), dict):  # written before the settings were renamed: the same settings
            from airl.settings import canonical

            was["planner"] = canonical(was["planner"], warn=False)
        if isinstance(was.get("attempts", 0), bool) or not isinstance(was.get("attempts", 0), int) \
                or any(not isinstance(was.get(k, []), list) for k in _CELL_LISTS):
            raise ValueError(f"{path}: damaged (attempts, methods, tracks or shifts of the wrong type); use a new --out folder or restore it")
        diff = {k: (was.get(k), now.get(k)) for k in {*was, *now} if was.get(k) != now.get(k) and k not in _WIDENS}
        if diff:
            raise ValueError(f"{out}: holds an evaluation with other settings {diff} (was, now); use a new --out folder")
        merged = {**now, "attempts": max(now["attempts"], was.get("attempts", 0)),
                  **{k: [*was.get(k, []), *(x for x in now[k] if x not in was.get(k, []))] for k in _CELL_LISTS}}
        if merged["shifts"] == [0]:
            del merged["shifts"]  # as the CLI writes it
        path.write_text(json.dumps(merged, indent=1))
    else:
        out.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(config, indent=1))




def record_failures(specs: Sequence[RunSpec], rows: Sequence[dict], out: str | os.PathLike, progress: bool = True) -> list[Path]:
    """Re-drives every crashed run with a Rerun recording (``airl eval --record-failures``):
    a run is a function of its seed, so the recording is the run in the table (checked: the
    re-driven distance must equal the row's). Returns the ``.rrd`` paths."""
    from tqdm import tqdm

    out = Path(out)
    by_key = {s.key: s for s in specs}
    crashed = [r for r in rows if r["crashed"] and row_key(r) in by_key]
    paths = []
    for r in tqdm(crashed, desc="recording failures", unit="run", disable=not progress):
        spec = by_key[row_key(r)]
        name = f"{spec.method.replace(':', '-')}_{spec.track.replace(':', '-')}_s{spec.shift}_{spec.direction}_{spec.attempt}.rrd"
        again = run_one(spec, record=out / name)
        if abs(again["distance"] - float(r["distance"])) > 1e-3:
            raise RuntimeError(f"{name}: the re-driven run went {again['distance']} m, the table says {r['distance']} m; "
                               "was the evaluation made by other code?")
        paths.append(out / name)
    return paths

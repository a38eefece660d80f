"""What the bench scripts share: a table printed, and written where ``--markdown`` asks."""

from __future__ import annotations

import platform
from pathlib import Path


def cpu() -> str:
    """The CPU's model name and core count, for a table's header."""
    try:
        names = [line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")]
        return f"{names[0]}, {len(names)} cores"
    except (OSError, IndexError):
        return platform.machine()


def emit(text: str, markdown: str | None) -> int:
    """Prints ``text`` and writes it to ``markdown`` if given; returns the exit status 0."""
    print(text, end="")
    if markdown:
        Path(markdown).write_text(text)
    return 0


def command_table(script: str, argv: list[str], lines: list[str], markdown: str | None, folder: str = "benches") -> int:
    """The table's lines under the command that made them (``python FOLDER/SCRIPT ARGV``),
    printed and written to ``markdown`` if given."""
    return emit(f"`python {folder}/{script} {' '.join(argv)}`\n\n" + "\n".join(lines) + "\n", markdown)


def corridor_costmap(cam):
    """The 2 m corridor of benches/mppi.rs as an image costmap of ``cam``: cost where the
    ground is more than 1 m to either side, and where the camera sees no ground."""
    import numpy as np

    px = np.stack(np.meshgrid(np.arange(cam.width) + 0.5, np.arange(cam.height) + 0.5), -1).reshape(-1, 2)
    ground, ok = cam.ground_points(px)
    return (ok & (np.abs(ground[:, 1]) > 1.0)).astype(np.float32).reshape(cam.height, cam.width)


def turns_parser(doc: str, pairs: int):
    """The arguments of a bench that times commands in turns: ``--pairs``, ``--threads``
    (MPPI's, default 2) and ``--markdown``."""
    import argparse

    p = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    p.add_argument("--pairs", type=int, default=pairs)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--markdown")
    return p


def corridor_problem():
    """The image-space problem of benches/mppi.rs: the default camera, its corridor costmap
    and the state (at rest in the image's frame, 5 m/s forward)."""
    import numpy as np
    from airl import Camera

    cam = Camera()
    return cam, corridor_costmap(cam), np.array([0.0, 0.0, 0.0, 0.0, 5.0, 0.0, 0.0])


def commands_in_turns(a, b, state, costmap, pairs: int, warmup: int = 20) -> tuple[list[float], list[float]]:
    """Two controllers' ``command`` times (ms), alternated pair by pair (and the order within a
    pair alternated too), so that the machine's drift falls on both alike."""
    import time

    for _ in range(warmup):
        a.command(state, costmap)
        b.command(state, costmap)
    ta: list[float] = []
    tb: list[float] = []
    for i in range(pairs):
        for m, out in ((a, ta), (b, tb)) if i % 2 == 0 else ((b, tb), (a, ta)):
            t0 = time.perf_counter_ns()
            m.command(state, costmap)
            out.append((time.perf_counter_ns() - t0) / 1e6)
    return ta, tb


def add_builds(ap) -> None:
    """The two positional builds of a bench that runs them in turns: what goes on PYTHONPATH
    for each (a folder holding airl with its compiled _core)."""
    ap.add_argument("before", help="PYTHONPATH of the starting commit's build (a folder holding airl with its _core)")
    ap.add_argument("after", help="PYTHONPATH of the change's build")


def builds(ap, args) -> tuple[Path, Path]:
    """``add_builds``'s folders, resolved, each checked to hold a built airl."""
    out = Path(args.before).resolve(), Path(args.after).resolve()
    for name, d in zip(("before", "after"), out):
        if not list((d / "airl").glob("_core*.so")):
            ap.error(f"{name}: {d}/airl holds no airl package with a built _core extension")
    return out


def weave_frames(tracks, per_track: int, every: int = 4):
    """Camera frames (N, H, W, 3) of each track in its own look, ``per_track`` each, one every
    ``every`` steps of a gentle weave at half throttle (the k-th track reset with seed k)."""
    import numpy as np

    from airl import Track
    from airl.sim import TrackEnv

    out = []
    for k, name in enumerate(tracks):
        env = TrackEnv(Track.named(name))
        obs, _ = env.reset(seed=k)
        for i in range(every * per_track):
            obs, *_ = env.step(np.array([0.5, 0.1 * np.sin(i / 5)]))
            if i % every == 0:
                out.append(obs["image"])
    return np.stack(out)

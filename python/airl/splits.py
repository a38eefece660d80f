"""The split of tracks, looks and starts into training, validation and test: one place.

- **Training**: what datasets may be collected on. The paper's protocol is track A alone;
  training across looks may also use random tracks ``random:1000`` to ``random:1999`` and
  look shifts drawn with shift seeds from 1000 on.
- **Validation**: what every setting and network is chosen on. Unseen random tracks with their
  own looks, at look shifts 0 and 2 on shift seed 1, both directions, from the tuning starts
  (``settings.TUNING_SEED``). A cell is a (track, shift, direction); a track where the oracle
  did not finish every run was dropped before any method was scored on it (``VALIDATION_DROPPED``,
  with its record).
- **Designed validation** (``DESIGNED``): validation-only preset tracks drawn the way the test
  tracks are (an oval with tube borders, a rutted dirt course, a narrow tarmac lane, another
  simulator's palette), since the random suite ranked two networks the wrong way round on
  the test's designed looks (docs/research/looks.md). None shares a geometry or a look with
  a test track, and the oracle finishes every run of them (``docs/results/designed_oracle.md``).
- **Test**: what is reported, never tuned on: the presets A-E, ``random:7`` and the tracks the
  report already uses (``random:8``, ``random:9``), at shift seed 0 (the ladder's), from the
  experiment's starts (``settings.EXPERIMENT_SEED``).

A is both the training track and a test track, as in the paper (it is reported, never tuned
on); no other track, and no start seed, is in two sets. ``tests/test_splits.py`` checks it.
Torch-free.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Sequence

import numpy as np

from airl.settings import EXPERIMENT_SEED, TUNING_SEED

#: The random tracks and shift seeds training data may use.
TRAINING_RANDOM_SEEDS = range(1000, 2000)
TRAINING_SHIFT_SEEDS = range(1000, 2**32)
TRAINING_TRACKS = ("A",)

#: The look shifts training data may draw (the ladder's range, ``airl eval --shift 0 ... 4``).
TRAINING_SHIFTS = range(0, 5)


@dataclass(frozen=True)
class Look:
    """What one episode is driven on and how it looks: ``TrackEnv(track, shift=, shift_seed=)``."""

    track: str
    shift: int = 0
    shift_seed: int = 0


@dataclass(frozen=True)
class TrainingLooks:
    """The training distribution of looks (``airl collect --looks across``): each episode draws
    track A with probability ``a_share``, else a random training track (``random:1000`` to
    ``random:1999``, each with its own look), and a shift of that look, uniform over
    ``TRAINING_SHIFTS``, on a shift seed from 1000 on. The draw is a function of (seed, episode)
    alone, so a resumed collection draws the same looks; ``tests/test_splits.py`` checks every
    draw stays in the training split."""

    a_share: float = 0.25

    def __post_init__(self) -> None:
        if isinstance(self.a_share, bool) or not isinstance(self.a_share, (int, float)) or not 0.0 <= self.a_share <= 1.0:
            raise ValueError(f"a_share: expected a share in [0, 1], got {self.a_share!r}")

    def draw(self, seed: int, episode: int) -> Look:
        rng = np.random.default_rng([0x1004, seed, episode])
        track = "A" if rng.random() < self.a_share else f"random:{int(rng.integers(TRAINING_RANDOM_SEEDS.start, TRAINING_RANDOM_SEEDS.stop))}"
        shift = int(rng.integers(TRAINING_SHIFTS.start, TRAINING_SHIFTS.stop))
        shift_seed = int(rng.integers(TRAINING_SHIFT_SEEDS.start, 2**31)) if shift else 0
        return Look(track, shift, shift_seed)

    def meta(self) -> dict:
        return {"name": "across", **asdict(self), "random_tracks": [TRAINING_RANDOM_SEEDS.start, TRAINING_RANDOM_SEEDS.stop - 1],
                "shifts": [TRAINING_SHIFTS.start, TRAINING_SHIFTS.stop - 1], "shift_seeds_from": TRAINING_SHIFT_SEEDS.start}


def is_training_look(look: Look) -> bool:
    """Whether a look is one training data may use (a shift of 0 needs no seed)."""
    return (is_training_track(look.track) and look.shift in TRAINING_SHIFTS
            and (look.shift == 0 or look.shift_seed in TRAINING_SHIFT_SEEDS))


#: Candidate validation tracks, fixed before any run; the suite is these less the dropped.
VALIDATION_CANDIDATES = tuple(f"random:{s}" for s in range(200, 210))
#: Candidates where the oracle (the planner on the true costmap, today's settings) did not
#: finish every run: ``docs/results/validation_oracle.md``.
VALIDATION_DROPPED: tuple[str, ...] = ()


@dataclass(frozen=True)
class Suite:
    """A named set of evaluation cells: ``airl eval --suite NAME``."""

    name: str
    summary: str
    tracks: tuple[str, ...]
    shifts: tuple[int, ...]
    shift_seed: int
    #: The base seed of the starts (``airl eval --seed``).
    seed: int
    directions: tuple[str, ...] = ("ccw", "cw")
    attempts: int = 2


VALIDATION = Suite(
    "validation",
    "unseen random tracks with their own looks, shifts 0 and 2 on shift seed 1, tuning starts: what settings and networks are chosen on",
    tuple(t for t in VALIDATION_CANDIDATES if t not in VALIDATION_DROPPED), (0, 2), 1, TUNING_SEED)
#: The validation's designed tracks (``rust/world/presets.rs``), fixed before any run.
DESIGNED_TRACKS = ("val-oval", "val-ruts", "val-lane", "val-sim")
DESIGNED = Suite(
    "designed",
    "validation's designed tracks (an oval with tube borders, rutted dirt, a narrow tarmac lane, another simulator's palette), "
    "shift 0, tuning starts: what settings and networks are chosen on, beside the random validation suite",
    DESIGNED_TRACKS, (0,), 1, TUNING_SEED, attempts=5)
TEST = Suite(
    "test",
    "the presets A-E and random:7, shift 0 (the ladder's shift seed 0), the experiment's starts: what is reported",
    ("A", "B", "C", "D", "E", "random:7"), (0,), 0, EXPERIMENT_SEED, attempts=20)
#: Test tracks beyond the suite that the report uses (the oracle on more random tracks).
TEST_EXTRA = ("random:8", "random:9")

SUITES = {s.name: s for s in (VALIDATION, DESIGNED, TEST)}


def suite(name: str) -> Suite:
    """The suite called ``name``; another name is a ValueError listing them."""
    if name not in SUITES:
        raise ValueError(f"suite {name!r}: expected one of {', '.join(SUITES)}")
    return SUITES[name]


def random_seed(track: str) -> int | None:
    """The seed of ``random:SEED``, or None for a preset."""
    return int(track.split(":", 1)[1]) if track.startswith("random:") else None


def is_training_track(track: str) -> bool:
    seed = random_seed(track)
    return track in TRAINING_TRACKS or (seed is not None and seed in TRAINING_RANDOM_SEEDS)


def suite_score(rows: Sequence[dict], method: str) -> dict:
    """A method's suite score, for one-lap runs: the share of runs that finished their lap per
    cell (track, shift, direction), each cell weighed equally; with the cells' count, the
    runs' and the mean cross-track error (m) over the runs."""
    cells: dict[tuple, list[float]] = {}
    cross = []
    for r in rows:
        if r["method"] == method:
            cells.setdefault((r["track"], int(r["shift"]), r["direction"]), []).append(float(int(r["laps"]) >= 1))
            cross.append(float(r["mean_cross_track"]))
    if not cells:
        raise ValueError(f"suite_score: no runs of {method!r}")
    shares = [sum(v) / len(v) for v in cells.values()]
    return {"method": method, "score": sum(shares) / len(shares), "cells": len(cells), "runs": len(cross),
            "mean_cross_track": sum(cross) / len(cross)}

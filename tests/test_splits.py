"""The split of tracks, looks and starts: training, validation and test never overlap."""

import pytest

from airl import Track
from airl.settings import EXPERIMENT_SEED, TUNING_SEED
from airl.splits import (DESIGNED, DESIGNED_TRACKS, TEST, TEST_EXTRA, TRAINING_RANDOM_SEEDS, TRAINING_SHIFT_SEEDS, TRAINING_TRACKS, VALIDATION,
                         VALIDATION_CANDIDATES, VALIDATION_DROPPED, Look, TrainingLooks,
                         is_training_look, is_training_track, random_seed, suite, suite_score)


def test_the_three_sets_never_overlap():
    test = set(TEST.tracks) | set(TEST_EXTRA)
    validation = set(VALIDATION.tracks)
    assert not validation & test and not validation & set(TRAINING_TRACKS)
    assert not any(is_training_track(t) for t in validation)
    # A is the paper's training track and is reported, as in the paper: the one shared track.
    assert {t for t in test if is_training_track(t)} == {"A"}
    assert set(TRAINING_TRACKS) == {"A"}
    # Looks: the test's shift seed and the validation's are not training's.
    assert TEST.shift_seed != VALIDATION.shift_seed
    assert TEST.shift_seed not in TRAINING_SHIFT_SEEDS and VALIDATION.shift_seed not in TRAINING_SHIFT_SEEDS
    # Starts: the suites' base seeds differ.
    assert (TEST.seed, VALIDATION.seed) == (EXPERIMENT_SEED, TUNING_SEED) and EXPERIMENT_SEED != TUNING_SEED
    # Random tracks the report or the tuning cells use are in no training set.
    for t in test | {"random:100", "random:101"}:
        assert random_seed(t) is None or random_seed(t) not in TRAINING_RANDOM_SEEDS


def test_the_validation_suite_is_shaped_like_the_test():
    assert len(VALIDATION.tracks) >= 8
    assert set(VALIDATION.tracks) == set(VALIDATION_CANDIDATES) - set(VALIDATION_DROPPED)
    assert VALIDATION.shifts == (0, 2) and VALIDATION.directions == ("ccw", "cw")
    assert "A" not in VALIDATION.tracks
    for t in VALIDATION.tracks:
        Track.named(t)  # each is a track


def test_suites_by_name_and_their_score():
    assert suite("validation") is VALIDATION
    assert suite("designed") is DESIGNED
    with pytest.raises(ValueError, match="expected one of validation, designed, test"):
        suite("train")
    rows = [{"method": "m", "track": "t1", "shift": 0, "direction": "ccw", "laps": 1, "mean_cross_track": 0.2},
            {"method": "m", "track": "t1", "shift": 0, "direction": "ccw", "laps": 0, "mean_cross_track": 0.4},
            {"method": "m", "track": "t2", "shift": 2, "direction": "cw", "laps": 1, "mean_cross_track": 0.3},
            {"method": "other", "track": "t2", "shift": 2, "direction": "cw", "laps": 0, "mean_cross_track": 0.3}]
    # Cells weigh equally: (0.5 + 1) / 2, not 2 of 3 runs.
    assert suite_score(rows, "m") == {"method": "m", "score": 0.75, "cells": 2, "runs": 3, "mean_cross_track": pytest.approx(0.3)}
    with pytest.raises(ValueError, match="no runs"):
        suite_score(rows, "absent")


def test_the_training_looks_stay_in_the_training_split():
    looks = TrainingLooks()
    drawn = [looks.draw(seed, e) for seed in (0, 1) for e in range(400)]
    assert all(is_training_look(lk) for lk in drawn)
    assert drawn[:5] == [looks.draw(0, e) for e in range(5)]  # a function of (seed, episode) alone
    for bad in (-0.1, 1.5, "half", True, float("nan")):
        with pytest.raises(ValueError, match="a_share"):
            TrainingLooks(a_share=bad)
    share_a = sum(lk.track == "A" for lk in drawn) / len(drawn)
    assert abs(share_a - looks.a_share) < 0.06
    assert {lk.shift for lk in drawn} == set(range(5))
    # No validation or test look is a training look.
    for t in VALIDATION.tracks + TEST.tracks + TEST_EXTRA:
        for shift in (0, 2):
            for shift_seed in (TEST.shift_seed, VALIDATION.shift_seed):
                lk = Look(t, shift, shift_seed)
                assert not is_training_look(lk) or (t == "A" and shift == 0)


def _centre(track, n=400):
    """The centre line at n points evenly spaced in arc length, from its start."""
    import numpy as np

    c, s = np.asarray(track.centre), np.asarray(track.arc_length)
    at = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(at, s, c[:, 0]), np.interp(at, s, c[:, 1])], 1)


def test_the_designed_validation_tracks_share_no_geometry_or_look_with_a_test_track():
    import numpy as np

    test = [*TEST.tracks, *TEST_EXTRA]
    assert set(DESIGNED.tracks) == set(DESIGNED_TRACKS) and not set(DESIGNED_TRACKS) & set(test)
    assert not any(is_training_track(t) for t in DESIGNED_TRACKS)
    assert DESIGNED.shifts == (0,) and DESIGNED.directions == ("ccw", "cw") and DESIGNED.seed == TUNING_SEED
    looks = {t: Track.named(t).appearance.to_dict() for t in [*test, *DESIGNED_TRACKS]}
    colours = ("track_colour", "ground_colour", "sky_top")
    for d in DESIGNED_TRACKS:
        a = Track.named(d)
        for t in test:
            b = Track.named(t)
            same_length = abs(a.length - b.length) < 1.0
            assert not (same_length and a.closed == b.closed and np.allclose(_centre(a), _centre(b), atol=0.5)), f"{d} has {t}'s geometry"
            # A look differs in its surface colours, not only in a seed.
            gap = max(float(np.abs(np.subtract(looks[d][k], looks[t][k])).max()) for k in colours)
            assert gap > 0.05, f"{d} wears {t}'s look (colours within {gap:.3f})"
    # Each stands for a test look: the kinds it was drawn like.
    kinds = {t: (looks[t]["surface"], looks[t]["border"], looks[t]["flat"]) for t in looks}
    assert kinds["val-oval"] == kinds["B"] and kinds["val-lane"] == kinds["C"] and kinds["val-sim"][2] and kinds["E"][2]
    assert looks["val-ruts"]["rut_depth"] > 2 * looks["A"]["rut_depth"]

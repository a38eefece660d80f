"""Shared fixtures, and the networks of past experiments named as the records name them. The
shared helpers are ``tests.helpers``; the tiers are the markers registered in pyproject.toml."""

import os
from pathlib import Path

import pytest

import airl

# The networks of past experiments, by name, as the records name them (airl reproduce sets the
# same for its steps); a test of the unset case removes it.
os.environ.setdefault("AIRL_WEIGHTS", str(Path(__file__).resolve().parents[1] / "weights"))


@pytest.fixture
def camera() -> airl.Camera:
    return airl.Camera()

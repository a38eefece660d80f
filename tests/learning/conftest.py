"""A tiny dataset of the map expert, collected once for the session: the learning tests
train on it and never write into it."""

import pytest


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    from airl.data.collect import collect

    root = tmp_path_factory.mktemp("data") / "tiny"
    collect(str(root), frames=240, episode_seconds=1.2, num_samples=256, progress=False, shard_frames=100)
    return str(root)

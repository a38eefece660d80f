"""Photometric augmentation and occluders: seeded, the look alone changed, and training with them resumes exactly."""

import json

import pytest

import torch

from airl.learning import load_checkpoint

from tests.helpers import images


def test_augmentation_is_seeded_changes_only_the_look_and_checks_its_settings():
    from airl.learning.augment import Augment, batch_generator, parse_augment

    pics = torch.from_numpy(images(4))
    a = Augment()
    one, again = a(pics, batch_generator(0, 3, 7)), a(pics, batch_generator(0, 3, 7))
    assert one.dtype == torch.uint8 and one.shape == pics.shape
    assert torch.equal(one, again) and not torch.equal(one, a(pics, batch_generator(0, 3, 8)))
    assert (one.float() - pics.float()).abs().mean() > 5  # it does change the look
    off = Augment(**{k: 0.0 for k in Augment().to_dict()})
    assert torch.equal(off(pics, batch_generator(0, 0, 0)), pics)
    # A shadow only darkens; a blur alone keeps the mean level.
    shadow = Augment(**{**off.to_dict(), "shadows": 1.0, "shadow_depth": 0.6})(pics, batch_generator(1, 0, 0))
    assert (shadow.int() <= pics.int() + 1).all() and shadow.float().mean() < pics.float().mean()
    blur = Augment(**{**off.to_dict(), "blur": 1.5})(pics, batch_generator(1, 0, 0))
    assert abs(blur.float().mean() - pics.float().mean()) < 1.0 and blur.float().std() < pics.float().std()
    with pytest.raises(ValueError, match="augment brightness"):
        Augment(brightness=1.5)
    with pytest.raises(ValueError, match="augment noise"):
        Augment(noise=-0.1)
    with pytest.raises(TypeError, match="augment hue"):
        Augment(hue="0.1")
    with pytest.raises(ValueError, match="unknown settings \\['glare'\\]"):
        Augment.from_dict({"glare": 1.0})
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_augment(["blur"])
    with pytest.raises(ValueError, match="not a number"):
        parse_augment(["blur=soft"])
    assert parse_augment(["blur=0", "hue=0.2"]) == {"blur": 0.0, "hue": 0.2}
    with pytest.raises(ValueError, match="images"):
        a(pics.float(), batch_generator(0, 0, 0))


def test_occluders_paint_flat_rectangles_and_leave_the_other_draws_as_they_were():
    from airl.learning.augment import MAX_ERASE, Augment, batch_generator

    pics = torch.from_numpy(images(8))
    # Off (the default), the batch is what it was before the setting existed: the
    # occluders draw last, so the other changes' draws are unmoved.
    assert Augment().erase == 0.0
    base = Augment()(pics, batch_generator(2, 1, 3))
    on = Augment(erase=1.0)(pics, batch_generator(2, 1, 3))
    assert torch.equal(Augment(erase=0.0)(pics, batch_generator(2, 1, 3)), base)
    assert torch.equal(on, Augment(erase=1.0)(pics, batch_generator(2, 1, 3)))  # seeded
    changed = (on != base).any(-1)  # N, H, W
    # Every image has an occluder; each changed pixel holds one of at most MAX_ERASE colours,
    # covering at most two rectangles of half the image each way.
    assert changed.flatten(1).any(1).all()
    assert (changed.flatten(1).float().mean(1) <= MAX_ERASE * 0.25 + 0.02).all()
    for i in range(len(pics)):
        colours = torch.unique(on[i][changed[i]], dim=0)
        assert 1 <= len(colours) <= MAX_ERASE
        for c in colours:  # each colour fills a rectangle (where a later one lies over it, that one)
            rows, cols = (on[i] == c).all(-1).nonzero(as_tuple=True)
            assert changed[i][rows.min():rows.max() + 1, cols.min():cols.max() + 1].all()
    off = Augment(**{k: 0.0 for k in Augment().to_dict()})
    assert torch.equal(Augment(**{**off.to_dict(), "erase": 0.0})(pics, batch_generator(0, 0, 0)), pics)
    with pytest.raises(ValueError, match="augment erase"):
        Augment(erase=1.5)


@pytest.mark.slow
def test_training_with_augmentation_resumes_exactly_and_validates_on_the_plain_images(tiny_dataset, tmp_path):
    from airl.learning.train import Frames, TrainConfig, evaluate, train

    config = TrainConfig(data=[tiny_dataset], width=0.125, epochs=3, batch_size=32, seed=4, augment={"hue": 0.2})
    assert config.augment["hue"] == 0.2 and config.augment["blur"] > 0  # the record holds every setting
    frames = Frames([tiny_dataset], val_episodes=1, progress=False)
    labels = frames.labels.clone()
    result = train(config, tmp_path / "run", progress=False)
    # Validation sees the images as they are: the recorded loss is the plain evaluation's.
    model = load_checkpoint(tmp_path / "run" / "last")
    assert result["history"][-1]["val_loss"] == pytest.approx(evaluate(model, frames, frames.val_idx), rel=1e-5)
    assert torch.equal(frames.labels, labels)
    assert json.loads((tmp_path / "run" / "last.json").read_text())["info"]["augment"]["hue"] == 0.2
    plain = train(TrainConfig(data=[tiny_dataset], width=0.125, epochs=3, batch_size=32, seed=4), tmp_path / "plain", progress=False)
    assert plain["history"][-1]["train_loss"] != result["history"][-1]["train_loss"]
    train(TrainConfig(data=[tiny_dataset], width=0.125, epochs=1, batch_size=32, seed=4, augment={"hue": 0.2}), tmp_path / "cut",
          progress=False)
    train(config, tmp_path / "cut", progress=False)
    for (k, va), vb in zip(model.state_dict().items(), load_checkpoint(tmp_path / "cut" / "last").state_dict().values()):
        torch.testing.assert_close(va, vb, rtol=0, atol=0, msg=k)
    with pytest.raises(ValueError, match="other settings"):
        train(TrainConfig(data=[tiny_dataset], width=0.125, epochs=3, batch_size=32, seed=4), tmp_path / "cut", progress=False)
    with pytest.raises(ValueError, match="augment contrast"):
        TrainConfig(data=[tiny_dataset], augment={"contrast": 3.0})
    # A run recorded before a setting was added (its record lacks the key) resumes: the
    # missing key holds its default.
    state_path = tmp_path / "cut" / "train_state.json"
    state = json.loads(state_path.read_text())
    del state["config"]["augment"]["erase"]
    state_path.write_text(json.dumps(state))
    train(config, tmp_path / "cut", progress=False)
    with pytest.raises(ValueError, match="other settings"):
        train(TrainConfig(data=[tiny_dataset], width=0.125, epochs=3, batch_size=32, seed=4, augment={"hue": 0.2, "erase": 0.5}),
              tmp_path / "cut", progress=False)

"""CostmapExtractor: the network cut at its layer, the kernels reduced, the heatmap binarised, and its options."""


import cv2
import numpy as np
import pytest

import torch

from airl.learning import LAYERS
from airl.learning.binarize import BINARIZE, clear_islands
from airl.learning.costmap import CostmapExtractor

from tests.helpers import images, small_net


class CallLog:
    def __init__(self, model, names):
        self.called = []
        for name in names:
            getattr(model, name).register_forward_hook(lambda m, i, o, name=name: self.called.append(name))


@pytest.mark.parametrize("layer", ["pool1", "conv4", "conv6", "pool3"])
def test_extractor_runs_only_the_truncated_network(layer):
    net = small_net()
    later = ["fc1", "fc2", "speed_fc", "fc3", "out"] + list(LAYERS[LAYERS.index(layer) + 1 :])
    log = CallLog(net, later + [layer])
    CostmapExtractor(net, layer=layer)(images(1)[0])
    assert log.called == [layer]


def test_extractor_cuts_a_generic_module_at_the_named_layer():
    model = torch.nn.Sequential(
        torch.nn.Conv2d(3, 4, 3, padding=1), torch.nn.ReLU(), torch.nn.MaxPool2d(2),
        torch.nn.Conv2d(4, 4, 3, padding=1), torch.nn.ReLU(), torch.nn.Flatten(), torch.nn.Linear(4 * 64 * 80, 2),
    )
    log = CallLog(model, ["3", "6"])
    costmap = CostmapExtractor(model, layer="2")(images(1)[0])
    assert costmap.shape == (128, 160) and log.called == []
    with pytest.raises(ValueError, match="no such submodule"):
        CostmapExtractor(model, layer="conv6")


@pytest.mark.parametrize("rule", BINARIZE)
def test_binary_costmaps_are_exactly_zero_or_one(rule):
    extractor = CostmapExtractor(small_net(), binarize=rule)
    costmap = extractor(images(1)[0])
    assert costmap.dtype == np.float32 and costmap.shape == (128, 160)
    assert set(np.unique(costmap)) <= {0.0, 1.0}
    assert 0.0 < costmap.mean() < 1.0 or (rule == "literal" and costmap.mean() > 0.5)  # after a ReLU most pixels are > 0
    batch = extractor(images(3))
    assert batch.shape == (3, 128, 160)
    np.testing.assert_array_equal(batch[0], extractor(images(3)[0]))


def test_heatmap_is_the_normalised_mean_activation():
    net = small_net()
    extractor = CostmapExtractor(net, layer="conv6", out_size=(40, 32))
    img = images(1)[0]
    heat = extractor.heatmap(img)
    act = net.features(torch.from_numpy(img)[None], "conv6")[0].mean(0).detach().numpy()
    expected = (act - act.min()) / (act.max() - act.min())
    np.testing.assert_allclose(heat, expected, atol=1e-5)
    full = CostmapExtractor(net).heatmap(img)
    assert full.shape == (128, 160) and full.min() == 0.0 and full.max() == pytest.approx(1.0)


@pytest.mark.parametrize("depth,shape", [("80x64", (64, 80)), ("40x32", (32, 40)), ("20x16", (16, 20))])
def test_the_three_depths(depth, shape):
    extractor = CostmapExtractor(small_net(), layer=depth, binarize=None, out_size=shape[::-1])
    assert extractor(images(1)[0]).shape == shape


def test_extractor_bad_input_names_the_problem():
    extractor = CostmapExtractor(small_net())
    with pytest.raises(ValueError, match=r"160x128.*\(128, 160, 3\)"):
        extractor(np.zeros((120, 160, 3), np.uint8))
    with pytest.raises(TypeError, match="uint8"):
        extractor(np.zeros((128, 160, 3), np.float64))
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        extractor(np.zeros((128, 160), np.uint8))
    with pytest.raises(ValueError, match="unknown"):
        CostmapExtractor(small_net(), layer="conv9")
    with pytest.raises(ValueError, match="binarize"):
        CostmapExtractor(small_net(), binarize="median")
    with pytest.raises(TypeError, match="checkpoint path"):
        CostmapExtractor(42)


def test_invert_and_the_cost_sign_from_demonstrations():
    """``invert`` is 1 minus the costmap; ``cost_sign`` inverts exactly when the costmap marks
    the free pixels ahead of the car as cost."""
    from airl.learning.calibrate import cost_sign

    net, pics = small_net(), images(3)
    plain = CostmapExtractor(net, layer="conv4", binarize="positive")
    inverted = CostmapExtractor(net, layer="conv4", binarize="positive", invert=True)
    maps = plain(pics)
    np.testing.assert_array_equal(inverted(pics), 1.0 - maps)
    assert "invert=True" in repr(inverted)
    cost = maps.mean(0) > 0.5
    assert cost.any() and (~cost).any()
    assert cost_sign(plain, pics, cost) is True
    assert cost_sign(plain, pics, ~cost) is False
    with pytest.raises(ValueError, match="invert"):
        CostmapExtractor(net, invert="yes")
    with pytest.raises(TypeError, match="invert"):
        CostmapExtractor(net, invert=1.0)
    with pytest.raises(ValueError, match="ahead"):
        cost_sign(plain, pics, np.zeros((4, 4), bool))
    with pytest.raises(ValueError, match="invert=False"):
        cost_sign(inverted, pics, cost)


def test_border_replaces_the_heatmaps_outer_ring_by_its_nearest_pixel_inside():
    """``border=b``: the outer b pixels of the heatmap repeat the nearest pixel inside, the
    inside is left as it was (up to the per-image [0, 1] scaling), and 0 changes nothing."""
    net, pics = small_net(), images(2)
    for layer in ("conv4", "conv4+pool3"):
        plain = CostmapExtractor(net, layer=layer, binarize=None)
        np.testing.assert_array_equal(CostmapExtractor(net, layer=layer, border=0)(pics), CostmapExtractor(net, layer=layer)(pics))
        framed = CostmapExtractor(net, layer=layer, binarize=None, border=5)
        assert "border=5" in repr(framed) and "border" not in repr(plain)
        raw, _ = plain._raw(pics)
        for m, out in zip(raw, framed.heatmap(pics)):
            m = plain._resize(m)
            inner = m[5:-5, 5:-5]
            lo, hi = inner.min(), inner.max()
            np.testing.assert_allclose(out[5:-5, 5:-5], (inner - lo) / (hi - lo), atol=1e-6)
            for ring in range(5):
                np.testing.assert_array_equal(out[ring, 5:-5], out[5, 5:-5])
                np.testing.assert_array_equal(out[-1 - ring, 5:-5], out[-6, 5:-5])
                np.testing.assert_array_equal(out[:, ring], out[:, 5])
                np.testing.assert_array_equal(out[:, -1 - ring], out[:, -6])
        binary = CostmapExtractor(net, layer=layer, binarize="otsu", border=5)(pics)
        assert set(np.unique(binary)) <= {0.0, 1.0}
    for bad, error in ((-1, ValueError), (64, ValueError), (2.0, TypeError), (True, TypeError)):
        with pytest.raises(error, match="border"):
            CostmapExtractor(net, border=bad)


def test_islands_clears_small_cost_blobs_that_touch_no_side_or_top_edge():
    """``islands=n``: after binarisation, cost components of at most n pixels that touch none
    of the left, right and top edges are cleared; larger ones and those on an edge stay."""
    net, pics = small_net(), images(3)
    plain = CostmapExtractor(net, binarize="otsu")
    np.testing.assert_array_equal(CostmapExtractor(net, binarize="otsu", islands=0)(pics), plain(pics))
    every = CostmapExtractor(net, binarize="otsu", islands=160 * 128)
    assert "islands=20480" in repr(every) and "islands" not in repr(plain)
    for before, after in zip(plain(pics), every(pics)):
        assert set(np.unique(after)) <= {0.0, 1.0} and np.all(after <= before)  # only ever clears
        n, labels, stats, _ = cv2.connectedComponentsWithStats(before.astype(np.uint8), connectivity=8)
        for k in range(1, n):
            x, y, w = stats[k, cv2.CC_STAT_LEFT], stats[k, cv2.CC_STAT_TOP], stats[k, cv2.CC_STAT_WIDTH]
            on_edge = x == 0 or y == 0 or x + w == before.shape[1]
            assert np.all(after[labels == k] == (1.0 if on_edge else 0.0))
    m = np.zeros((128, 160), np.float32)
    m[30:34, 30:34] = 1  # 16 px inside: an island
    m[0:3, :] = 1  # the horizon
    m[104:128, 20:30] = 1  # 240 px on the bottom edge only: an island too, but large
    out = clear_islands(m, 100)
    assert out[31, 31] == 0 and out[1, 5] == 1 and out[110, 25] == 1
    assert clear_islands(m, 300)[110, 25] == 0
    # The islands are the cost's, so they are cleared after the polarity.
    for out in CostmapExtractor(net, binarize="otsu", invert=True, islands=160 * 128)(pics):
        n, labels, stats, _ = cv2.connectedComponentsWithStats(out.astype(np.uint8), connectivity=8)
        x, y, w = stats[1:, cv2.CC_STAT_LEFT], stats[1:, cv2.CC_STAT_TOP], stats[1:, cv2.CC_STAT_WIDTH]
        assert np.all((x == 0) | (y == 0) | (x + w == out.shape[1]))
    # A continuous map is left as it is.
    np.testing.assert_array_equal(CostmapExtractor(net, binarize=None, islands=50)(pics), CostmapExtractor(net, binarize=None)(pics))
    for bad, error in ((-1, ValueError), (160 * 128 + 1, ValueError), (2.0, TypeError), (True, TypeError)):
        with pytest.raises(error, match="islands"):
            CostmapExtractor(net, islands=bad)


def test_the_extractor_leaves_the_callers_model_as_it_was():
    net = small_net().train()
    before = {k: v.clone() for k, v in net.state_dict().items()}
    extractor = CostmapExtractor(net, layer="conv6")
    costmap = extractor(images(1)[0])
    assert net.training and all(m.training for m in net.modules())
    assert net.conv2.weight.is_contiguous() and not net.conv2.weight.is_contiguous(memory_format=torch.channels_last)
    assert all(torch.equal(v, before[k]) for k, v in net.state_dict().items())
    assert extractor.model is not net and not extractor.model.training
    np.testing.assert_array_equal(costmap, CostmapExtractor(small_net(), layer="conv6")(images(1)[0]))
    # The E2E controller does not change the caller's mode either.
    from airl.control.controllers import E2EController

    E2EController(net)
    assert net.training


def test_read_only_frames_give_the_same_costmap_and_action_without_a_warning():
    import warnings

    from airl.learning.network import NetworkDriver

    net, frame = small_net(), images(1)[0]
    frozen = frame.copy()
    frozen.flags.writeable = False  # as a memory-mapped dataset's frames are
    extractor, driver = CostmapExtractor(net), NetworkDriver(net)
    speeds = np.full(4, 100.0, np.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(extractor(frozen), extractor(frame))
        np.testing.assert_array_equal(driver({"image": frozen, "wheel_speeds": speeds}),
                                      driver({"image": frame, "wheel_speeds": speeds}))


def test_the_literal_rule_joined_depths_and_named_weights():
    from airl.learning.pretrained import bundled

    net, pic = small_net(), images(1)[0]
    raw = net.features(torch.from_numpy(pic)[None], "conv6")[0].mean(0).detach().numpy()
    literal = CostmapExtractor(net, layer="conv6", binarize="literal", out_size=(40, 32))(pic)
    np.testing.assert_array_equal(literal, (raw > 0).astype(np.float32))
    # Two depths: each kernel mean at the costmap's size, divided by its spread, averaged.
    joined = CostmapExtractor(net, layer="pool3+40x32", binarize=None)
    assert joined.layers == ("pool3", "conv6") and joined.layer == "pool3+conv6"
    parts = [cv2_resize(net.features(torch.from_numpy(pic)[None], n)[0].mean(0).detach().numpy()) for n in ("pool3", "conv6")]
    mix = sum(m / m.std() for m in parts) / 2
    np.testing.assert_allclose(joined(pic), (mix - mix.min()) / (mix.max() - mix.min()), atol=1e-5)
    assert set(np.unique(CostmapExtractor(net, layer="pool3+conv6", binarize="triangle")(pic))) <= {0.0, 1.0}
    with pytest.raises(ValueError, match="twice"):
        CostmapExtractor(net, layer="conv6+40x32")
    with pytest.raises(ValueError, match="unknown 'conv9'"):
        CostmapExtractor(net, layer="pool3+conv9")
    with pytest.raises(ValueError, match="need a PanNet"):
        CostmapExtractor(torch.nn.Sequential(torch.nn.Conv2d(3, 2, 3)), layer="0+0")
    assert "pan-cpu-A" in bundled()
    assert CostmapExtractor("pan-cpu-A").model.config.width == 0.25
    with pytest.raises(ValueError, match="no such bundled network"):
        from airl.learning.pretrained import pretrained

        pretrained("pan-nope")


def cv2_resize(m):
    import cv2

    return cv2.resize(m, (160, 128), interpolation=cv2.INTER_LINEAR)


def test_automatic_polarity_inverts_exactly_the_frames_that_mark_the_free_patch_as_cost():
    from airl.learning.binarize import ground_patch

    import airl

    net, pics = small_net(), images(4)
    plain = CostmapExtractor(net, layer="conv4")
    maps = plain(pics)
    patch = ground_patch(airl.Camera())
    assert patch.any() and patch[: 128 // 2].sum() == 0  # the road ahead lies below the horizon
    auto = CostmapExtractor(net, layer="conv4", invert="auto")
    flip = maps[:, patch].mean(1) > 0.5
    expected = np.where(flip[:, None, None], 1.0 - maps, maps)
    np.testing.assert_array_equal(auto(pics), expected)
    # A patch of pixels one frame marks as cost and another as free: both ways at once.
    ahead = (maps[0] > 0.5) & (maps[1] < 0.5)
    both = CostmapExtractor(net, layer="conv4", invert="auto", ahead=ahead)(pics[:2])
    np.testing.assert_array_equal(both[0], 1.0 - maps[0])
    np.testing.assert_array_equal(both[1], maps[1])
    assert "invert='auto'" in repr(auto)
    with pytest.raises(ValueError, match="invert"):
        CostmapExtractor(net, invert="sometimes")
    with pytest.raises(ValueError, match="ahead"):
        CostmapExtractor(net, ahead=patch)
    with pytest.raises(ValueError, match="ahead"):
        CostmapExtractor(net, invert="auto", ahead=np.ones((4, 4), bool))
    with pytest.raises(ValueError, match="ahead"):
        CostmapExtractor(net, invert="auto", out_size=(40, 32))


@pytest.mark.research
def test_the_bundled_weights_costmap_beats_the_papers_rule_on_a_random_look():
    """The frozen layer, rule and polarity on the bundled network, against the paper's
    "activation > 0" read as above the heatmap's mean (``positive``), on the expert's frames of
    a random track in a random look (IoU in the near field, against the true costmap). At
    pool3 a fixed cut of the [0, 1] heatmap at 0.5 scores as Otsu does here (0.26); the
    closed loop chose the rule (docs/research/looks.md, round 3)."""
    import airl
    from airl import settings
    from airl.evaluation.costmap_score import expert_frames, near_field, score

    frames = expert_frames("random:3", 12, 0)
    mask = near_field(airl.Camera())
    labels = [f["labels"] for f in frames]

    def iou(**kwargs):
        ex = CostmapExtractor("pretrained", layer=settings.AIRL_LAYER, **kwargs)
        return score([ex(f["obs"]["image"]) for f in frames], labels, mask)["iou"]

    frozen = iou(binarize=settings.AIRL_BINARIZE, invert=settings.AIRL_INVERT)
    papers = iou(binarize="positive", invert=settings.AIRL_INVERT)
    assert frozen > papers + 0.1, (frozen, papers)


def _rendered_frames(per_track=6):
    """Camera frames of two tracks in their own looks, a few steps apart."""
    from airl import Track
    from airl.sim import TrackEnv

    out = []
    for name in ("B", "random:7"):
        env = TrackEnv(Track.named(name))
        obs, _ = env.reset(seed=0)
        for i in range(4 * per_track):
            obs, *_ = env.step(np.array([0.5, 0.1 * np.sin(i / 5)]))
            if i % 4 == 0:
                out.append(obs["image"])
    return np.stack(out)


@pytest.mark.parametrize("options", [{}, {"layer": "conv4+pool3"}, {"layer": "conv6", "reduce": "vbp"}, {"binarize": None}])
def test_onnxruntime_runs_the_same_network_and_gives_the_same_costmaps(options):
    pytest.importorskip("onnxruntime")
    pytest.importorskip("onnx")
    frames = _rendered_frames()
    ours, theirs = CostmapExtractor(runtime="onnxruntime", **options), CostmapExtractor(**options)
    assert ours.settings["runtime"] == "onnxruntime" and theirs.settings["runtime"] == "torch"
    got, want = ours(frames), theirs(frames)
    if options.get("binarize", "otsu") is None:  # the continuous heatmap: the same up to float rounding
        np.testing.assert_allclose(got, want, atol=1e-5)
    else:
        assert np.array_equal(got, want)
    # One frame or a batch: the same.
    assert np.array_equal(ours(frames[0]), got[0])


def test_the_runtime_is_checked_and_a_foreign_model_stays_in_torch():
    with pytest.raises(ValueError, match="runtime: expected one of torch, onnxruntime"):
        CostmapExtractor(small_net(), runtime="tensorrt")
    model = torch.nn.Sequential(torch.nn.Conv2d(3, 4, 3, padding=1), torch.nn.ReLU())
    with pytest.raises(ValueError, match="runtime='onnxruntime'.*PanNet"):
        CostmapExtractor(model, layer="1", runtime="onnxruntime")


def test_a_missing_onnxruntime_is_a_clear_error(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "onnxruntime", None)
    with pytest.raises(ValueError, match=r"runtime='onnxruntime'.*pip install 'airl\[onnx\]'"):
        CostmapExtractor(small_net(), runtime="onnxruntime")

"""The kernels' readings beyond the mean: LRP, VisualBackProp, the decision weights and the per-pixel baseline."""


import numpy as np
import pytest

import torch

from airl.learning import load_checkpoint, save_checkpoint
from airl.learning.costmap import CostmapExtractor
from airl.learning.lrp import backward_heatmap, lrp

from tests.helpers import images, small_net


def test_lrp_conserves_relevance_layer_by_layer():
    net = small_net(seed=1, width=0.25)
    with torch.no_grad():
        for m in net.modules():
            if getattr(m, "bias", None) is not None:
                m.bias.zero_()
    x = torch.from_numpy(images(2))
    r, sums = lrp(net, x, torch.zeros(2, 4), layer="conv4", output="steering", return_sums=True)
    assert list(sums)[-1] == "conv4" and r.shape == (2, net.config.channels(64), 64, 80)
    out = sums["output"]
    assert torch.all(out.abs() > 0)
    for stage, total in sums.items():
        torch.testing.assert_close(total, out, rtol=1e-2, atol=1e-7, msg=f"relevance not conserved at {stage}")
    heat = backward_heatmap(net, x, torch.zeros(2, 4), "conv6")
    assert heat.shape == (2, 32, 40) and float(heat.min()) == 0.0 and float(heat.max()) == pytest.approx(1.0)


def test_visual_backprop_multiplies_each_deeper_kernel_mean_into_the_shallower_one():
    net, pics = small_net(), images(2)
    vbp = CostmapExtractor(net, layer="conv6", reduce="vbp", binarize=None)
    x = torch.from_numpy(pics)
    means = {n: net.features(x, n).mean(1, keepdim=True).detach() for n in ("conv1", "conv2", "conv3", "conv4", "conv5", "conv6")}
    mask = means["conv6"] * means["conv5"]
    mask = torch.nn.functional.interpolate(mask, size=(64, 80), mode="bilinear", align_corners=False) * means["conv4"] * means["conv3"]
    mask = torch.nn.functional.interpolate(mask, size=(128, 160), mode="bilinear", align_corners=False) * means["conv2"] * means["conv1"]
    raw, single = vbp._raw(pics)
    assert not single and raw.shape == (2, 128, 160)
    np.testing.assert_allclose(raw, mask[:, 0].numpy(), rtol=1e-4, atol=1e-9)
    assert set(np.unique(CostmapExtractor(net, layer="conv6", reduce="vbp")(pics))) <= {0.0, 1.0}
    with pytest.raises(ValueError, match="vbp"):
        CostmapExtractor(net, layer="conv4+pool3", reduce="vbp")
    with pytest.raises(ValueError, match="reduce"):
        CostmapExtractor(net, reduce="median")


def test_decision_weighted_kernels_are_the_taylor_criterion_stored_with_the_network(tmp_path):
    from airl.learning.checkpoint import update_info
    from airl.learning.calibrate import kernel_weights

    net, pics = small_net(), images(3)
    speeds = np.full((3, 4), 20.0, np.float32)
    w = kernel_weights(net, pics, speeds, ("conv4", "pool3"))
    assert [len(w["conv4"]), len(w["pool3"])] == [net.conv4.out_channels, net.conv6.out_channels]
    assert all(p.grad is None for p in net.parameters()) and not net.training
    # By hand for one frame at a time: |mean over pixels of a * d steering / d a|, averaged.
    by_hand = np.zeros(net.conv4.out_channels)
    for i in range(3):
        a = net.features(torch.from_numpy(pics[i:i + 1]), "conv4").detach().requires_grad_()
        x = a
        for name in ("pool2", "conv5", "conv6", "pool3"):
            x = getattr(net, name)(x) if name.startswith("pool") else torch.relu(getattr(net, name)(x))
        net.head(x, torch.from_numpy(speeds[i:i + 1]))[0, 1].backward()
        by_hand += (a * a.grad).mean(dim=(2, 3)).abs()[0].detach().double().numpy() / 3
    np.testing.assert_allclose(w["conv4"], by_hand, rtol=1e-4, atol=1e-10)
    # Stored in the checkpoint's JSON, read back by reduce="weighted".
    stem = save_checkpoint(tmp_path / "net", net)
    update_info(stem, {"kernel_weights": w})
    extractor = CostmapExtractor(str(stem), layer="conv4+pool3", reduce="weighted", binarize=None)
    raw, _ = CostmapExtractor(net, layer="conv4", reduce="weighted", binarize=None, kernel_weights=w)._raw(pics)
    acts = net.features(torch.from_numpy(pics), "conv4").detach()
    share = torch.tensor(w["conv4"], dtype=torch.float32) / sum(w["conv4"])
    np.testing.assert_allclose(raw, (acts * share.view(1, -1, 1, 1)).sum(1).numpy(), rtol=1e-4, atol=1e-7)
    assert extractor(pics).shape == (3, 128, 160)
    with pytest.raises(ValueError, match="kernel_weights"):
        CostmapExtractor(net, reduce="weighted")  # none stored
    with pytest.raises(ValueError, match="kernel_weights"):
        CostmapExtractor(net, layer="conv6", reduce="weighted", kernel_weights=w)
    with pytest.raises(ValueError, match="kernel_weights"):
        CostmapExtractor(net, layer="conv4", reduce="weighted", kernel_weights={"conv4": [-1.0] * 8})
    with pytest.raises(ValueError, match="kernel_weights"):
        CostmapExtractor(net, kernel_weights=w)  # only with reduce="weighted"


def test_a_per_pixel_baseline_is_measured_once_and_taken_off_the_heatmap(tmp_path):
    from airl.learning.checkpoint import update_info
    from airl.learning.calibrate import heatmap_baseline

    net, pics = small_net(), images(4)
    b = heatmap_baseline(net, pics, ("pool3", "conv4"), batch=3)
    assert not net.training
    plain = CostmapExtractor(net, layer="pool3", binarize=None)
    raw, _ = plain._raw(pics)
    mean, std = np.asarray(b["pool3"]["mean"]), np.asarray(b["pool3"]["std"])
    assert mean.shape == std.shape == raw.shape[1:] == (16, 20)
    np.testing.assert_allclose(mean, raw.mean(0), rtol=1e-4, atol=1e-7)
    np.testing.assert_allclose(std, raw.std(0), rtol=1e-3, atol=1e-6)
    # Stored in the checkpoint's JSON and read back by baseline=...
    stem = save_checkpoint(tmp_path / "net", net)
    update_info(stem, {"heatmap_baseline": b})
    sub, _ = CostmapExtractor(str(stem), layer="pool3", binarize=None, baseline="subtract")._raw(pics)
    np.testing.assert_allclose(sub, raw - mean.astype(np.float32), rtol=1e-5, atol=1e-7)
    z, _ = CostmapExtractor(str(stem), layer="pool3", binarize=None, baseline="standardise")._raw(pics)
    floor = std.mean() * 1e-3
    np.testing.assert_allclose(z, (raw - mean) / np.maximum(std, floor), rtol=1e-4, atol=1e-4)
    # Over the frames it was measured on, each pixel's z-score has mean 0 (where it varies).
    varies = std > floor
    np.testing.assert_allclose(z.mean(0)[varies], 0.0, atol=1e-3)
    costmap = CostmapExtractor(str(stem), layer="conv4+pool3", baseline="subtract")(pics)
    assert costmap.shape == (4, 128, 160) and set(np.unique(costmap)) <= {0.0, 1.0}
    assert "baseline='subtract'" in repr(CostmapExtractor(str(stem), layer="pool3", baseline="subtract"))
    from airl.control.methods import parse_method

    assert parse_method("airl::::::subtract")[1] == {"baseline": "subtract"}  # the method spec's sixth option
    with pytest.raises(ValueError, match="heatmap_baseline"):
        CostmapExtractor(net, baseline="subtract")  # none stored
    with pytest.raises(ValueError, match="heatmap_baseline.*conv6"):
        CostmapExtractor(net, layer="conv6", baseline="subtract", heatmap_baseline=b)
    with pytest.raises(ValueError, match="heatmap_baseline"):
        CostmapExtractor(net, layer="pool3", baseline="subtract", heatmap_baseline={"pool3": {"mean": [[1.0]], "std": [[-1.0]]}})
    with pytest.raises(ValueError, match="measured at"):
        CostmapExtractor(net, layer="pool3", baseline="subtract", heatmap_baseline={"pool3": b["conv4"]})._raw(pics)
    with pytest.raises(ValueError, match="heatmap_baseline"):
        CostmapExtractor(net, layer="pool3", heatmap_baseline=b)  # only with a baseline
    with pytest.raises(ValueError, match="reduce='mean'"):
        CostmapExtractor(net, layer="pool3", reduce="max", baseline="subtract", heatmap_baseline=b)
    with pytest.raises(ValueError, match="baseline: expected one of none, subtract, standardise"):
        CostmapExtractor(net, baseline="divide")
    with pytest.raises(TypeError, match="heatmap_baseline"):
        CostmapExtractor(net, layer="pool3", baseline="subtract", heatmap_baseline=[1.0])


@pytest.mark.slow
def test_the_heatmap_baseline_command_writes_it_into_the_checkpoint(tiny_dataset, tmp_path):
    import subprocess
    import sys

    stem = save_checkpoint(tmp_path / "net", small_net(), {"epoch": 1})
    weights_before = (tmp_path / "net.safetensors").read_bytes()
    done = subprocess.run([sys.executable, "-m", "airl.cli", "heatmap-baseline", str(stem), "--data", tiny_dataset, "--frames", "20",
                           "--layers", "pool3"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "pool3: 20x16" in done.stdout
    info = load_checkpoint(stem).info
    assert info["epoch"] == 1 and np.asarray(info["heatmap_baseline"]["pool3"]["mean"]).shape == (16, 20)
    assert info["heatmap_baseline_from"] == {"data": tiny_dataset, "frames": 20}
    assert (tmp_path / "net.safetensors").read_bytes() == weights_before
    assert CostmapExtractor(str(stem), layer="pool3", baseline="standardise")(images(1)[0]).shape == (128, 160)
    bad = subprocess.run([sys.executable, "-m", "airl.cli", "heatmap-baseline", str(stem), "--data", str(tmp_path / "none")],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "none" in bad.stderr


@pytest.mark.slow
def test_the_kernel_weights_command_writes_them_into_the_checkpoint_and_the_weighted_reading_reads_them(tiny_dataset, tmp_path):
    import subprocess
    import sys

    stem = save_checkpoint(tmp_path / "net", small_net(), {"epoch": 1})
    weights_before = (tmp_path / "net.safetensors").read_bytes()
    done = subprocess.run([sys.executable, "-m", "airl.cli", "kernel-weights", str(stem), "--data", tiny_dataset, "--frames", "20",
                           "--layers", "conv6"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "conv6: 16 kernels" in done.stdout
    info = load_checkpoint(stem).info
    assert info["epoch"] == 1 and len(info["kernel_weights"]["conv6"]) == 16
    assert info["kernel_weights_from"] == {"data": tiny_dataset, "frames": 20, "output": "steering", "criterion": "taylor"}
    assert (tmp_path / "net.safetensors").read_bytes() == weights_before
    assert CostmapExtractor(str(stem), layer="conv6", reduce="weighted")(images(1)[0]).shape == (128, 160)
    bad = subprocess.run([sys.executable, "-m", "airl.cli", "kernel-weights", str(stem), "--data", str(tmp_path / "none")],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "none" in bad.stderr

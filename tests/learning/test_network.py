"""The Pan network: its shapes at every layer and preset, and the fast inference paths that keep its bits."""


import pytest

import torch

from airl.learning import DEPTHS, LAYERS, NetConfig, PanNet

from tests.helpers import images, small_net


SHAPES = {  # (channels at width 1, height, width) after each layer at 160x128
    "conv1": (32, 128, 160), "conv2": (32, 128, 160), "pool1": (32, 64, 80),
    "conv3": (64, 64, 80), "conv4": (64, 64, 80), "pool2": (64, 32, 40),
    "conv5": (128, 32, 40), "conv6": (128, 32, 40), "pool3": (128, 16, 20),
}


@pytest.mark.parametrize("preset", ["paper", "cpu"])
def test_shapes_at_every_layer_and_preset(preset):
    net = PanNet(NetConfig.preset(preset)).eval()
    x = torch.from_numpy(images(1))
    for layer in LAYERS:
        c, h, w = SHAPES[layer]
        assert tuple(net.features(x, layer).shape) == (1, net.config.channels(c), h, w), layer
    out = net(x, torch.zeros(1, 4))
    assert out.shape == (1, 2)
    assert DEPTHS == {"80x64": "conv4", "40x32": "conv6", "20x16": "pool3"}
    assert tuple(net.features(x, DEPTHS["40x32"]).shape[2:]) == (32, 40)


def test_the_paper_preset_is_pans_network():
    net = PanNet(NetConfig.preset("paper"))
    assert [net.conv1.out_channels, net.conv3.out_channels, net.conv6.out_channels] == [32, 64, 128]
    assert [net.fc1.out_features, net.fc2.out_features, net.speed_fc.out_features, net.fc3.out_features] == [512, 256, 64, 128]
    assert net.fc1.in_features == 128 * 16 * 20
    assert [net.drop1.p, net.drop2.p, net.drop3.p] == [0.5, 0.25, 0.25]


def test_the_fast_max_pool_gives_the_plain_pools_bits_and_steps_aside_for_gradients():
    from airl.learning.network import MaxPool2x2

    pool, plain = MaxPool2x2(), torch.nn.MaxPool2d(2)
    g = torch.Generator().manual_seed(0)
    x = torch.randint(-3, 4, (3, 5, 8, 12), generator=g).float()  # many ties
    x[0, 0, 0, 0], x[1, 2, 3, 4], x[2, 4, 7, 11] = float("nan"), float("-inf"), float("inf")
    cl = x.contiguous(memory_format=torch.channels_last)
    with torch.no_grad():
        fast = pool(cl)
        assert torch.equal(fast.nan_to_num(nan=99.0), plain(x).nan_to_num(nan=99.0))
        assert fast.isnan().sum() == 1 and fast.is_contiguous(memory_format=torch.channels_last)
        odd = torch.randn(1, 2, 5, 7).contiguous(memory_format=torch.channels_last)
        assert torch.equal(pool(odd), plain(odd))  # odd sizes take the plain pool
    # A gradient goes through the plain pool: all of it to the winner, as LRP expects.
    y = cl.clone().nan_to_num(nan=0.0).requires_grad_()
    pool(y).sum().backward()
    assert y.grad.sum() == 3 * 5 * 4 * 6 and set(y.grad.unique().tolist()) <= {0.0, 1.0}
    # The network's features: the same bits in inference (channels-last) and with a gradient.
    net = small_net().to(memory_format=torch.channels_last)
    img = net.normalize(torch.from_numpy(images(2)).permute(0, 3, 1, 2)).contiguous(memory_format=torch.channels_last)
    with torch.inference_mode():
        fast = net.taps(img, ("pool1", "pool2", "pool3"))
    slow = net.taps(img.clone().requires_grad_(), ("pool1", "pool2", "pool3"))
    assert all(torch.equal(a, b.detach()) for a, b in zip(fast, slow))


def test_the_input_lookup_gives_the_arithmetics_bits_in_every_layout():
    net = small_net()
    net.mean.copy_(torch.tensor([0.4, 0.5, 0.6]).view(1, 3, 1, 1))  # a different level per channel
    net.std.copy_(torch.tensor([0.2, 0.25, 0.3]).view(1, 3, 1, 1))
    levels = torch.arange(256, dtype=torch.uint8)
    # Every level in every channel, and a second frame shifted by one channel, NHWC in memory.
    nhwc = torch.stack([levels.view(16, 16, 1).expand(16, 16, 3), levels.roll(1).view(16, 16, 1).expand(16, 16, 3)])
    nhwc[:, :, :, 1] = nhwc[:, :, :, 1].flip(1)
    nhwc = nhwc.contiguous()
    want = net._arithmetic(nhwc.permute(0, 3, 1, 2))
    bits = lambda t: t.contiguous().view(torch.int32)  # noqa: E731
    for given in (nhwc, nhwc.permute(0, 3, 1, 2)):  # NHWC, or its NCHW view (the extractor's)
        got = net.normalize(given)
        assert got.shape == (2, 3, 16, 16) and got.is_contiguous(memory_format=torch.channels_last)
        assert torch.equal(bits(got), bits(want))
    planar = nhwc.permute(0, 3, 1, 2).contiguous()  # NCHW in memory: the arithmetic itself
    assert torch.equal(bits(net.normalize(planar)), bits(want))
    assert net.normalize(want) is want  # float input passes as it is
    net.mean.fill_(0.0)  # a changed buffer makes a new table
    assert torch.equal(net.normalize(nhwc), net._arithmetic(nhwc.permute(0, 3, 1, 2)))

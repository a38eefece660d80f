"""Backward heatmaps: layer-wise relevance propagation (Bach et al. 2015) with the epsilon
rule, from one network output back to a middle layer.

Each linear or conv layer redistributes relevance by
``R_j = a_j * sum_k w_jk R_k / (z_k + eps sign(z_k))``, computed with one autograd step
(``z = layer(a); R_in = a * grad(z, a, R / z_eps)``). ReLUs pass relevance through, and max
pools send it to the winning input. The wheel-speed branch and the biases absorb the part
of the relevance that does not reach the image branch, so sums are conserved exactly only
without biases and wheel speeds; ``lrp(..., return_sums=True)`` gives each layer's sum.

Unlike the forward heatmap, this needs the whole forward pass and a backward pass.
"""

from __future__ import annotations

import torch

from airl.learning.network import LAYERS, PanNet

OUTPUTS = {"throttle": 0, "steering": 1}


def _eps_step(fn, a: torch.Tensor, relevance: torch.Tensor, eps: float) -> torch.Tensor:
    a = a.detach().requires_grad_(True)
    z = fn(a)
    z_eps = z + eps * torch.where(z >= 0, 1.0, -1.0)
    (c,) = torch.autograd.grad(z, a, grad_outputs=(relevance / z_eps).detach())
    return (a * c).detach()


def lrp(
    model: PanNet,
    images: torch.Tensor,
    wheel_speeds: torch.Tensor,
    layer: str = "conv6",
    output: str = "steering",
    eps: float = 1e-6,
    return_sums: bool = False,
):
    """Relevance at ``layer``'s output (N, C, h, w) for the chosen output, starting from
    R = f(x) at that output. With ``return_sums``, also ``{stage: per-image relevance sum}``
    from the output back to the layer."""
    if layer not in LAYERS:
        raise ValueError(f"unknown layer {layer!r}; layers are {', '.join(LAYERS)}")
    if output not in OUTPUTS:
        raise ValueError(f"output: expected one of {', '.join(OUTPUTS)}, got {output!r}")
    # The layers are called one by one and no dropout runs, so the model's mode is left as it is.
    start = LAYERS.index(layer)
    with torch.no_grad():
        acts = {}
        x = model.normalize(images)
        for name in LAYERS:
            m = getattr(model, name)
            x = m(x) if name.startswith("pool") else torch.relu(m(x))
            acts[name] = x
        flat = acts["pool3"].flatten(1)
        h1 = torch.relu(model.fc1(flat))
        h2 = torch.relu(model.fc2(h1))
        s = torch.relu(model.speed_fc(wheel_speeds * model.config.speed_scale))
        h3 = torch.relu(model.fc3(torch.cat([h2, s], dim=1)))
        y = model.out(h3)
    k = OUTPUTS[output]
    r = torch.zeros_like(y)
    r[:, k] = y[:, k]
    sums = {"output": r.sum(1)}
    r = _eps_step(model.out, h3, r, eps)
    sums["fc3"] = r.sum(1)
    r = _eps_step(lambda a: model.fc3(torch.cat([a, s], dim=1)), h2, r, eps)
    sums["fc2"] = r.sum(1)
    r = _eps_step(model.fc2, h1, r, eps)
    sums["fc1"] = r.sum(1)
    r = _eps_step(model.fc1, flat, r, eps).view_as(acts["pool3"])
    sums["pool3"] = r.sum((1, 2, 3))
    # Back through the image branch: each step maps relevance at layer i to layer i-1.
    for i in range(len(LAYERS) - 1, start, -1):
        name, below = LAYERS[i], LAYERS[i - 1]
        r = _eps_step(getattr(model, name), acts[below], r, eps)
        sums[below] = r.sum((1, 2, 3))
    return (r, sums) if return_sums else r


def backward_heatmap(model: PanNet, images: torch.Tensor, wheel_speeds: torch.Tensor, layer: str = "conv6", output: str = "steering") -> torch.Tensor:
    """The backward heatmap (N, h, w): relevance summed over kernels, absolute value, min-max
    normalised per image."""
    r = lrp(model, images, wheel_speeds, layer, output).sum(1).abs()
    lo = r.amin((1, 2), keepdim=True)
    hi = r.amax((1, 2), keepdim=True)
    return (r - lo) / (hi - lo).clamp_min(1e-12)

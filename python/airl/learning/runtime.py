"""Where the extractor's network runs (``CostmapExtractor(runtime=)``): torch, or the same
network exported to ONNX and run by ONNX Runtime, which does the small convolutions of a
width-0.25 network in about two thirds of torch's time on one thread
(``docs/results/costmap_stage_ort.md``; the closed loop's runs: ``docs/results/costmap_runtime.md``). ONNX Runtime is an optional dependency
(``pip install 'airl[onnx]'``: onnx, for torch's exporter, and onnxruntime)."""

from __future__ import annotations

import io
import warnings

import torch
from torch import nn

RUNTIMES = ("torch", "onnxruntime")


class _Taps(nn.Module):
    """``PanNet.taps`` as an exportable module: a normalised NCHW float batch -> the layers'
    outputs, the pass stopping at the deepest."""

    def __init__(self, model: nn.Module, layers: tuple[str, ...]):
        super().__init__()
        self.model, self.layers = model, layers

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, ...]:
        return tuple(self.model.taps(x, self.layers))


class OrtTaps:
    """The PanNet's image branch up to ``layers`` in an ONNX Runtime session of ``threads``
    threads: ``(x)`` with ``x`` a normalised (N, 3, H, W) float tensor -> the layers' outputs
    as torch tensors, as ``PanNet.taps`` gives them."""

    def __init__(self, model: nn.Module, layers: tuple[str, ...], image_shape: tuple[int, int, int], threads: int):
        try:
            import onnx  # noqa: F401  (torch's exporter writes the model with it)
            import onnxruntime as ort
        except ImportError as e:
            raise ValueError(f"runtime='onnxruntime': {e.name} is not installed; pip install 'airl[onnx]' "
                             "(onnx and onnxruntime), or give runtime='torch'") from None
        h, w, _ = image_shape
        buf = io.BytesIO()
        with warnings.catch_warnings():
            # The TorchScript exporter: the network is a plain chain of convs, ReLUs and
            # pools, which it exports without the newer exporter's extra dependencies.
            warnings.simplefilter("ignore")
            torch.onnx.export(_Taps(model, layers).eval(), (torch.zeros(1, 3, h, w),), buf, dynamo=False, opset_version=17,
                              input_names=["x"], output_names=list(layers),
                              dynamic_axes={"x": {0: "n"}, **{n: {0: "n"} for n in layers}})
        options = ort.SessionOptions()
        options.intra_op_num_threads, options.inter_op_num_threads = threads, 1
        self._session = ort.InferenceSession(buf.getvalue(), options, providers=["CPUExecutionProvider"])

    def __call__(self, x: torch.Tensor) -> list[torch.Tensor]:
        outs = self._session.run(None, {"x": x.contiguous().numpy()})
        return [torch.from_numpy(o) for o in outs]

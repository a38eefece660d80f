"""AIRL's network up to its tapped layers in ONNX Runtime against torch (issue 34, the costmap
stage): one thread each, one 160x128 image a call, timed in turns in one process, and the
costmaps each gives on rendered frames of the validation tracks compared with torch's (the
pixels that differ, the IoU of the cost pixels, and the share of the car's own lane marked).
With ``--int8 DATA`` also the network quantized to int8 (ONNX Runtime's static quantization,
QDQ, weights per channel, calibrated on 100 frames spread through DATA, the network's
training data). With ``--compile``, also ``torch.compile`` of the same (inductor, compiled once
before the timing). A measurement only: the extractor still runs torch.

    pip install '.[bench]'    # onnx and onnxruntime
    python benches/costmap_ort.py [--calls 300] [--int8 data/looks60k] [--compile] [--markdown docs/results/costmap_stage_ort.md]
"""

import argparse
import io
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from airl import Track
from airl.learning.costmap import CostmapExtractor
from airl.sim import MapExpert, TrackEnv, expert_config
from airl.splits import VALIDATION
from bench_python import cpu_name


class Taps(torch.nn.Module):
    """``PanNet.taps`` as an exportable module (its input already normalised, which
    ``PanNet.normalize`` passes through)."""

    def __init__(self, model: torch.nn.Module, layers: tuple[str, ...]):
        super().__init__()
        self.model, self.layers = model, layers

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, ...]:
        # The class's own method: the bench swaps the instance's taps for each runtime's.
        return tuple(type(self.model).taps(self.model, x, self.layers))


def frames(per_track: int) -> np.ndarray:
    """Camera frames of each validation track in its own look (shift 0), every 25th step of the
    map expert's drive."""
    out = []
    for name in VALIDATION.tracks:
        env = TrackEnv(Track.random(int(name.split(":")[1])), direction="ccw", start=0.0)
        expert = MapExpert(env.track, expert_config(num_samples=256))
        obs, info = env.reset(seed=0)
        for step in range(25 * per_track):
            if step % 25 == 0:
                out.append(obs["image"])
            obs, _, terminated, _, info = env.step(expert(info))
            if terminated:
                break
    return np.stack(out)


def int8_model(model: bytes, ex: CostmapExtractor, data: str) -> bytes:
    """The exported network quantized to int8 by ONNX Runtime (static, QDQ, per-channel int8
    weights, uint8 activations), calibrated on 100 frames spread through ``data``."""
    from onnxruntime.quantization import CalibrationDataReader, QuantFormat, QuantType, quantize_static

    from airl.data.format import DatasetReader

    reader = DatasetReader(data)
    picks = np.linspace(0, len(reader) - 1, min(100, len(reader))).round().astype(np.int64)
    inputs = [ex._normalize(ex._batch(reader[int(i)]["image"])[0].permute(0, 3, 1, 2)).contiguous().numpy() for i in picks]

    class Frames(CalibrationDataReader):
        def __init__(self) -> None:
            self.left = iter(inputs)

        def get_next(self) -> dict | None:
            x = next(self.left, None)
            return None if x is None else {"x": x}

    with tempfile.TemporaryDirectory() as d:
        Path(d, "fp32.onnx").write_bytes(model)
        quantize_static(str(Path(d, "fp32.onnx")), str(Path(d, "int8.onnx")), Frames(), quant_format=QuantFormat.QDQ, per_channel=True,
                        activation_type=QuantType.QUInt8, weight_type=QuantType.QInt8)
        return Path(d, "int8.onnx").read_bytes()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--calls", type=int, default=300, help="timed calls per runtime (default 300)")
    ap.add_argument("--frames", type=int, default=8, help="frames per validation track (default 8)")
    ap.add_argument("--int8", metavar="DATA", help="also the int8 network, calibrated on 100 frames of this dataset")
    ap.add_argument("--compile", action="store_true", help="also torch.compile of the network (inductor; a C++ compiler)")
    ap.add_argument("--markdown", help="also write the table here")
    args = ap.parse_args()
    if args.calls < 10 or args.frames < 1:
        ap.error("--calls: at least 10; --frames: at least 1")
    import onnxruntime as ort

    torch.set_num_threads(1)
    ex = CostmapExtractor("pretrained")
    images = frames(args.frames)
    batch, _ = ex._batch(images[0])
    x = ex._normalize(batch.permute(0, 3, 1, 2)).contiguous()
    buf = io.BytesIO()
    torch.onnx.export(Taps(ex.model, ex.layers).eval(), (x,), buf, dynamo=False, opset_version=17, input_names=["x"])
    options = ort.SessionOptions()
    options.intra_op_num_threads = options.inter_op_num_threads = 1
    sessions = {"onnxruntime": ort.InferenceSession(buf.getvalue(), options, providers=["CPUExecutionProvider"])}
    if args.int8:
        sessions["onnxruntime, int8"] = ort.InferenceSession(int8_model(buf.getvalue(), ex, args.int8), options,
                                                             providers=["CPUExecutionProvider"])

    def ort_taps(session):
        def taps(inputs: torch.Tensor, layers: tuple[str, ...]) -> list[torch.Tensor]:
            assert tuple(layers) == tuple(ex.layers)
            return [torch.from_numpy(a) for a in session.run(None, {"x": inputs.contiguous().numpy()})]
        return taps

    from airl import Camera
    from airl.evaluation.costmap_score import lane

    own_lane = lane(Camera())
    torch_taps = ex.model.taps
    runtimes = {"torch": torch_taps, **{k: ort_taps(v) for k, v in sessions.items()}}
    if args.compile:
        compiled = torch.compile(Taps(ex.model, ex.layers).eval())
        with torch.inference_mode():
            compiled(x)  # compiled here, not in the timing
        runtimes["torch.compile"] = lambda inputs, layers: list(compiled(inputs))
    costmaps = {}
    for runtime, taps in runtimes.items():
        ex.model.taps = taps
        costmaps[runtime] = np.stack([ex(im) for im in images]) >= 0.5
    ex.model.taps = torch_taps
    a = costmaps["torch"]
    change = {}
    for runtime, b in costmaps.items():
        change[runtime] = (float((a != b).mean()), float((a & b).sum() / max((a | b).sum(), 1)), float(b[:, own_lane].mean()))

    xin = x.numpy()
    times = {k: [] for k in costmaps}
    calls = {"torch": lambda: torch_taps(x, ex.layers),
             **{k: (lambda s=s: s.run(None, {"x": xin})) for k, s in sessions.items()}}
    if args.compile:
        calls["torch.compile"] = lambda: compiled(x)
    with torch.inference_mode():
        for _ in range(20):
            for fn in calls.values():
                fn()
        for _ in range(args.calls):
            for name, fn in calls.items():
                t = time.perf_counter()
                fn()
                times[name].append(time.perf_counter() - t)
    med = {k: 1e3 * float(np.median(v)) for k, v in times.items()}
    lines = [f"torch {torch.__version__}, onnxruntime {ort.__version__}, 1 thread each, {cpu_name()}; {ex!r}; the network up to "
             f"{'+'.join(ex.layers)}; medians over {args.calls} calls each, in turns; costmaps on {len(images)} frames of the "
             f"validation tracks, against torch's", "",
             "| runtime | network to the taps | against torch | costmap pixels that differ | IoU of the cost pixels with torch's "
             "| the car's lane marked |", "| --- | --- | --- | --- | --- | --- |"]
    for runtime, (differ, iou, marked) in change.items():
        lines.append(f"| {runtime} | {med[runtime]:.3f} ms | {med[runtime] / med['torch']:.2f} | {100 * differ:.3f} % | {iou:.4f} "
                     f"| {100 * marked:.2f} % |")
    print("\n".join(lines))
    if args.markdown:
        Path(args.markdown).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

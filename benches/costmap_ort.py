"""AIRL's network up to its tapped layers in ONNX Runtime against torch (issue 34, the costmap
stage): one thread each, one 160x128 image a call, timed in turns in one process, and the
costmaps each gives on rendered frames of the validation tracks compared (the pixels that
differ, and the IoU of the cost pixels). A measurement only: the extractor still runs torch.

    pip install '.[bench]'    # onnx and onnxruntime
    python benches/costmap_ort.py [--calls 300] [--markdown docs/results/costmap_stage_ort.md]
"""

import argparse
import io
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
        return tuple(self.model.taps(x, self.layers))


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--calls", type=int, default=300, help="timed calls per runtime (default 300)")
    ap.add_argument("--frames", type=int, default=8, help="frames per validation track (default 8)")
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
    torch.onnx.export(Taps(ex.model, ex.layers).eval(), (x,), buf, dynamo=False, opset_version=17)
    options = ort.SessionOptions()
    options.intra_op_num_threads = options.inter_op_num_threads = 1
    session = ort.InferenceSession(buf.getvalue(), options, providers=["CPUExecutionProvider"])
    feed = session.get_inputs()[0].name

    def ort_taps(inputs: torch.Tensor, layers: tuple[str, ...]) -> list[torch.Tensor]:
        assert tuple(layers) == tuple(ex.layers)
        return [torch.from_numpy(a) for a in session.run(None, {feed: inputs.contiguous().numpy()})]

    torch_taps = ex.model.taps
    costmaps = {}
    for runtime, taps in (("torch", torch_taps), ("onnxruntime", ort_taps)):
        ex.model.taps = taps
        costmaps[runtime] = np.stack([ex(im) for im in images]) >= 0.5
    ex.model.taps = torch_taps
    a, b = costmaps["torch"], costmaps["onnxruntime"]
    differ = float((a != b).mean())
    iou = float((a & b).sum() / max((a | b).sum(), 1))

    xin = x.numpy()
    times = {"torch": [], "onnxruntime": []}
    calls = {"torch": lambda: torch_taps(x, ex.layers), "onnxruntime": lambda: session.run(None, {feed: xin})}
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
             f"validation tracks", "",
             "| runtime | network to the taps | against torch |", "| --- | --- | --- |",
             f"| torch | {med['torch']:.3f} ms | 1.00 |",
             f"| onnxruntime | {med['onnxruntime']:.3f} ms | {med['onnxruntime'] / med['torch']:.2f} |", "",
             f"Costmaps: {100 * differ:.3f} % of the pixels differ; IoU of the cost pixels {iou:.4f}."]
    print("\n".join(lines))
    if args.markdown:
        Path(args.markdown).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

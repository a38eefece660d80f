"""AIRL's costmap stage as the 50 Hz loop runs it (the default extractor, one torch thread,
one 160x128 image a call), split into its parts, as today's code runs it (the input looked
up in ``PanNet.input_table``, the max-pools taken as ``MaxPool2x2`` does in inference) and as
the code before them did (the input's arithmetic, plain ``nn.MaxPool2d``), timed in turns in
one process so that their ratio holds on a machine whose speed drifts. Checks first that both
give the same costmaps, bit for bit. Medians over interleaved calls.

    python benches/costmap_stage.py [--calls 300] [--markdown docs/results/costmap_stage.md]
"""

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from airl.learning import network
from bench_python import cpu_name
from airl.learning.costmap import CostmapExtractor


FAST = network.MaxPool2x2.forward


def arithmetic_normalize(self: network.PanNet, images: torch.Tensor) -> torch.Tensor:
    """``PanNet.normalize`` before the lookup: the arithmetic on every pixel."""
    if images.dtype == torch.uint8:
        if images.shape[-1] == 3 and images.shape[1] != 3:
            images = images.permute(0, 3, 1, 2)
        images = self._arithmetic(images)
    return images


def before(ex: CostmapExtractor, on: bool) -> None:
    """Route ``MaxPool2x2`` through ``nn.MaxPool2d.forward`` and the input through its
    arithmetic (on), or run today's code (off)."""
    network.MaxPool2x2.forward = (lambda self, x: torch.nn.MaxPool2d.forward(self, x)) if on else FAST
    ex._normalize = (lambda images: arithmetic_normalize(ex.model, images)) if on else ex.model.normalize


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--calls", type=int, default=300, help="timed calls per part and build (default 300)")
    ap.add_argument("--markdown", help="also write the table here")
    args = ap.parse_args()
    if args.calls < 10:
        ap.error("--calls: expected at least 10")
    torch.set_num_threads(1)
    ex = CostmapExtractor("pretrained")
    images = np.random.default_rng(0).integers(0, 256, (8, 128, 160, 3), dtype=np.uint8)
    same = []
    for on in (False, True):
        before(ex, on)
        same.append(np.stack([ex(im) for im in images]))
    if not np.array_equal(*same):
        raise SystemExit("today's code and the code before it gave different costmaps")
    image = images[0]
    batch, _ = ex._batch(image)
    x = ex._normalize(batch.permute(0, 3, 1, 2)).contiguous(memory_format=torch.channels_last)

    def network_only() -> None:
        with torch.inference_mode():
            ex.model.taps(x, ex.layers)

    def normalize() -> None:
        ex._normalize(ex._batch(image)[0].permute(0, 3, 1, 2)).contiguous(memory_format=torch.channels_last)

    parts = {"the whole stage (`CostmapExtractor(\"pretrained\")(image)`)": lambda: ex(image),
             f"the network up to {ex.layers[-1]} ({'+'.join(ex.layers)} tapped)": network_only,
             "the input: checks, uint8 to normalised channels-last float": normalize}
    rows, medians = [], []
    for name, fn in parts.items():
        times = {False: [], True: []}
        for on in (False, True):
            before(ex, on)
            for _ in range(20):
                fn()
        for _ in range(args.calls):
            for on in (False, True):
                before(ex, on)
                t = time.perf_counter()
                fn()
                times[on].append(time.perf_counter() - t)
        before(ex, False)
        fast, plain = (1e3 * float(np.median(times[k])) for k in (False, True))
        medians.append((fast, plain))
        rows.append(f"| {name} | {fast:.3f} ms | {plain:.3f} ms | {fast / plain:.2f} |")
        print(rows[-1], flush=True)
    rest = [medians[0][k] - medians[1][k] - medians[2][k] for k in (0, 1)]
    rows.append(f"| the rest: kernel means, resizes, scaling, threshold (the whole less the two above) | {rest[0]:.3f} ms | "
                f"{rest[1]:.3f} ms | - |")
    lines = [f"torch {torch.__version__}, 1 thread, {cpu_name()}; {ex!r}; medians over "
             f"{args.calls} calls each, the two builds in turns; costmaps bit-identical on 8 images", "",
             "| part | today (`input_table`, `MaxPool2x2`) | before (the input's arithmetic, `nn.MaxPool2d`) | ratio |", "| --- | --- | --- | --- |", *rows]
    print("\n".join(lines))
    if args.markdown:
        Path(args.markdown).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()

"""Forward against backward (LRP-epsilon) heatmaps of the bundled network: time per image,
single images as in the 50 Hz loop (the best of 3 per frame, median over frames), and the
heatmap mass on border pixels, on the held-out episode of a Track A dataset (README,
"Forward against backward heatmaps").

    airl collect --out data/A20k --tracks A --frames 20000 --seed 0
    python research/forward_vs_lrp.py --data data/A20k --out docs/results/forward_vs_backward.json
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path


def main() -> int:
    import torch

    import airl
    from airl.learning.analysis import forward_vs_backward

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True, help="a dataset; its last episode is the held-out set")
    ap.add_argument("--frames", type=int, default=32, help="held-out frames (default 32)")
    ap.add_argument("--layer", default="conv6", help="default conv6, the paper's 40x32")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default 1, as the drive loop)")
    ap.add_argument("--out", required=True, help="the JSON file to write")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    result = forward_vs_backward(airl.pretrained("pan-cpu-A"), args.data, count=args.frames, layer=args.layer)
    record = {"model": "bundled pan-cpu-A (airl.pretrained('pan-cpu-A'))", "data": args.data, "frames": args.frames, "layer": args.layer,
              "torch_threads": args.threads, "torch": torch.__version__, "cpu": platform.processor() or platform.machine(),
              "heatmaps": result}
    Path(args.out).write_text(json.dumps(record, indent=1) + "\n")
    for name, r in result.items():
        print(f"{name:15s} {r['ms_per_image']:6.2f} ms per image  border mass {r['border_mass']:.3f}  lift {r['lift']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

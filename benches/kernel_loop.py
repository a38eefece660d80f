"""How close MPPI's rollout loop runs to the cores' limit (README, "Speed"): profiles
``Mppi.command`` in image mode (K=2048, T=60) with ``perf``, walks the hot path of the
compiled rollout loop once around (one time step of two groups of 8 rollouts), and counts
its instructions by kind. With the measured time per command it gives the instructions per
sample-step, the instructions per cycle, and the ratio to the vector ports' peak.

This machine's VM exposes no hardware counters, so the count is static (the instructions on
the path the samples mark hot) and the cycles come from the wall time at the nominal clock.

    python benches/kernel_loop.py [--models kinematic dynamic] [--simd avx2] [--markdown F]
"""

from __future__ import annotations

import argparse
import collections
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

K, T = 2048, 60
SYMBOL = "airl::mppi::Context::optimise::{{closure}}"
# Golden Cove (this machine's Xeon): three vector ALU ports (0, 1, 5), each 8 lanes of f32 on
# 256-bit registers; no operation is fused here, so a multiply-add is two of them.
VECTOR_PORTS = 3

WORKLOAD = """
import sys, time, numpy as np, airl
from airl import Mppi, MppiConfig, BicycleModel, Camera
cam = Camera(); cm = np.zeros((cam.height, cam.width), np.float32)
m = Mppi(MppiConfig(), BicycleModel(sys.argv[1]), camera=cam)
s = np.array([0, 0, 0, 0.0, 5.0, 0, 0])
for _ in range(20): m.command(s, cm)
ts = []
for _ in range(int(sys.argv[2])):
    t0 = time.perf_counter(); m.command(s, cm); ts.append(time.perf_counter() - t0)
print(m.simd if hasattr(m, "simd") else "?", float(np.median(ts)))
"""


def annotate(model: str, calls: int, simd: str) -> tuple[list[tuple[int, float, str, str]], float, float]:
    """The hot function's instructions (address, sample %, mnemonic, operands), its share of
    all samples, and the median seconds per command."""
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "perf.data"
        env = dict(os.environ, AIRL_SIMD=simd)
        out = subprocess.run(["perf", "record", "-q", "-o", str(data), sys.executable, "-c", WORKLOAD, model, str(calls)],
                             env=env, check=True, capture_output=True, text=True).stdout.split()
        seconds = float(out[-1])
        symbol = f"{SYMBOL}::{simd}"
        report = subprocess.run(["perf", "report", "-i", str(data), "--no-children", "--stdio", "--percent-limit", "0.5"],
                                check=True, capture_output=True, text=True).stdout
        share = next((float(line.split("%")[0]) for line in report.splitlines() if symbol in line and "%" in line), 0.0)
        text = subprocess.run(["perf", "annotate", "-i", str(data), "--stdio", "-s", symbol],
                              check=True, capture_output=True, text=True).stdout
    ins = []
    for line in text.splitlines():
        m = re.match(r"\s+([0-9.]+)\s*:\s+([0-9a-f]+):\s+(\S+)\s*(.*)", line)
        if m:
            ins.append((int(m.group(2), 16), float(m.group(1)), m.group(3), m.group(4)))
    if not ins:
        raise SystemExit(f"perf annotate found no instructions of {symbol}")
    return ins, share / 100.0, seconds


def hot_path(ins: list[tuple[int, float, str, str]]) -> list[tuple[int, float, str, str]]:
    """One trip around the loop the samples mark hot: from the head of the backward branch
    whose range holds the most samples, following at each branch the successor whose next
    instructions hold more samples, back to the head."""
    index = {a: i for i, (a, *_) in enumerate(ins)}

    def target(arg: str) -> int | None:
        m = re.match(r"([0-9a-f]+)\s", arg + " ")
        t = int(m.group(1), 16) if m else None
        return t if t in index else None

    def heat(i: int) -> float:
        return sum(p for _, p, _, _ in ins[i : i + 24])

    best, head = -1.0, None
    for i, (a, _, op, arg) in enumerate(ins):
        t = target(arg) if op.startswith("j") else None
        if t is not None and t < a:
            mass = sum(p for _, p, _, _ in ins[index[t] : i + 1])
            if mass > best:
                best, head = mass, index[t]
    if head is None:
        raise SystemExit("no loop found")
    # At a branch, the hotter successor not yet on the path (an inner loop that runs once, as
    # the substeps' with one substep, is left by its exit).
    path, seen, i = [], set(), head
    while i < len(ins) and i not in seen:
        seen.add(i)
        a, p, op, arg = ins[i]
        path.append(ins[i])
        t = target(arg) if op.startswith("j") else None
        if op == "jmp":
            nxt = [index[t]] if t is not None else []
        elif t is not None:
            nxt = sorted([index[t], i + 1], key=heat, reverse=True)
        else:
            nxt = [i + 1]
        if head in nxt:
            break
        nxt = [j for j in nxt if j not in seen]
        if not nxt:
            break
        i = nxt[0]
    return path


def kind(op: str, arg: str) -> str:
    memory = "(%r" in arg
    if op.startswith("j") or op in ("cmp", "test"):
        return "branch"
    if op == "vbroadcastss":
        return "constant load"
    if op.startswith("vmov") or op.startswith("vextract") or op.startswith("vinsert"):
        if memory:
            return "load/store"
        if op.startswith("vmov"):
            return "register move"
    if op.startswith("v") and (op.endswith("ps") or op.endswith("ss")) and not op.startswith("vp"):
        return "vector f32"
    if op.startswith("v"):
        return "vector int/shuffle"
    return "scalar"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--models", nargs="+", default=["kinematic", "dynamic"])
    ap.add_argument("--simd", default="avx2")
    ap.add_argument("--calls", type=int, default=1500)
    ap.add_argument("--ghz", type=float, default=None, help="the clock (default: /proc/cpuinfo's)")
    ap.add_argument("--markdown")
    args = ap.parse_args()
    ghz = args.ghz or _ghz()
    trip, width = 16, 8  # a trip: two groups of 8 rollouts, one time step; 8 lanes a register
    lines = [f"{_cpu()}, {ghz:.2f} GHz nominal; image mode, K={K}, T={T}, 2 threads, SIMD path {args.simd}; "
             f"`python benches/kernel_loop.py --simd {args.simd}` ({time.strftime('%Y-%m-%d')})", "",
             "| model | command (ms) | the loop's share of the samples | instructions per trip (16 sample-steps) | f32 lane-operations per sample-step | cycles per trip | instructions per cycle | vector ports busy (of 3) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    by_kind: dict[str, collections.Counter] = {}
    for model in args.models:
        ins, share, seconds = annotate(model, args.calls if model == "kinematic" else max(args.calls // 5, 100), args.simd)
        path = hot_path(ins)
        kinds = collections.Counter(kind(op, arg) for _, _, op, arg in path)
        n = len(path)
        cycles = seconds * share * 2 * ghz * 1e9 / (K * T / trip)  # both cores, the loop's share
        vector = kinds["vector f32"] + kinds["vector int/shuffle"]  # what needs a vector port
        flops = kinds["vector f32"] * width / trip
        lines.append(f"| {model} | {seconds * 1e3:.3f} | {share:.0%} | {n} | {flops:.0f} | {cycles:.0f} | {n / cycles:.2f} | {vector / cycles / VECTOR_PORTS:.0%} |")
        print(lines[-1], "   ", dict(kinds), flush=True)
        by_kind[model] = kinds
    names = sorted({k for c in by_kind.values() for k in c})
    lines += ["", "Instructions per trip by kind:", "", "| model | " + " | ".join(names) + " |", "| --- |" + " --- |" * len(names)]
    lines += [f"| {m} | " + " | ".join(str(c[k]) for k in names) + " |" for m, c in by_kind.items()]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.markdown:
        Path(args.markdown).write_text(text)
    return 0


def _ghz() -> float:
    for line in open("/proc/cpuinfo"):
        if line.startswith("cpu MHz"):
            return float(line.split(":")[1]) / 1000.0
    return 2.6


def _cpu() -> str:
    names = [line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")]
    return f"{names[0]}, {len(names)} cores" if names else "?"


if __name__ == "__main__":
    raise SystemExit(main())

"""Where the core crate's build time goes, by function: LLVM's own time trace, summed.

    RUSTC_BOOTSTRAP=1 cargo rustc -p airl --release --lib -- -Z llvm-time-trace
    python benches/llvm_time.py target/release/deps/airl-*.llvm_timings.json --markdown FILE

(``-Z llvm-time-trace`` is an unstable rustc flag; RUSTC_BOOTSTRAP=1 lets the stable
toolchain take it, for this measurement only.) The table sums the function-level passes by
the function they ran on (a loop pass counts for the function holding the loop) and names
the three most expensive passes.
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _report import emit  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("trace", type=Path, help="a .llvm_timings.json written by -Z llvm-time-trace, or a folder: its newest one")
    p.add_argument("--top", type=int, default=8, help="functions to list (default 8)")
    p.add_argument("--markdown", type=Path)
    args = p.parse_args()
    if args.trace.is_dir():
        found = sorted(args.trace.glob("*.llvm_timings.json"), key=lambda f: f.stat().st_mtime)
        if not found:
            p.error(f"{args.trace}: no .llvm_timings.json in it")
        args.trace = found[-1]
    data = json.loads(args.trace.read_text())
    events = [e for e in (data["traceEvents"] if isinstance(data, dict) else data) if e.get("ph") == "X"]
    # The outermost pass of a module's pipeline: one per codegen unit (and per unit again in
    # thin local LTO's pipeline), so the sum is LLVM's whole optimisation time, on all cores.
    pipelines = [e["dur"] for e in events if e["name"] == "ModuleInlinerWrapperPass"]
    total, largest = sum(pipelines), max(pipelines, default=0.0)
    by_function: dict[str, float] = collections.defaultdict(float)
    by_pass: dict[tuple[str, str], float] = collections.defaultdict(float)
    loops: dict[str, int] = collections.Counter()
    for e in events:
        detail = e.get("args", {}).get("detail", "")
        if "Total" in e["name"] or e["name"] == "OptFunction" or e["name"].startswith(
                ("PassManager", "FunctionToLoopPassAdaptor", "CGSCCToFunctionPassAdaptor")):
            continue
        function = detail.split(" in function ")[-1] if detail else ""
        if not function.startswith("_R"):
            continue
        by_function[function] += e["dur"]
        by_pass[(function, e["name"])] += e["dur"]
        if e["name"] == "LoopRotatePass":
            loops[function] += 1
    rows = sorted(by_function.items(), key=lambda kv: -kv[1])[: args.top]
    lines = [f"# LLVM's time by function: `{args.trace.name}`", "",
             f"`python benches/llvm_time.py {args.trace.name}`: the optimisation pipeline took {total / 1e6:.0f} s in all "
             f"({len(pipelines)} module pipelines, the longest {largest / 1e6:.0f} s), of which "
             f"the passes run on the {len(rows)} functions below sum to {sum(us for _, us in rows) / 1e6:.0f} s (a pass nested in another counts in both).", "",
             "| function (mangled) | seconds | loops rotated | its costliest passes |", "| --- | --- | --- | --- |"]
    for function, us in rows:
        passes = sorted(((n, t) for (f, n), t in by_pass.items() if f == function), key=lambda x: -x[1])[:3]
        lines.append(f"| `{function[:90]}` | {us / 1e6:.1f} | {loops[function]} | "
                     + ", ".join(f"{n} {t / 1e6:.0f} s" for n, t in passes) + " |")
    emit("\n".join(lines) + "\n", str(args.markdown) if args.markdown else None)


if __name__ == "__main__":
    main()

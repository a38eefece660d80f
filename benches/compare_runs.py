"""Are two evaluations' runs the same? For refactors that must not change behaviour: every
run present in both ``runs.csv`` files must agree on its outcome (distance, progress, laps,
crash, time, cross-track errors, faults), the latencies aside.

    airl eval --out /tmp/before --methods airl acp e2e expert oracle airl:conv4:adaptive \
        --tracks A C random:7 --attempts 1 --laps 0.15        # on the old commit
    airl eval --out /tmp/after ...                              # the same, on the new one
    python benches/compare_runs.py /tmp/before/runs.csv /tmp/after/runs.csv

Exits 1 and lists the runs that differ, or that one file lacks.
"""

from __future__ import annotations

import argparse
import csv
import sys

OUTCOME = ["seed", "distance", "progress", "laps", "crashed", "seconds", "mean_cross_track", "max_cross_track", "faults", "safe_stops"]


def load(path: str) -> dict:
    with open(path, newline="") as f:
        return {(r["method"], r["track"], r.get("shift", "0"), r["direction"], r["attempt"]): r for r in csv.DictReader(f)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("before")
    ap.add_argument("after")
    args = ap.parse_args()
    a, b = load(args.before), load(args.after)
    bad = 0
    for key in sorted(set(a) | set(b)):
        if key not in a or key not in b:
            print(f"{key}: only in {'before' if key in a else 'after'}")
            bad += 1
            continue
        diff = [(c, a[key][c], b[key][c]) for c in OUTCOME if a[key][c] != b[key][c]]
        if diff:
            print(f"{key}: {diff}")
            bad += 1
    methods = sorted({k[0] for k in a})
    print(f"{len(a)} runs before, {len(b)} after, methods {', '.join(methods)}: {bad} differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

#!/bin/bash
# The clearance term's criterion figures in one run beside the plain and the footprint
# commands: the command with and without the term (the footprint command with its default
# stride; the plain one at strides 1, 2 and 4), and the term alone (its grid and transform,
# then its lookups, on one thread).
# bash benches/bench_clearance.sh docs/results/bench_clearance.txt [--quick]
set -euo pipefail
out=$1
quick=${2:-}
cpu=$(cd "$(dirname "$0")" && python3 -c "from _report import cpu; print(cpu())")
{
  echo "# cargo bench --bench mppi -- $quick 'image_K2048_T60/kinematic|footprint|clearance' (default build, its default SIMD path), $(date +%F), $(nproc) cores, $cpu"
  cargo bench --bench mppi -- $quick 'image_K2048_T60/kinematic|footprint|clearance'
} > "$out"

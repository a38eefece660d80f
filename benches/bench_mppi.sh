#!/bin/bash
# MPPI's criterion figures into one file (README, "Speed"): the default build on the SIMD path
# it picks, then the same build forced onto every path this CPU has (AIRL_SIMD).
# bash benches/bench_mppi.sh docs/results/bench_mppi.txt [--quick]
set -euo pipefail
out=$1
quick=${2:-}
paths=$(python3 -c "import airl; print(' '.join(airl.build_info()['simd_supported']))")
{
  echo "# cargo bench --bench mppi (default build, its default SIMD path), $(date +%F), $(nproc) cores"
  echo "# this CPU's SIMD paths: $paths"
  cargo bench --bench mppi -- $quick
  for p in $paths; do
    echo "# AIRL_SIMD=$p cargo bench --bench mppi -- 'image_K2048_T60/|footprint' (default build, forced onto $p)"
    AIRL_SIMD=$p cargo bench --bench mppi -- $quick 'image_K2048_T60/|footprint'
  done
} > "$out"

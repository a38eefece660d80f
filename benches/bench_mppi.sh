#!/bin/bash
# MPPI's criterion figures, the default build and the opt-in native one, into one file
# (README, "Speed"): bash benches/bench_mppi.sh docs/results/bench_mppi.txt [--quick]
set -euo pipefail
out=$1
quick=${2:-}
{
  echo "# cargo bench --bench mppi (default build), $(date +%F), $(nproc) cores"
  cargo bench --bench mppi -- $quick
  echo "# RUSTFLAGS=\"-C target-cpu=native\" CARGO_TARGET_DIR=target/native cargo bench --bench mppi -- 'image_K2048_T60/|footprint' (opt-in native build)"
  RUSTFLAGS="-C target-cpu=native" CARGO_TARGET_DIR=target/native cargo bench --bench mppi -- $quick 'image_K2048_T60/|footprint'
} > "$out"

#!/usr/bin/env bash
# Back-to-back throughput comparison of the `fluid` example with LAMMPS on the same systems
# (../shared/peers/lammps). Usage: scripts/compare-lammps.sh [REPEATS] [THREADS]
# Prints one line per run: system, engine, atom-steps per second, temperature, pressure.
set -euo pipefail
cd "$(dirname "$0")/.."
repeats=${1:-2}
threads=${2:-1}
peers=../shared/peers/lammps
cargo build --release --example fluid >&2
fluid=${CARGO_TARGET_DIR:-target}/release/examples/fluid
ours() { "$fluid" "$@" --threads "$threads" 2>/dev/null | sed -n 's/^summary //p'; }
theirs() {
  "$peers/run.sh" "$@" "$threads" | awk '
    /^Performance/ { perf = $0 }
    /^MEAN/ { mean = $0 }
    END { sub(/.*timesteps\/s, /, "", perf); print perf " | " mean }'
}
for _ in $(seq "$repeats"); do
  echo "2d L=40 dpd    $(ours --box 40 --steps 2000 --equil 200)"
  echo "2d L=40 lammps $(theirs fluid2d.in 40 2000)"
  echo "3d L=20 dpd    $(ours --dim 3 --box 20 --s 2 --a 25 --density 3 --dt 0.04 --steps 1000 --equil 200)"
  echo "3d L=20 lammps $(theirs fluid3d.in 20 1000)"
done

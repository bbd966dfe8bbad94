#!/usr/bin/env bash
# The working tree against a commit on this machine: both builds of the `fluid` and
# `suspension` examples run in turn, round after round, so that a slow spell of a shared machine
# falls on both alike. Usage: scripts/compare-commits.sh COMMIT [ROUNDS]
#
# Prints, per system, the median throughput of each build (katom-step/s, one thread), their
# ratio (tree / commit), whether the final state hashes agree, and the user-space instructions
# of a short run of each (perf stat where the CPU counters are readable, otherwise valgrind's
# callgrind; INSTRUCTIONS=0 skips them). A system that COMMIT's examples cannot run (a flag it
# does not know) is marked n/a.
#
# COMMIT is built in its own worktree with its own target directory, under
# ${COMPARE_DIR:-target/compare}/SHA (kept for the next comparison with the same commit); the
# working tree with ${CARGO_TARGET_DIR:-target}.
set -euo pipefail
cd "$(dirname "$0")/.."
commit=${1:?usage: scripts/compare-commits.sh COMMIT [ROUNDS]}
rounds=${2:-5}
sha=$(git rev-parse --verify "$commit^{commit}")
base=${COMPARE_DIR:-target/compare}/$sha
mkdir -p "$base"
base=$(cd "$base" && pwd)
[ -d "$base/src" ] || git worktree add --detach "$base/src" "$sha" >&2
examples=(--example fluid --example suspension)
# The commit may have no suspension example yet.
(cd "$base/src" && export CARGO_TARGET_DIR="$base/target" &&
  { cargo build --release "${examples[@]}" 2>/dev/null || cargo build --release --example fluid; } >&2)
cargo build --release "${examples[@]}" >&2
tree_bin=${CARGO_TARGET_DIR:-target}/release/examples
base_bin=$base/target/release/examples

# name | example | arguments of the timed run (the short run for instructions: STEPS and
# EQUIL replaced).
systems=(
  "2d|fluid|--box 40 --steps 1000 --equil 100"
  "3d|fluid|--dim 3 --box 20 --s 2 --a 25 --density 3 --dt 0.04 --steps 300 --equil 50"
  "2d-sheared|fluid|--box 40 --steps 1000 --equil 100 --shear-rate 0.1"
  "2d-suspension|suspension|--box 40 --density 9 --phi 0.3 --steps 500 --equil 100"
)

# One run: prints "katom-step/s state-hash", or "n/a" if the build cannot run it.
run() {
  local bin=$1 args=$2 line
  [ -x "$bin" ] || { echo n/a; return; }
  # shellcheck disable=SC2086
  line=$("$bin" $args --threads 1 2>/dev/null | sed -n 's/^summary //p') || true
  [ -n "$line" ] || { echo n/a; return; }
  echo "$(sed 's/.*katom_steps_per_s=\([^ ]*\).*/\1/' <<<"$line")" \
    "$(sed 's/.*state_hash=\([^ ]*\).*/\1/' <<<"$line")"
}

median() { sort -g | awk '{ v[NR] = $1 } END { if (NR == 0) print "n/a"; else if (NR % 2) print v[(NR + 1) / 2]; else print (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

# User-space instructions of a short run (20 + 10 steps).
instructions() {
  local bin=$1 args=$2 out
  [ "${INSTRUCTIONS:-1}" = 0 ] && { echo -; return; }
  [ -x "$bin" ] || { echo n/a; return; }
  args=$(sed -E 's/--steps [0-9]+/--steps 20/; s/--equil [0-9]+/--equil 10/' <<<"$args")
  # shellcheck disable=SC2086
  if out=$(perf stat -x, -e instructions:u "$bin" $args --threads 1 2>&1 >/dev/null) &&
    grep -q '^[0-9]' <<<"$(grep instructions <<<"$out")"; then
    grep instructions <<<"$out" | cut -d, -f1
  elif command -v valgrind >/dev/null; then
    # shellcheck disable=SC2086
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" $args --threads 1 2>&1 >/dev/null |
      sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
  else
    echo n/a
  fi
}

declare -A tree_runs base_runs tree_hash base_hash
for round in $(seq "$rounds"); do
  for system in "${systems[@]}"; do
    IFS='|' read -r name example args <<<"$system"
    # Alternate which build goes first.
    order=(tree base)
    [ $((round % 2)) = 0 ] && order=(base tree)
    for which in "${order[@]}"; do
      bin=$tree_bin/$example
      [ "$which" = base ] && bin=$base_bin/$example
      read -r speed hash <<<"$(run "$bin" "$args")"
      echo "round $round $name $which $speed ${hash:-}" >&2
      [ "$speed" = n/a ] && continue
      if [ "$which" = tree ]; then
        tree_runs[$name]+="$speed "
        tree_hash[$name]=$hash
      else
        base_runs[$name]+="$speed "
        base_hash[$name]=$hash
      fi
    done
  done
done

printf '%-14s %10s %10s %7s %6s %14s %14s %7s\n' system tree "${sha:0:7}" ratio hashes \
  "instr tree" "instr ${sha:0:7}" ratio
for system in "${systems[@]}"; do
  IFS='|' read -r name example args <<<"$system"
  t=$(tr ' ' '\n' <<<"${tree_runs[$name]:-}" | grep . | median)
  b=$(tr ' ' '\n' <<<"${base_runs[$name]:-}" | grep . | median)
  ratio=n/a
  [ "$t" != n/a ] && [ "$b" != n/a ] && ratio=$(awk -v t="$t" -v b="$b" 'BEGIN { printf "%.3f", t / b }')
  same=n/a
  [ -n "${base_hash[$name]:-}" ] && same=$([ "${tree_hash[$name]:-}" = "${base_hash[$name]}" ] && echo same || echo DIFFER)
  it=$(instructions "$tree_bin/$example" "$args")
  ib=n/a
  [ "$b" != n/a ] && ib=$(instructions "$base_bin/$example" "$args")
  iratio=n/a
  [[ $it =~ ^[0-9]+$ && $ib =~ ^[0-9]+$ ]] && iratio=$(awk -v t="$it" -v b="$ib" 'BEGIN { printf "%.3f", t / b }')
  printf '%-14s %10s %10s %7s %6s %14s %14s %7s\n' "$name" "$t" "$b" "$ratio" "$same" "$it" "$ib" "$iratio"
done

#!/usr/bin/env bash
# The cross-model chain step (corner90_kinematic on 40 intervals -> the
# relaxed dynamic problem on 40 intervals) from 13 initial barrier
# parameters: prints the iterations of each solve and their total.
#
#   bench/cross_model_sweep.sh [BIN] [PROBLEM] [extra vdm solve options]
#   bench/cross_model_sweep.sh target/release/vdm corner90_lsd_relaxed
#   bench/cross_model_sweep.sh /work/target-ipopt/release/vdm corner90_open_relaxed --solver ipopt
#
# Run from the repository's root (docs/performance.md, session 7).
set -euo pipefail
BIN=${1:-target/release/vdm}
PROBLEM=${2:-corner90_lsd_relaxed}
shift $(( $# < 2 ? $# : 2 ))
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
"$BIN" solve models/corner90.vdm --problem corner90_kinematic --quiet --out "$DIR/kin40.json" >/dev/null
total=0
line="$PROBLEM"
for mu in 1e-3 5e-4 2e-4 1e-4 5e-5 2e-5 1e-5 5e-6 2e-6 1e-6 5e-7 2e-7 1e-7; do
  result=$("$BIN" solve models/corner90.vdm --problem "$PROBLEM" --nodes 40 --guess "$DIR/kin40.json" \
    --mu-init "$mu" --max-iter 1000 --quiet "$@" --out "$DIR/step.json" 2>&1 \
    | sed -nE 's/^\[[0-9]+\/[0-9]+\] [a-z0-9_]+: ([a-z_ ]+) after ([0-9]+) iterations.*/\1:\2/p' | tail -1)
  line="$line $result"
  total=$(( total + ${result##*:} ))
done
echo "$line (total $total)"

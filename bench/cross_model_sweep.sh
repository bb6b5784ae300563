#!/usr/bin/env bash
# A solve that changes model, from 13 initial barrier parameters: by
# default the chain's cross-model step (corner90_kinematic on 40 intervals
# -> the relaxed dynamic problem on 40 intervals); with NODES=200 and a
# stated problem, the bench's "from seed" solve (the kinematic solution on
# 200 intervals -> corner90_lsd or corner90_open). Prints the iterations of
# each solve and their total.
#
#   bench/cross_model_sweep.sh [BIN] [PROBLEM] [extra vdm solve options]
#   bench/cross_model_sweep.sh target/release/vdm corner90_lsd_relaxed
#   bench/cross_model_sweep.sh /work/target-ipopt/release/vdm corner90_open_relaxed --solver ipopt
#   NODES=200 bench/cross_model_sweep.sh target/release/vdm corner90_lsd
#   FILE=variant.vdm bench/cross_model_sweep.sh    # another corner90 file
#
# Run from the repository's root (docs/performance.md).
set -euo pipefail
BIN=${1:-target/release/vdm}
PROBLEM=${2:-corner90_lsd_relaxed}
shift $(( $# < 2 ? $# : 2 ))
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
FILE=${FILE:-models/corner90.vdm}
NODES=${NODES:-40}
"$BIN" solve "$FILE" --problem corner90_kinematic --nodes "$NODES" --quiet --out "$DIR/kin.json" >/dev/null
total=0
line="$PROBLEM"
for mu in 1e-3 5e-4 2e-4 1e-4 5e-5 2e-5 1e-5 5e-6 2e-6 1e-6 5e-7 2e-7 1e-7; do
  result=$("$BIN" solve "$FILE" --problem "$PROBLEM" --nodes "$NODES" --guess "$DIR/kin.json" \
    --mu-init "$mu" --max-iter 1000 --quiet "$@" --out "$DIR/step.json" 2>&1 \
    | sed -nE 's/^\[[0-9]+\/[0-9]+\] [a-z0-9_]+: ([a-z_ ]+) after ([0-9]+) iterations.*/\1:\2/p' | tail -1 || true)
  line="$line $result"
  n=${result##*:}
  total=$(( total + ${n:-0} ))  # a failed solve counts its iterations too
done
echo "$line (total $total)"

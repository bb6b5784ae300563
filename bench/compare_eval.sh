#!/usr/bin/env bash
# vdm's compiled (and interpreted) residual / Jacobian / Hessian of one point of
# four_wheel_lsd against CasADi's generated C (gcc -O3 -march=native).
# Usage: bench/compare_eval.sh            (env: RUNS=5 CALLS=200000 OUT=<dir>)
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-/work/target-bench}
MODEL=four_wheel_lsd
RUNS=${RUNS:-5}
CALLS=${CALLS:-200000}
OUT=${OUT:-$(mktemp -d /tmp/compare_eval.XXXX)}
mkdir -p "$OUT"

cargo build --quiet --release -p vdm-models --example eval_point
BIN=$CARGO_TARGET_DIR/release/examples/eval_point
"$BIN" $MODEL > "$OUT/point.json"
for i in $(seq "$RUNS"); do
    "$BIN" $MODEL --time "$CALLS" > "$OUT/vdm_$i.json"
    "$BIN" $MODEL --time $((CALLS / 10)) --interpreted > "$OUT/interp_$i.json"
done
python3 bench/casadi/four_wheel.py --point "$OUT/point.json" --calls "$CALLS" --runs "$RUNS" \
    --build "$OUT/casadi" > "$OUT/casadi.json" || { cat "$OUT/casadi.json"; exit 1; }
echo "gcc $(gcc -dumpfullversion), casadi $(python3 -c 'import casadi; print(casadi.__version__)'), $(nproc) cores; results in $OUT"
python3 bench/table.py "$OUT"

#!/usr/bin/env bash
# vdm's compiled (and interpreted) residual / Jacobian / Hessian of one point of
# four_wheel_lsd against CasADi's generated C (gcc -O3 -march=native).
# Each run times vdm compiled, vdm interpreted and CasADi one after the other,
# so that load changes on a shared machine hit all three alike.
# Usage: bench/compare_eval.sh    (env: RUNS=5 CALLS=200000 OUT=<dir>, CASADI_OPTS=--no-cse)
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
    python3 bench/casadi/four_wheel.py --point "$OUT/point.json" --calls "$CALLS" ${CASADI_OPTS:-} \
        --build "$OUT/casadi" > "$OUT/casadi_$i.json" || { cat "$OUT/casadi_$i.json"; exit 1; }
done
echo "gcc $(gcc -dumpfullversion), casadi $(python3 -c 'import casadi; print(casadi.__version__)'), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg); results in $OUT"
python3 bench/table.py "$OUT"

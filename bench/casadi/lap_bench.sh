#!/usr/bin/env bash
# The Catalunya lap side by side, interleaved: ROUNDS rounds (default 3) of
#   1. vdm's solver on catalunya_lsd's last step (930 intervals) from
#      guess_from(SEED) (vdm_nlp_eval --solve: the solver call alone, and the
#      same through `vdm solve --guess SEED`, which solves that step alone,
#      whole process);
#   2. CasADi + IPOPT on the same NLP from the same point (lap.py: the
#      solver(...) call alone, with building the NLP, and the whole process);
#   3. vdm's whole chain of catalunya_lsd from no guess (`vdm solve`, whole
#      process, /usr/bin/time).
# One JSON object per line on standard output; the load average before each round.
#
#   bench/casadi/lap_bench.sh VDM VDM_NLP_EVAL SEED.json [ROUNDS] > lap_bench.jsonl
#
# SEED.json: `vdm solve models/laps.vdm --problem catalunya_lsd --nodes 465 --out SEED.json`.
set -euo pipefail
VDM=$1 EVAL=$2 SEED=$3 ROUNDS=${4:-3}
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
wall() { # wall seconds and exit code of a whole process: "seconds rc"
    local rc=0
    /usr/bin/time -f "%e" -o "$TMP/t" "$@" > "$TMP/out" 2> "$TMP/err" || rc=$?
    echo "$(cat "$TMP/t") $rc"
}
for r in $(seq 1 "$ROUNDS"); do
    load=$(cut -d' ' -f1 /proc/loadavg)
    echo "{\"round\": $r, \"load_average\": $load}"
    # vdm, the solver call alone
    echo "{\"round\": $r, \"what\": \"vdm solver call\", \"result\": $("$EVAL" --solve "$ROOT/models/laps.vdm" catalunya_lsd "$SEED")}"
    # vdm, the same step through the command line, whole process
    read -r s rc < <(wall "$VDM" solve "$ROOT/models/laps.vdm" --problem catalunya_lsd \
        --guess "$SEED" --quiet --out "$TMP/step.json")
    T=$(python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(d['final_time'], d['iterations'], d['status'])" "$TMP/step.json")
    echo "{\"round\": $r, \"what\": \"vdm solve --guess, one step, whole process\", \"seconds\": $s, \"rc\": $rc, \"T_iterations_status\": \"$T\"}"
    # CasADi + IPOPT, same NLP, same start
    read -r s rc < <(wall python3 "$HERE/lap.py" --eval "$EVAL" --guess "$SEED")
    echo "{\"round\": $r, \"what\": \"CasADi + IPOPT\", \"process_seconds\": $s, \"rc\": $rc, \"result\": $(tr -d '\n' < "$TMP/out")}"
    # vdm's whole chain from no guess
    read -r s rc < <(wall "$VDM" solve "$ROOT/models/laps.vdm" --problem catalunya_lsd --quiet \
        --out "$TMP/lap.json")
    T=$(python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(d['final_time'], sum(c['iterations'] for c in d['chain']), d['status'])" "$TMP/lap.json")
    echo "{\"round\": $r, \"what\": \"vdm solve, whole chain, whole process\", \"seconds\": $s, \"rc\": $rc, \"T_chain_iterations_status\": \"$T\"}"
done

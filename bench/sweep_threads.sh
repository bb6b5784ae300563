#!/bin/sh
# Times a study on one and on two threads side by side (docs/studies.md,
# "Measurements"): each run first removes its output folder, so that no run
# resumes the points of another.
#
#   bench/sweep_threads.sh [VDM] [STUDY.toml] [RUNS]
#
# VDM defaults to target/release/vdm, STUDY to studies/corner90_mass_gear.toml,
# RUNS to 5. Needs farm-bench (or time each `run N DIR` line by hand).
set -eu
case "${1:-}" in
run)
    # run THREADS DIR VDM STUDY: one fresh run of the study.
    rm -rf "$3"
    exec "$4" sweep "$5" --threads "$2" --quiet --out "$3"
    ;;
esac
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
vdm=$(realpath "${1:-$root/target/release/vdm}")
study=$(realpath "${2:-$root/studies/corner90_mass_gear.toml}")
runs=${3:-5}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
farm-bench -n "$runs" --timeout 900 \
    --vs "$here/sweep_threads.sh run 1 $tmp/one $vdm $study" \
    -- "$here/sweep_threads.sh" run 2 "$tmp/two" "$vdm" "$study"

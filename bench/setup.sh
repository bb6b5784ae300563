#!/usr/bin/env bash
# Installs what the side-by-side benchmarks need beyond cargo, then builds vdm
# with the `ipopt` feature so that `vdm bench` also runs vdm + IPOPT:
#   - CasADi (pip; it ships IPOPT 3.14 with MUMPS) for bench/casadi/*.py,
#   - Debian's coinor-libipopt-dev (IPOPT + MUMPS) for `--features ipopt`.
# The default build needs neither. Usage: bench/setup.sh, then
#   ./target/release/vdm bench --runs 3
# Env: CARGO_TARGET_DIR as for cargo; SKIP_APT=1 / SKIP_PIP=1 to skip a step.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ "${SKIP_PIP:-0}" != 1 ] && ! python3 -c 'import casadi' 2>/dev/null; then
    echo "installing casadi (pip)"
    python3 -m pip install --user casadi 2>/dev/null \
        || python3 -m pip install --user --break-system-packages casadi
fi

if [ "${SKIP_APT:-0}" != 1 ] && ! dpkg -s coinor-libipopt-dev >/dev/null 2>&1; then
    echo "installing coinor-libipopt-dev (apt)"
    SUDO=""
    if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
    $SUDO apt-get update -qq
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq coinor-libipopt-dev
fi

cargo build --release --features ipopt
echo "ready: ${CARGO_TARGET_DIR:-target}/release/vdm bench --runs 3 (vdm compiled, interpreted, + IPOPT, CasADi + IPOPT)"

#!/usr/bin/env bash
# make bench: thin wrapper over `rsmc bench`.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
export RSMC_SCENES=${RSMC_SCENES:-$PWD/../shared/scenes}
exec "$BUILD/rsmc" bench -o "${BENCH_OUT:-$BUILD/bench}" ${BENCH_ARGS:-}

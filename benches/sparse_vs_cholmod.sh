#!/usr/bin/env bash
# isopile solve against CHOLMOD and scipy on the same 2D disk-network
# matrices, in one run, single thread, alternating the tools (A B C A B C)
# so the machine's noise falls on all of them alike.
#
#   bash benches/sparse_vs_cholmod.sh            # 3e4, 3e5, 3e6 dofs
#   SIZES="3e4 3e5" REPEAT=5 ORDERINGS="auto nd" bash benches/sparse_vs_cholmod.sh
#
# Matrices: K_ff of synthetic lattice piles (examples/disk_network.rs),
# frictional (3 dofs per disk) and frictionless (2), written once into
# $OUT (default target/sparse-bench; never committed). CHOLMOD: Debian's
# libsuitesparse-dev with OpenBLAS (`apt-get install libsuitesparse-dev
# libopenblas-dev`), its default cholmod_analyze + cholmod_factorize, via
# the small C driver beside this script; skipped if the header is missing.
# scipy: SuperLU in symmetric mode (`apt-get install python3-scipy`);
# skipped if scipy is missing, and above $SCIPY_MAX dofs (default 3e6).
# Prints a Markdown table (medians, analyse + factor ratio to CHOLMOD).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-target/sparse-bench}
SIZES=${SIZES:-"3e4 3e5 3e6"}
REPEAT=${REPEAT:-3}
SCIPY_MAX=${SCIPY_MAX:-3e6}
ORDERINGS=${ORDERINGS:-"auto amd nd"}
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 RAYON_NUM_THREADS=1
mkdir -p "$OUT"
cargo build --release -q --bin isopile --example disk_network
BIN=${CARGO_TARGET_DIR:-target}/release
ISOPILE=$BIN/isopile
CHOLMOD=""
for inc in /usr/include/suitesparse /usr/include; do
    if [ -f "$inc/cholmod.h" ]; then
        gcc -O2 -o "$OUT/cholmod_driver" benches/sparse_vs_cholmod/cholmod_driver.c \
            -I"$inc" -lcholmod -lm && CHOLMOD="$OUT/cholmod_driver"
        break
    fi
done
[ -n "$CHOLMOD" ] || echo "note: cholmod.h not found; CHOLMOD skipped (apt-get install libsuitesparse-dev libopenblas-dev)" >&2
PY=""
for p in python3 /usr/bin/python3; do
    if "$p" -c "import scipy" 2>/dev/null; then PY=$p; break; fi
done
[ -n "$PY" ] || echo "note: scipy not found; scipy skipped (apt-get install python3-scipy)" >&2
RES=${RES:-"$OUT/results.jsonl"}
: > "$RES"
tag() { "$PY_ANY" -c "import json,sys; r=json.loads(sys.stdin.read()); r['case']='$1'; r['tool']='$2'; print(json.dumps(r))"; }
PY_ANY=${PY:-python3}
for size in $SIZES; do
    for fr in frictional frictionless; do
        case="$fr-$size"
        m="$OUT/$case.mtx"
        [ -f "$m" ] || "$BIN/examples/disk_network" "$size" "$fr" "$m"
        for r in $(seq "$REPEAT"); do
            for o in $ORDERINGS; do
                "$ISOPILE" solve "$m" --ordering "$o" --format json | tag "$case" "isopile $o" >> "$RES"
            done
            if [ -n "$CHOLMOD" ]; then
                "$CHOLMOD" "$m" 1 | tag "$case" cholmod >> "$RES"
            fi
            if [ -n "$PY" ] && [ "$r" = 1 ] && "$PY" -c "import sys; sys.exit(0 if $size <= $SCIPY_MAX else 1)"; then
                "$PY" benches/sparse_vs_cholmod/scipy_driver.py "$m" | tag "$case" scipy >> "$RES" || echo "note: scipy failed on $m" >&2
            fi
        done
        echo "done $case" >&2
    done
done
"$PY_ANY" benches/sparse_vs_cholmod/summarize.py "$RES"

#!/usr/bin/env bash
# What the settling threshold costs, against the quasi-static finish: settle
# one scene from scratch with the DEM alone (`--finish none`) at stop_ke
# 1e-9 .. 1e-15, and with the default finish, and print for each pile the
# contacts, z, D_y at the centre site (against the finished pile's) and the
# CPU seconds of the settle. Defaults: the frictionless k_n = 1e6 response
# scene (N = 1200, L = 60, Newtonian, random start, seed 1).
#
#   benches/settle_tradeoff.sh [--n N] [--width L] [--kn K] [--friction F]
#                              [--seed S] [--stops "1e-9 1e-11 1e-13 1e-15"]
set -euo pipefail
N=1200; L=60; KN=1e6; FRICTION=none; SEED=1; STOPS="1e-9 1e-11 1e-13 1e-15"
while [[ $# -gt 0 ]]; do
    case "$1" in
        --n) N="$2"; shift 2 ;;
        --width) L="$2"; shift 2 ;;
        --kn) KN="$2"; shift 2 ;;
        --friction) FRICTION="$2"; shift 2 ;;
        --seed) SEED="$2"; shift 2 ;;
        --stops) STOPS="$2"; shift 2 ;;
        -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
        *) echo "error: unknown argument '$1' (try --help)" >&2; exit 2 ;;
    esac
done
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
(cd "$ROOT" && cargo build --release --quiet --bin isopile)
BIN="$ROOT/target/release/isopile"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/isopile-settle-tradeoff.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT
SCENE=(--n "$N" --width "$L" --kn "$KN" --friction "$FRICTION" --seed "$SEED")

# settle NAME ARGS...: the pile in $WORK/NAME.json, CPU seconds in $WORK/NAME.cpu
settle() {
    local name="$1"; shift
    /usr/bin/env time -f "%U %S" -o "$WORK/$name.time" "$BIN" settle "${SCENE[@]}" "$@" \
        -o "$WORK/$name.json" >"$WORK/$name.log"
    awk '{printf "%.1f", $1 + $2}' "$WORK/$name.time" >"$WORK/$name.cpu"
}
json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

echo "settling N = $N, L = $L, k_n = $KN, friction $FRICTION, Newtonian random, seed $SEED"
settle finish
for s in $STOPS; do settle "none-$s" --finish none --stop-ke "$s"; done

ref=$("$BIN" respond "$WORK/finish.json" --format json | json /dev/stdin "d['D_y']")
printf '\n| settle | contacts | z | D_y, centre site | rel. diff. to the finish | DEM steps | CPU s |\n|---|---|---|---|---|---|---|\n'
for name in $(for s in $STOPS; do echo "none-$s"; done) finish; do
    p="$WORK/$name.json"
    r=$("$BIN" respond "$p" --format json)
    dy=$(json /dev/stdin "d['D_y']" <<<"$r")
    nc=$(json /dev/stdin "d['n_contacts']" <<<"$r")
    z=$(json "$p" "'%.4f' % ((2*sum(1 for c in d['contacts'] if not c['floor']) + sum(1 for c in d['contacts'] if c['floor'])) / len(d['mobile']))")
    steps=$(json "$p" "d['origin']['run']['steps']")
    rel=$(python3 -c "print('%.1e' % (abs($dy - $ref) / abs($ref)))")
    label="DEM alone, stop_ke ${name#none-}"
    [[ "$name" == finish ]] && label="finish (default)"
    printf '| %s | %s | %s | %.7f | %s | %s | %s |\n' "$label" "$nc" "$z" "$dy" "$rel" "$steps" "$(cat "$WORK/$name.cpu")"
done

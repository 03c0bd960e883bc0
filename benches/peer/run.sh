#!/usr/bin/env bash
# Peer benchmark: settle the same pile in LAMMPS and in isopile, one after
# the other on one core each, and print particle-steps/s and time to a pile
# side by side.
#
# Scene (issue 12): N = 400 frictionless disks, L = 20, random start at area
# fraction 0.6 (isopile's, written to a LAMMPS data file so both start from
# the same disks), floor of L fixed disks, gravity 1, F_n = k_n delta -
# gamma_n v_n with gamma_n = 2 sqrt(k_n), dt = 0.05 sqrt(0.81/k_n), stop when
# every disk's kinetic energy is below 1e-15 at 8 checks in a row spaced 0.5.
#
#   benches/peer/run.sh [--kn "1e4 1e5 1e6"] [--seed 1] [--budget STEPS]
#                       [--isopile-args "EXTRA SETTLE FLAGS"]
#
# --budget caps the LAMMPS run (default 3000000 steps, about 2 minutes
# here); a capped run reports its throughput over the steps it ran and
# marks the time to a pile as a lower bound. isopile always runs to the end.
# isopile's time includes building its random start; LAMMPS reads it.
# --isopile-args passes more flags to `isopile settle` (say, to time the DEM
# alone once settle has other ways to finish a pile).
#
# Needs: cargo, and LAMMPS with the GRANULAR package. If no `lmp` is on the
# PATH, the script installs Debian's package (apt-get install lammps; root
# or sudo), and failing that the PyPI wheel (pip install lammps).
set -euo pipefail

KN_LIST="1e4 1e5 1e6"
SEED=1
BUDGET=3000000
EXTRA=""
while [[ $# -gt 0 ]]; do
    case "$1" in
        --kn) KN_LIST="$2"; shift 2 ;;
        --seed) SEED="$2"; shift 2 ;;
        --budget) BUDGET="$2"; shift 2 ;;
        --isopile-args) EXTRA="$2"; shift 2 ;;
        -h|--help) sed -n '2,24p' "$0"; exit 0 ;;
        *) echo "error: unknown argument '$1' (try --help)" >&2; exit 2 ;;
    esac
done
N=400
L=20

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/isopile-peer.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT

# --- LAMMPS -----------------------------------------------------------------
find_lmp() {
    for b in lmp lmp_serial lmp_mpi; do
        if command -v "$b" >/dev/null 2>&1; then echo "$b"; return 0; fi
    done
    return 1
}
as_root() { if [[ $(id -u) -eq 0 ]]; then "$@"; else sudo "$@"; fi; }
has_granular() { local help; help="$("$1" -h 2>&1 || true)"; grep -qw granular <<<"$help"; }
LMP="$(find_lmp || true)"
if [[ -z "$LMP" ]]; then
    echo "no LAMMPS binary found: installing Debian's lammps package" >&2
    if as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends lammps >&2 \
        || { as_root apt-get update >&2 && as_root env DEBIAN_FRONTEND=noninteractive \
             apt-get install -y --no-install-recommends lammps >&2; }; then
        LMP="$(find_lmp || true)"
    fi
fi
if [[ -z "$LMP" ]] || ! has_granular "$LMP"; then
    echo "no LAMMPS with pair_style granular: installing the PyPI wheel (pip install lammps)" >&2
    python3 -m pip install --quiet lammps >&2
    hash -r
    LMP="$(find_lmp)"
fi
has_granular "$LMP" || { echo "error: $LMP has no pair_style granular" >&2; exit 1; }
LMP_HELP="$("$LMP" -h 2>&1 || true)"
LMP_VERSION="LAMMPS $(grep -m1 -o '[0-9]* [A-Z][a-z]* [0-9]\{4\}[^\n]*' <<<"$LMP_HELP" || echo '(unknown version)')"

# --- isopile ----------------------------------------------------------------
(cd "$ROOT" && cargo build --release --quiet --bin isopile --example peer_initial)
ISOPILE="$ROOT/target/release/isopile"
PEER_INITIAL="$ROOT/target/release/examples/peer_initial"

now() { date +%s.%N; }
"$PEER_INITIAL" "$N" "$L" "$SEED" "$WORK/start.data" 2>/dev/null

echo "peer benchmark: N = $N, L = $L, seed $SEED, frictionless, KE < 1e-15 x 8 checks"
echo "  $LMP_VERSION: $LMP (serial, pair_style granular hooke, damping velocity)"
echo "  isopile $("$ISOPILE" --version | awk '{print $2}'): $ISOPILE settle $EXTRA (random start built in the timed run)"
printf '\n%-6s %-8s %12s %10s %14s %s\n' k_n code steps seconds "particle-st/s" note
for KN in $KN_LIST; do
    t0=$(now)
    "$LMP" -in "$HERE/settle.lmp" -var data "$WORK/start.data" -var kn "$KN" \
        -var maxsteps "$BUDGET" -log "$WORK/lammps-$KN.log" -screen none
    t1=$(now)
    line="$(grep '^PEER steps' "$WORK/lammps-$KN.log")"
    l_steps="$(awk '{print $3}' <<<"$line")"
    l_passed="$(awk '{print $7}' <<<"$line")"
    l_secs="$(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.2f", b - a}')"
    l_rate="$(awk -v s="$l_steps" -v t="$l_secs" -v n="$N" 'BEGIN {printf "%.3e", n * s / t}')"
    l_note="settled"
    [[ "$l_passed" -ge 8 ]] || l_note="budget of $BUDGET steps reached, NOT settled: rate over the part that ran"

    t0=$(now)
    # shellcheck disable=SC2086 # EXTRA is a list of flags
    "$ISOPILE" settle --n "$N" --width "$L" --kn "$KN" --seed "$SEED" --quiet $EXTRA \
        -o "$WORK/pile-$KN.json" >"$WORK/isopile-$KN.txt"
    t1=$(now)
    i_steps="$(grep -o 'in [0-9]* steps' "$WORK/isopile-$KN.txt" | awk '{print $2}')"
    i_secs="$(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.2f", b - a}')"
    i_rate="$(awk -v s="$i_steps" -v t="$i_secs" -v n="$N" 'BEGIN {printf "%.3e", n * s / t}')"

    printf '%-6s %-8s %12s %10s %14s %s\n' "$KN" lammps "$l_steps" "$l_secs" "$l_rate" "$l_note"
    printf '%-6s %-8s %12s %10s %14s %s\n' "$KN" isopile "$i_steps" "$i_secs" "$i_rate" settled
    awk -v lr="$l_rate" -v ir="$i_rate" -v lt="$l_secs" -v it="$i_secs" -v ok="$l_note" \
        'BEGIN {
            printf "%-6s %-8s throughput isopile/LAMMPS %.2fx, time to a pile LAMMPS/isopile %s%.2fx\n\n",
                "", "ratio", ir / lr, (ok == "settled" ? "" : ">= "), lt / it
        }'
done

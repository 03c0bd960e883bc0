#!/usr/bin/env bash
# Rerun a committed study with today's code and compare its records byte for
# byte with the committed ones, so a change that moves committed results is
# seen (and either fixed or committed on purpose, with the report redone).
#
#   benches/reproduce.sh [RESULTS_DIR] [--jobs J] [--limit N]
#
# RESULTS_DIR defaults to data/results/quick; its spec.toml is rerun into a
# temporary directory. --limit N reruns only the first N realizations (by
# index) and compares those records: a quick check of a long study.
# Exit status 0 when the records are identical, 1 when they differ (the
# first differing records are printed), 2 on a usage error.
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/.." && pwd)"
DIR="$ROOT/data/results/quick"
JOBS=""
LIMIT=""
while [[ $# -gt 0 ]]; do
    case "$1" in
        --jobs) JOBS="$2"; shift 2 ;;
        --limit) LIMIT="$2"; shift 2 ;;
        -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
        -*) echo "error: unknown option '$1' (try --help)" >&2; exit 2 ;;
        *) DIR="$(cd "$1" && pwd)"; shift ;;
    esac
done
[[ -f "$DIR/spec.toml" && -f "$DIR/records.jsonl" ]] || {
    echo "error: $DIR holds no spec.toml and records.jsonl of a study" >&2
    exit 2
}

(cd "$ROOT" && cargo build --release --quiet --bin isopile)
# the binary cargo just built, under CARGO_TARGET_DIR when it is set
TARGET="${CARGO_TARGET_DIR:-target}"
[[ "$TARGET" = /* ]] || TARGET="$ROOT/$TARGET"
BIN="$TARGET/release/isopile"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/isopile-reproduce.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT

ARGS=(study "$DIR/spec.toml" --out "$WORK/run" --quiet)
[[ -n "$JOBS" ]] && ARGS+=(--jobs "$JOBS")
[[ -n "$LIMIT" ]] && ARGS+=(--limit "$LIMIT")
t0=$(date +%s)
"$BIN" "${ARGS[@]}"
t1=$(date +%s)

want="$DIR/records.jsonl"
got="$WORK/run/records.jsonl"
if [[ -n "$LIMIT" ]]; then
    # the first N realizations by index: the rerun holds exactly those
    keys="$WORK/keys"
    grep -o '"key":"[^"]*"' "$got" >"$keys"
    grep -F -f "$keys" "$want" >"$WORK/want" || true
    want="$WORK/want"
fi
n_got=$(wc -l <"$got")
n_want=$(wc -l <"$want")
if cmp -s "$want" "$got"; then
    echo "reproduced: $n_got record(s) of $DIR byte for byte ($((t1 - t0)) s)"
    exit 0
fi
echo "DIFFERENT: $n_got record(s) rerun against $n_want committed in $DIR ($((t1 - t0)) s)"
diff <(tr ',' '\n' <"$want") <(tr ',' '\n' <"$got") | head -40 || true
exit 1

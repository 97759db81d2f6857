#!/usr/bin/env bash
# Same answers after an optimisation: builds a baseline commit (default 9fee041, the last one
# before the performance work of issue 6) in a worktree, runs the paper scenarios with it and
# with this checkout, and compares the outputs column by column (`cargo xtask compare`).
#
#   bash scripts/compare-with-baseline.sh [COMMIT] [REL] [ABS]
#
# REL, ABS: a column passes if max |new - old| <= REL x (its largest |old|) + ABS
# (defaults 1e-12 and 1e-14; see docs/performance.md for why the absolute floor).
# Columns are matched by position: builds before the unit-suffixed column names (x -> x_m, ...)
# write the same columns in the same order under the old names.
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:-9fee041}; rel=${2:-1e-12}; abs=${3:-1e-14}
work=$(mktemp -d /tmp/airship-baseline.XXXXXX)
trap 'git worktree remove --force "$work/src" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
git worktree add --detach "$work/src" "$base" >/dev/null
echo "== building $base and this checkout"
(cd "$work/src" && CARGO_TARGET_DIR="$work/target" cargo build --release --quiet -p airship-cli)
cargo build --release --quiet -p airship-cli
old="$work/target/release/airship"; new=target/release/airship
status=0
for s in paper_nominal paper_nominal_hua paper_nominal_wind; do
  # built-in names: an older build refuses the "$schema" key the files now carry
  "$old" simulate "$s" --out "$work/old/$s" >/dev/null
  "$new" simulate "$s" --out "$work/new/$s" >/dev/null
  echo "== $s/timeseries.csv"
  cargo xtask compare "$work/old/$s/timeseries.csv" "$work/new/$s/timeseries.csv" --rel "$rel" --abs "$abs" --positional | tail -1 || status=1
done
exit $status

#!/usr/bin/env bash
# Same answers after a change: builds a pinned baseline commit (default ee9022f, whose outputs
# the current code reproduces to the bit) in a worktree, runs the paper flights and studies with
# it and with this checkout, and compares the outputs column by column (`cargo xtask compare`).
# Run by .ci/run, so a change of results cannot land unnoticed; pass an older commit (e.g.
# 9fee041, before the performance work) with a tolerance to check a deliberate change.
#
#   bash scripts/compare-with-baseline.sh [COMMIT] [REL] [ABS]
#
# REL, ABS: a column passes if max |new - old| <= REL x (its largest |old|) + ABS
# (defaults 1e-12 and 1e-14; see docs/performance.md for why the absolute floor).
# Columns are matched by position: builds before the unit-suffixed column names (x -> x_m, ...)
# write the same columns in the same order under the old names.
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:-ee9022f}; rel=${2:-1e-12}; abs=${3:-1e-14}
if ! git cat-file -e "$base^{commit}" 2>/dev/null; then
  git fetch --quiet --unshallow 2>/dev/null || git fetch --quiet origin "$base" 2>/dev/null || true
fi
if ! git cat-file -e "$base^{commit}" 2>/dev/null; then
  echo "compare-with-baseline: SKIPPED: commit $base is not in this clone (shallow, and it cannot be fetched)" >&2
  exit 0
fi
work=$(mktemp -d /tmp/airship-baseline.XXXXXX)
trap 'git worktree remove --force "$work/src" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
git worktree add --detach "$work/src" "$base" >/dev/null
echo "== building $base and this checkout"
# The baseline at opt-level 1, without LTO, in 16 codegen units and without debug info: a
# fraction of the release build time on 2 cores (its flights run slower, which matters little
# here), and the same bits (Rust neither contracts nor reassociates floating-point operations,
# so neither inlining nor the optimisation level can change a result; checked on every shipped
# scenario's outputs: identical to the LTO build's; this whole script 1 min 46 s here).
(cd "$work/src" && CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 CARGO_PROFILE_RELEASE_DEBUG=0 CARGO_PROFILE_RELEASE_OPT_LEVEL=1 \
  CARGO_TARGET_DIR="$work/target" cargo build --release --quiet -p airship-cli)
# this checkout in release, or in the profile AIRSHIP_CLI_PROFILE names (CI: dev, already built);
# the binary's path as cargo reports it (any profile, any CARGO_TARGET_DIR)
new=$(cargo build --profile "${AIRSHIP_CLI_PROFILE:-release}" --quiet --message-format=json-render-diagnostics \
  -p airship-cli --bin airship | sed -n 's/.*"executable":"\([^"]*\)".*/\1/p' | tail -n 1)
[ -x "$new" ] || { echo "compare-with-baseline: cargo reported no airship binary ('$new')" >&2; exit 1; }
old="$work/target/release/airship"
status=0
for s in paper_nominal paper_nominal_hua paper_nominal_wind; do
  # built-in names: an older build refuses the "$schema" key the files now carry
  "$old" simulate "$s" --out "$work/old/$s" >/dev/null
  "$new" simulate "$s" --out "$work/new/$s" >/dev/null
  echo "== $s/timeseries.csv"
  cargo xtask compare "$work/old/$s/timeseries.csv" "$work/new/$s/timeseries.csv" --rel "$rel" --abs "$abs" --positional | tail -1 || status=1
done
for s in paper_uq paper_uq_compare; do
  "$old" uq "$s" --quiet --threads 2 --out "$work/old/$s"
  "$new" uq "$s" --quiet --threads 2 --out "$work/new/$s"
  for f in stats.csv samples.csv convergence.csv; do
    echo "== $s/$f"
    cargo xtask compare "$work/old/$s/$f" "$work/new/$s/$f" --rel "$rel" --abs "$abs" --positional | tail -1 || status=1
  done
done
exit $status

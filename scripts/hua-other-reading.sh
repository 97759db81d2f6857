#!/usr/bin/env bash
# Hua et al. (2009) simulation 1 under both readings of appendix A.11's lever arm GP (the centre
# of pressure above the centre of mass, GP = -0.05 k, the one the shipped scenarios use; or below
# it, GP = +0.05 k, as A.11's text puts it). Writes each variant's outputs (timeseries.csv, the
# figures) under DIR and prints the table of docs/reproduction.md.
#
#   bash scripts/hua-other-reading.sh [DIR] [path/to/airship]
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-target/hua-readings}; bin=${2:-target/release/airship}
[ -x "$bin" ] || cargo build --release --quiet -p airship-cli
mkdir -p "$dir"
for s in hua_sim1_no_integral hua_sim1_integral hua_sim1_observer; do
  for gp in -0.05 0.05; do
    python3 - "$s" "$gp" "$dir" <<'PY'
import json, sys
s, gp, d = sys.argv[1], float(sys.argv[2]), sys.argv[3]
v = json.load(open(f"scenarios/{s}.json"))
v.pop("$schema", None)
v["plant"]["cp_offset_m"] = gp
v["controller"]["nominal"]["cp_offset_m"] = gp
json.dump(v, open(f"{d}/{s}_gp{gp:+}.json", "w"), indent=1)
PY
    name="${s}_gp$(printf '%+g' "$gp")"
    "$bin" simulate "$dir/$name.json" --quiet --out "$dir/$name"
  done
done
python3 - "$dir" <<'PY'
import csv, math, sys
d = sys.argv[1]
print("| scenario | GP | error at 30 s | at 70 s | at 120 s | largest after the 4 m/s step | after the 8 m/s step | within 5 cm from (s after the step) |")
print("|---|---|---|---|---|---|---|---|")
for s in ["hua_sim1_no_integral", "hua_sim1_integral", "hua_sim1_observer"]:
    for gp in ["-0.05", "+0.05"]:
        rows = list(csv.DictReader(open(f"{d}/{s}_gp{float(gp):+g}/timeseries.csv")))
        t = [float(r["t_s"]) for r in rows]
        e = [math.dist([float(r[k]) for k in ("x_m", "y_m", "z_m")], [float(r[k]) for k in ("x_ref_m", "y_ref_m", "z_ref_m")]) for r in rows]
        at = lambda tt: e[min(range(len(t)), key=lambda i: abs(t[i] - tt))]
        big = lambda a, b: max(e[i] for i in range(len(t)) if a <= t[i] <= b)
        def settle(a, b):
            late = [t[i] for i in range(len(t)) if a <= t[i] <= b and e[i] > 0.05]
            return "not within 5 cm" if late and late[-1] >= b - 0.01 else f"{(late[-1] - a if late else 0):.1f}"
        print(f"| {s} | {gp} k | {at(29.99):.3f} m | {at(69.99):.3f} m | {at(120):.4f} m | {big(30, 70):.2f} m | {big(70, 120):.2f} m | {settle(30, 70)} / {settle(70, 120)} |")
PY

#!/usr/bin/env bash
# The operating range of the paper's claim: load mass 1-10 kg x supply
# 5-8 bar absolute, one `pneutronic run` of the paper experiment each, and
# the table of how each ended (markdown, on stdout).
#
# usage: scripts/range_grid.sh [PNEUTRONIC] [FMU_DIR] [OUT_DIR]
#   defaults: target/release/pneutronic, dist, out/range
# The supply is the cylinder's P_a input (not connected in positioning.ssd);
# the chambers start at it (pressure-centre rest), so P1_start and P2_start
# are set with it. The load mass is the cylinder's moving mass m_r.
set -euo pipefail
bin=${1:-target/release/pneutronic}
fmus=${2:-dist}
out=${3:-out/range}
masses=(1 2 5 8 10)
supplies_bar=(5 6 7 8)
mkdir -p "$out"
echo "| m_r [kg] | supply [bar abs] | end | trials | gross [mm] | final [mm] | time to done [s] | starts after the first, from y_r [mm] |"
echo "|---|---|---|---|---|---|---|---|"
for m in "${masses[@]}"; do
  for p in "${supplies_bar[@]}"; do
    pa=$((p * 100000))
    dir="$out/m${m}_p${p}"
    "$bin" run --quiet --allow-unfinished --stop-time 8 --fmu-dir "$fmus" --output-dir "$dir" \
      --set "mpl.m_r=$m" --set "mpl.P_a=$pa" --set "mpl.P1_start=$pa" --set "mpl.P2_start=$pa" \
      > "$dir.log" 2>&1 || { echo "| $m | $p | error (see $dir.log) | | | | | |"; continue; }
    python3 - "$dir" "$m" "$p" <<'PY'
import csv, json, sys
d, m, p = sys.argv[1:]
s = json.load(open(f"{d}/summary.json"))
pos = s["positioning"]
mm = lambda x: "-" if x is None else f"{x * 1e3:.3f}"
# where each AR began after a retract: the row before the S -> AR change
starts, prev, y_prev = [], None, None
with open(f"{d}/results.csv") as f:
    for row in csv.DictReader(f):
        ph = round(float(row["bec.phase"]))
        if prev == 3 and ph == 1 and y_prev is not None:
            starts.append(y_prev)
        prev, y_prev = ph, float(row["sep.y_load"])
y_r = 0.2
t = pos["time_to_done_s"]
print(f"| {m} | {p} | {pos['end']} | {pos['trials']} | {mm(pos['gross_error_m'])} | "
      f"{mm(pos['final_error_m'])} | {'-' if t is None else f'{t:.3f}'} | "
      f"{', '.join(f'{(y - y_r) * 1e3:+.2f}' for y in starts) or '-'} |")
PY
  done
done

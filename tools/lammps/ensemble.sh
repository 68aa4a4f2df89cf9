#!/usr/bin/env bash
# An ensemble of independent LAMMPS runs of one state point: R seeds, one after the
# other, one thread each, one JSON line per run (tools/lammps/reference.sh) appended
# to stdout as each finishes, so a partial file is still useful.
#
#   [LAW=study|spec] [MUP=mu_p] [DTFRAC=n] [START=dense|dilated] [H0=h] tools/lammps/ensemble.sh p f A transient window R [first_seed] >> out.jsonl
#
# Seeds first_seed .. first_seed+R-1 (default first_seed 1). Resumable: when stdout is
# a regular file, seeds whose line it already holds (same LAW, MUP, DTFRAC, START, H0, p,
# f, A, transient, window) are skipped. Use `>>` (or `>` on a new file: `>` truncates before this script runs).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
(($# >= 6)) || { echo "usage: ensemble.sh p f A transient window R [first_seed]" >&2; exit 2; }
p="$1" f="$2" A="$3" tinit="$4" trun="$5" R="$6" first="${7:-1}"
[[ "$R" =~ ^[0-9]+$ && "$R" -ge 1 ]] || { echo "ensemble.sh: R must be a positive integer, got '$R'" >&2; exit 2; }
[[ "$first" =~ ^[0-9]+$ && "$first" -ge 1 ]] || { echo "ensemble.sh: first_seed must be a positive integer, got '$first'" >&2; exit 2; }
out="$(readlink -f /proc/$$/fd/1 || true)"
done_seeds=""
if [[ -f "$out" && -s "$out" ]]; then
  done_seeds="$(/usr/bin/python3 - "$out" "$p" "$f" "$A" "$tinit" "$trun" "${LAW:-study}" "${MUP:-0}" "${DTFRAC:-50}" "${START:-dense}" "${H0:-26}" <<'PY'
import json, sys
path, p, f, A, t, w = sys.argv[1], *map(float, sys.argv[2:7])
law, mup, dtfrac = sys.argv[7], float(sys.argv[8]), int(sys.argv[9])
start, h0 = sys.argv[10], float(sys.argv[11])
seen = set()
for line in open(path):
    line = line.strip()
    if not line:
        continue
    try:
        r = json.loads(line)
    except ValueError:
        continue
    same_law = (r.get("law", "study"), float(r.get("friction", 0.0)), int(r.get("dtfrac", 50)),
                r.get("start", "dense"), float(r.get("H0", 26.0))) == (law, mup, dtfrac, start, h0)
    if same_law and (r.get("p"), r.get("f"), r.get("A"), r.get("transient"), r.get("window")) == (p, f, A, t, w) and "seed" in r:
        seen.add(int(r["seed"]))
print(" ".join(map(str, sorted(seen))))
PY
)"
fi
for ((s = first; s < first + R; s++)); do
  if [[ " $done_seeds " == *" $s "* ]]; then
    echo "ensemble.sh: p=$p f=$f A=$A seed $s already in $out, skipped" >&2
    continue
  fi
  echo "ensemble.sh: p=$p f=$f A=$A seed $s ($(date -u +%H:%M:%S))" >&2
  line="$(OMP_NUM_THREADS=1 "$here/reference.sh" "$p" "$f" "$A" "$tinit" "$trun" "$s")"
  printf '%s\n' "$line"
done

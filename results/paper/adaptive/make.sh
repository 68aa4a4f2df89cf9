#!/bin/sh
# The adaptive run's results from its shards: joined with `vibroshear merge` when all five
# are here with their journals (paper_adaptive_sI.h5.journal), otherwise read together; the
# tables, the report against the lone-run grid (results/paper/), the figures, the overlap
# table and the honesty of the error bars. Run from the repository's root:
#   sh results/paper/adaptive/make.sh
set -e
d=results/paper/adaptive
# A shard counts when it is whole: no journal (its file written by a finished sweep) or a
# journal with nothing running, interrupted or left and no sweep running on it.
whole_shard() {
  [ -d "$1.journal" ] || return 0
  st=$(./build/vibroshear status "$1") || return 1
  echo "$st" | grep -q ' 0 running, 0 interrupted, 0 left' && ! echo "$st" | grep -q 'a sweep is running'
}
shards=""
for i in 1 2 3 4 5; do
  f=$d/paper_adaptive_s$i.h5
  [ -f $f ] || continue
  if whole_shard $f; then shards="$shards $f"; else echo "make.sh: $f is not finished: left out" >&2; fi
done
[ -n "$shards" ] || { echo "make.sh: no shard in $d" >&2; exit 1; }
joined=$shards
whole=yes
for i in 1 2 3 4 5; do [ -d $d/paper_adaptive_s$i.h5.journal/jobs ] || whole=no; done
if [ $whole = yes ]; then
  ./build/vibroshear merge $d/paper_adaptive.h5 $shards
  joined=$d/paper_adaptive.h5
fi
for f in $shards; do
  ./build/vibroshear export "$f" --csv "${f%.h5}_points.csv" --points
  ./build/vibroshear export "$f" --csv "${f%.h5}_boundaries.csv" --boundaries
done
lone=""
for s in p1_a p1_b p5 p10 p50_a p50_b p100_a p100_b p100_c; do lone="$lone results/paper/paper_fast_$s.h5"; done
# the polydisperse spheres at rest (results/structure/) and, once whole, the polydisperse
# generality sweep (results/generality/), whose vibrated points give c(p) beside the grid's
poly="--polydisperse results/structure/dispersity_f0.h5"
g=results/generality/polydisperse.h5
if [ -f $g ] && whole_shard $g; then poly="$poly --polydisperse $g"; fi
PYTHONPATH=tools /usr/bin/python3 -m vibroshear.reproduce $joined --against $lone \
  --series results/paper/fig2/fig2.h5 $poly \
  --out $d/figures --report $d/report.md --dpi 150
{ echo "# Peak overlaps: this run's model (calibrated, eq. (10.2)), then the default calibrated_flow (10.2b)"; echo
  PYTHONPATH=tools /usr/bin/python3 -m vibroshear.overlaps $joined --markdown --bands --model calibrated; echo
  PYTHONPATH=tools /usr/bin/python3 -m vibroshear.overlaps $joined --markdown --bands; } > $d/overlaps.md
PYTHONPATH=tools /usr/bin/python3 -m vibroshear.cost $shards --markdown > $d/cost.md
PYTHONPATH=tools /usr/bin/python3 -m vibroshear.coverage $joined > $d/coverage.md
PYTHONPATH=tools /usr/bin/python3 -m vibroshear.coverage $joined --pooled > $d/coverage_pooled.md

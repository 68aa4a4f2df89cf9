#!/bin/sh
# The hysteresis runs' tables and figures, per pressure whose two files are here
# (dense_pP.h5 and dilated_pP.h5), and the kicked runs at p = 10 (kick_p10_dense.h5 and
# kick_p10_kicked.h5). Run from the repository's root:
#   sh results/validation/hysteresis/make.sh
# The series figures draw the last snapshot of each file's first replica at that point
# when FILE.h5.snapshots/ holds it (only those files are kept here).
set -e
d=results/validation/hysteresis
run() { PYTHONPATH=tools /usr/bin/python3 -m vibroshear.hysteresis "$@"; }
# The point of each pressure's series figure: its bistable u, or the one nearest the onset.
series_u() { case $1 in 1) echo 10;; 10) echo 5.33;; 100) echo 9.49;; esac; }
for p in 1 10 100; do
  [ -f $d/dense_p$p.h5 ] && [ -f $d/dilated_p$p.h5 ] || continue
  run $d/dense_p$p.h5 $d/dilated_p$p.h5 --markdown --figure $d/hysteresis_p$p.png \
    --series-figure $d/hysteresis_p${p}_series.png --p $p --u "$(series_u $p)" > $d/hysteresis_p$p.md
done
if [ -f $d/kick_p10_dense.h5 ] && [ -f $d/kick_p10_kicked.h5 ]; then
  run $d/kick_p10_dense.h5 $d/kick_p10_kicked.h5 --markdown \
    --series-figure $d/kick_p10_series.png --p 10 --u 7.9 > $d/kick_p10.md
fi

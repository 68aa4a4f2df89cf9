#!/bin/sh
# The hysteresis runs' tables and figures, per pressure whose dense file and one other
# start's are here (dense_pP.h5 with dilated_pP.h5 and/or gas_pP.h5); the three starts at
# p = 10, u = 7.9 (kick_p10_*.h5); the dilute hot start from its first step against
# LAMMPS's (gas_start_p10.h5, lammps/). Run from the repository's root:
#   sh results/validation/hysteresis/make.sh
# The series figures draw the last snapshot of each file's first replica at that point
# when FILE.h5.snapshots/ holds it (only those files are kept here).
set -e
d=results/validation/hysteresis
run() { PYTHONPATH=tools /usr/bin/python3 -m vibroshear.hysteresis "$@"; }
# The point of each pressure's series figure: its bistable u, or the one nearest the onset.
series_u() { case $1 in 1) echo 16.9;; 10) echo 5.33;; 100) echo 16.9;; esac; }
for p in 1 10 100; do
  files=""
  for s in dense dilated gas; do [ -f $d/${s}_p$p.h5 ] && files="$files $d/${s}_p$p.h5"; done
  [ -f $d/dense_p$p.h5 ] && [ "$(echo $files | wc -w)" -ge 2 ] || continue
  run $files --markdown --tail 100 --figure $d/hysteresis_p$p.png \
    --series-figure $d/hysteresis_p${p}_series.png --p $p --u "$(series_u $p)" > $d/hysteresis_p$p.md
done
if [ -f $d/kick_p10_dense.h5 ] && [ -f $d/kick_p10_kicked.h5 ] && [ -f $d/kick_p10_gas.h5 ]; then
  run $d/kick_p10_dense.h5 $d/kick_p10_kicked.h5 $d/kick_p10_gas.h5 --markdown \
    --series-figure $d/kick_p10_series.png --p 10 --u 7.9 > $d/kick_p10.md
fi
# The dilute hot gas from its first step (no transient), in vibroshear and in LAMMPS.
if [ -f $d/gas_start_p10.h5 ]; then
  run $d/gas_start_p10.h5 --series-figure $d/gas_start_p10_series.png --p 10 --u 7.9 > /dev/null
  set -- $d/lammps/lammps_spec_mup0_p10_f1.2589_A1_dilated_H0160_seed*.txt.gz
  [ -f "$1" ] && PYTHONPATH=tools /usr/bin/python3 -m vibroshear.height_distribution $d/gas_start_p10.h5 "$@" \
    --point 10,1.2589,1 --png $d/gas_start_p10_vs_lammps.png > $d/gas_start_p10_vs_lammps.md
fi

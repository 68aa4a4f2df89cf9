#!/bin/sh
# The window ladder at N = 3150 from the study's grid as run here (results/paper/): each
# finished stage's jobs over the first 50, 100 and 200 d/V of their 300 d/V windows
# (`vibroshear rewindow`, from the stages' journals, which stay on the machine that ran
# them), compared run by run with the 300 d/V values, and the study's claims read on the
# shorter windows. Run from the repository's root: sh results/accuracy/windows/make.sh
set -e
out=results/accuracy/windows
# Every stage whose results file and journal are here, in the stages' order.
stages=""
for s in p1_a p1_b p5 p10 p50_a p50_b p100_a p100_b p100_c; do
  [ -f results/paper/paper_fast_$s.h5 ] && [ -d results/paper/paper_fast_$s.h5.journal ] && stages="$stages $s"
done
long=""
for s in $stages; do long="$long results/paper/paper_fast_$s.h5"; done
for w in 50 100 200; do
  short=""
  for s in $stages; do
    f=$out/paper_fast_${s}_w$w.h5
    [ -f "$f" ] || ./build/vibroshear rewindow results/paper/paper_fast_$s.h5 --window $w --out "$f"
    short="$short $f"
  done
  PYTHONPATH=tools /usr/bin/python3 -m vibroshear.compare_windows $long --vs $short --markdown $out/windows_w$w.md --csv $out/windows_w$w.csv > /dev/null
  PYTHONPATH=tools /usr/bin/python3 -m vibroshear.reproduce $short --no-figures --report $out/report_w$w.md > /dev/null
done

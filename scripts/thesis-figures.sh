#!/usr/bin/env bash
# Regenerates every figure and number of docs/thesis.md from the thesis patches.
# Usage: scripts/thesis-figures.sh   (writes docs/figures/*.png, *.csv and the *-circuit.svg diagrams)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
a=target/release/analog
out=docs/figures
mkdir -p "$out"
# 0.2 and 4 × ω_m, with ω_m = 30 rad/s = 4.77465 Hz.
lo=0.95493
hi=19.0986
run() { echo "+ analog ${*}"; "$a" "$@"; }

# Figure 8: mode I transmissibility, k_c = 0, 2.31, 23.1, 231, 924 (k_c = 1000 × Q15), against
# the frequency ratio ω/ω_m as the thesis plots it.
run linear patches/mode1.patch --pot Q15=0,0.00231,0.0231,0.231,0.924 --input zdot_in_s --output xdot_in_s \
  --from "$lo" --to "$hi" --points 300 --log --omega 30 --csv "$out/fig8.csv" --plot "$out/fig8.png" > /dev/null
# Figure 9: mode I root locus and its stability limit.
run roots patches/mode1.patch --pot Q15=0:1:0.005 --csv "$out/fig9.csv" --plot "$out/fig9.png" | tail -n 1
# Figure 10: mode II transmissibility, k_c = 0, 2.31, 11.55, 23.1 (k_c = 100 × Q15): exact…
run linear patches/fig12.patch --pot Q15=0,0.0231,0.1155,0.231 --input zdot_in_s --output xdot_in_s \
  --from "$lo" --to "$hi" --points 300 --log --omega 30 --csv "$out/fig10.csv" --plot "$out/fig10.png" > /dev/null
# …the same in dB…
run linear patches/fig12.patch --pot Q15=0,0.0231,0.1155,0.231 --input zdot_in_s --output xdot_in_s \
  --from "$lo" --to "$hi" --points 300 --log --omega 30 --gain-axis db --quiet --plot "$out/fig10_db.png"
# …and simulated by sine sweeps, as the analog computer did it, overlaid on the exact curve.
run freq patches/fig12.patch --pot Q15=0.0231 --input zdot_in_s --output xdot_in_s \
  --from "$lo" --to "$hi" --points 40 --log --omega 30 --quiet --csv "$out/fig10_sweep.csv" --plot "$out/fig10_sweep.png"
# Figure 11: mode II root locus; its limit lies beyond a pot's range (k_c = 131.7); the plot
# zoomed to the crossing (the automatic view, and closer in).
run roots patches/fig12.patch --pot Q15=0:2:0.01 --unbounded --csv "$out/fig11.csv" --plot "$out/fig11.png" 2>/dev/null | tail -n 1
run roots patches/fig12.patch --pot Q15=0:2:0.01 --unbounded --quiet --plot "$out/fig11_zoom.png" --xlim -1.5,0.3 --ylim -3.5,3.5 2>/dev/null
# Figure 14: the 1 g step at k_c = 0, 2.31, 11.55, 23.1, overlaid.
run run patches/fig13.patch --pot Q15=0,0.0231,0.1155,0.231 --quiet --csv "$out/fig14.csv" --plot "$out/fig14.png"
# …no amplifier overloads there; at k_c = 50 five do, and the lamp strip shows when.
run run patches/fig13.patch --pot Q15=0.5 --quiet --plot "$out/fig14_overload.png"
# Figure 15: overshoot (eq. 42) and normalised half-amplitude time (eq. 41) against k_c.
run run patches/fig13.patch --pot Q15=0,0.01,0.0231,0.05,0.0775,0.1155,0.15,0.2,0.231 --quiet --time 12 \
  --measure --measure-channel xdd_g --reference zdd_g --measure-csv "$out/fig15.csv" --measure-plot "$out/fig15.png"
# Figure 18: 2-DOF transmissibility of each mass, control off and on (k_c = 23.1).
for m in x1dd_g x2dd_g; do
  run linear patches/fig17.patch --pot Q15=0,0.231 --input zdd_g --output "$m" --source F01 \
    --from 0.5 --to 20 --points 400 --log --csv "$out/fig18_$m.csv" --plot "$out/fig18_$m.png" > /dev/null
done
# Figure 19: the 2-DOF payload's 1 g step, control off and on.
run run patches/fig17.patch --pot Q15=0,0.231 --quiet --csv "$out/fig19.csv" --plot "$out/fig19.png"
# The lost circuit diagrams (figures 12, 13, 17, and the mode I circuit), drawn from the patches.
for p in fig12 fig13 fig17 mode1; do
  run diagram "patches/$p.patch" -o "$out/$p-circuit.svg"
done
# Numbers for the table of results.
run linear patches/mode1.patch --pot Q15=0.00115 --exact-pots | tail -n 8
run linear patches/fig17.patch --pot Q15=0 --json

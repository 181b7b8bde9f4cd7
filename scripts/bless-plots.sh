#!/usr/bin/env bash
# Re-makes the golden images of tests/golden/plots/ (one plot of each kind): runs the test
# that compares them with ANALOG_BLESS_PLOTS=1, which writes every image to
# target/golden-plots/, then copies them in. Look at each image before committing, and say
# in the commit (and the README's "Golden images") why they changed.
# Usage: scripts/bless-plots.sh
set -euo pipefail
cd "$(dirname "$0")/.."
ANALOG_BLESS_PLOTS=1 cargo test --test it golden_plots::every_kind_of_plot_matches_its_golden_image
cp target/golden-plots/*.png tests/golden/plots/
git status --short tests/golden/plots/

#!/usr/bin/env bash
# Re-bless the golden traces in tests/golden/ from the runs listed in tests/golden/runs.txt.
# Run it only after an intended change, and review `git diff tests/golden` before committing.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
grep -v '^#' tests/golden/runs.txt | while read -r name patch args; do
  [ -n "$name" ] || continue
  # shellcheck disable=SC2086
  target/release/analog run "$patch" $args --quiet --csv "tests/golden/$name.csv"
  echo "blessed tests/golden/$name.csv"
done

#!/usr/bin/env bash
# A tiny irace run on swarmtune end to end: irace-setup on the small test protocol (3 trials per
# variant = 6 instances), then R's irace with its smallest budget, then the elite it reports must
# be a configuration inside the parameter box whose runner call gives a cost in [-1, 0].
# Exits 77 (ctest: skipped), saying why, when Rscript or R's irace package is missing.
# Arguments: SWARMTUNE_BINARY REPO_ROOT WORK_DIR
set -euo pipefail
binary=$1 root=$2 work=$3
if ! command -v Rscript >/dev/null; then
  echo "SKIP: no Rscript (experiments/install-deps.sh installs r-cran-irace)"; exit 77
fi
if ! Rscript -e 'library(irace)' >/dev/null 2>&1; then
  echo "SKIP: R has no irace package (experiments/install-deps.sh installs r-cran-irace)"; exit 77
fi
rm -rf "$work" && mkdir -p "$work/exec"
"$binary" irace-setup "$root/tests/support/small_protocol.toml" --trials 3 --seed 2 --budget 96 \
  --out "$work/scenario"
# Count the runner's calls through a wrapper, so that we know irace really ran swarmtune.
printf '#!/bin/sh\necho call >> %s/calls\nexec %s "$@"\n' "$work" "$binary" > "$work/counting"
chmod +x "$work/counting"
SWARMTUNE="$work/counting" Rscript -e 'irace::irace.cmdline()' --scenario "$work/scenario/scenario.txt" \
  --exec-dir "$work/exec" > "$work/irace.log" 2>&1 || { cat "$work/irace.log"; echo "FAIL: irace exited non-zero"; exit 1; }
calls=$(wc -l < "$work/calls")
echo "irace called the runner $calls times"
if [ "$calls" -lt 20 ] || [ "$calls" -gt 96 ]; then echo "FAIL: $calls runner calls, budget 96"; exit 1; fi
# "# Best configurations as commandlines ...", then "ID  --theta=T --log10-rho=G" lines.
elite=$(grep -A1 '^# Best configurations as commandlines' "$work/irace.log" | tail -1)
echo "elite: $elite"
theta=$(sed -n 's/.*--theta=\([-0-9.e]*\).*/\1/p' <<<"$elite")
gene=$(sed -n 's/.*--log10-rho=\([-0-9.e]*\).*/\1/p' <<<"$elite")
if [ -z "$theta" ] || [ -z "$gene" ]; then cat "$work/irace.log"; echo "FAIL: no elite in irace's output"; exit 1; fi
awk -v t="$theta" -v g="$gene" 'BEGIN { exit !(t >= 0 && t <= 1 && g >= 0 && g <= 9) }' \
  || { echo "FAIL: elite ($theta, $gene) outside the box"; exit 1; }
cost=$("$work/scenario/target-runner" 1 1 1 smaller/2 "--theta=$theta" "--log10-rho=$gene")
awk -v c="$cost" 'BEGIN { exit !(c >= -1 && c <= 0) }' || { echo "FAIL: cost $cost not in [-1, 0]"; exit 1; }
echo "PASS: irace ran $calls simulations; elite theta=$theta log10_rho=$gene, cost on smaller/2 = $cost"

#!/usr/bin/env bash
# Runs every libFuzzer harness of BUILD_DIR for SECONDS each on a copy of its committed seed
# corpus (fuzz/corpus/NAME), so the commit stays as it is; new inputs go to a scratch directory.
# Exits non-zero on the first harness that finds a crash, a sanitizer report, a leak or a hang
# (the reproducer is left in the scratch directory and named in the output).
#   fuzz/run.sh build-asan 30
set -euo pipefail
build=${1:?usage: fuzz/run.sh BUILD_DIR SECONDS}
seconds=${2:-30}
here="$(cd "$(dirname "$0")" && pwd)"
scratch=$(mktemp -d "${TMPDIR:-/tmp}/swarmtune-fuzz.XXXXXX")
status=0
for name in scenario protocol checkpoint landscape table shard; do
  work="$scratch/$name"
  mkdir -p "$work/corpus" "$work/artifacts"
  cp "$here/corpus/$name"/* "$work/corpus/"
  echo "fuzz: $name for ${seconds}s"
  # -rss_limit_mb: a parser that allocates past 2 GB on any input is a finding too.
  if ! "$build/fuzz/fuzz_$name" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=16384 \
       -print_final_stats=1 -artifact_prefix="$work/artifacts/" "$work/corpus" >"$work/log" 2>&1; then
    echo "fuzz: $name FAILED; reproducer in $work/artifacts/:" >&2
    ls "$work/artifacts" >&2 || true
    tail -n 60 "$work/log" >&2
    status=1
    continue
  fi
  grep -E '^stat::number_of_executed_units|^stat::peak_rss_mb' "$work/log" | tr '\n' ' '
  grep -Eo 'cov: [0-9]+ ft: [0-9]+ corp: [0-9]+/[^ ]+' "$work/log" | tail -n 1
done
[ "$status" -eq 0 ] && rm -rf "$scratch"
exit "$status"

#!/bin/sh
# A test program for --minimize (tests/ga/direction_cli_test.cpp): a convex bowl over x and y
# (tests/support/bowl_space.toml) whose lowest value, 2, is at x = 1.5, y = -0.5. No noise, so the
# minimum is exact; the seed is taken and not used. Anything but --x, --y and --seed exits 3.
x=
y=
while [ $# -gt 0 ]; do
  case "$1" in
    --x) x=$2 ;;
    --y) y=$2 ;;
    --seed) ;;
    *) echo "bowl_objective.sh: unexpected argument $1" >&2; exit 3 ;;
  esac
  shift 2
done
if [ -z "$x" ] || [ -z "$y" ]; then echo "bowl_objective.sh: needs --x and --y" >&2; exit 3; fi
awk -v x="$x" -v y="$y" 'BEGIN { printf "%.17g\n", (x - 1.5) ^ 2 + (y + 0.5) ^ 2 + 2 }'

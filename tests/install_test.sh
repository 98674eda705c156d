#!/usr/bin/env bash
# `cmake --install` lays out PREFIX/bin/swarmtune and PREFIX/share/swarmtune/, and the installed
# binary runs an experiment from its own run files (not the source tree's), into out/NAME by default.
# Usage: install_test.sh BUILD_DIR WORK_DIR
set -euo pipefail
build=$1 work=$2
rm -rf "$work" && mkdir -p "$work/run"
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
for f in bin/swarmtune share/swarmtune/runs/fig4ab.toml share/swarmtune/scenarios/fig4ab.toml \
         share/swarmtune/protocols/paper.toml share/swarmtune/plot_experiments.py; do
  [ -e "$work/prefix/$f" ] || { echo "install_test: FAIL: $f not installed"; exit 1; }
done
cd "$work/run"
"$work/prefix/bin/swarmtune" experiment fig4ab --quick --threads 2 > log.txt 2>&1 || { cat log.txt; exit 1; }
grep -q "settings from $work/prefix/share/swarmtune/runs/fig4ab.toml \[quick\], writing into out/fig4ab" log.txt ||
  { echo "install_test: FAIL: the installed binary did not use its own run file:"; cat log.txt; exit 1; }
[ -s out/fig4ab/fig4ab.csv ] || { echo "install_test: FAIL: no out/fig4ab/fig4ab.csv"; exit 1; }
echo "install_test: installed into $work/prefix; experiment fig4ab --quick ran from its own run files"
# The Python module and its stubs, where /usr/bin/python3 looks under a prefix (its default scheme,
# posix_local, names PREFIX/local/...; Debian's python3 also searches PREFIX/lib/python3.X/dist-packages
# for /usr, so the module goes there), when the build has one.
if [ -e "$build/experiments/python" ] && ls "$build"/experiments/python/swarmtune*.so > /dev/null 2>&1; then
  site=$(/usr/bin/python3 -c 'import sys; print(f"lib/python{sys.version_info[0]}.{sys.version_info[1]}/dist-packages")')
  ls "$work/prefix/$site"/swarmtune*.so > /dev/null 2>&1 || { echo "install_test: FAIL: no module in $site"; exit 1; }
  [ -e "$work/prefix/$site/swarmtune.pyi" ] || { echo "install_test: FAIL: no swarmtune.pyi in $site"; exit 1; }
  /usr/bin/python3 -c "import sys; sys.exit(0 if '/usr/local/$site' in sys.path else 1)" ||
    { echo "install_test: FAIL: /usr/local/$site is not on /usr/bin/python3's sys.path"; exit 1; }
  version=$(cd / && PYTHONPATH="$work/prefix/$site" /usr/bin/python3 -c 'import swarmtune; print(swarmtune.__version__)')
  [ "$version" = "$("$work/prefix/bin/swarmtune" --version | awk '{print $NF}')" ] ||
    { echo "install_test: FAIL: the installed module says version $version"; exit 1; }
  echo "install_test: the Python module $version and its stubs are in PREFIX/$site"
fi

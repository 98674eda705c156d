#!/usr/bin/env bash
# `pip install` from the source folder (pyproject.toml, setup.py) builds the Python module with
# CMake and installs it with its stubs; it imports from where pip put it and says the project's
# version. Reuses BUILD_DIR (SWARMTUNE_BUILD_DIR: built, not reconfigured), so it takes seconds;
# nothing is downloaded (--no-build-isolation --no-index: Debian's setuptools and wheel).
# Usage: pip_install_test.sh SOURCE_DIR BUILD_DIR WORK_DIR BINARY. Exit 77 (skipped) without pip.
set -euo pipefail
source=$1 build=$2 work=$3 binary=$4
/usr/bin/python3 -m pip --version > /dev/null 2>&1 || { echo "pip_install_test: no pip for /usr/bin/python3 (python3-pip)"; exit 77; }
rm -rf "$work" && mkdir -p "$work"
SWARMTUNE_BUILD_DIR="$build" /usr/bin/python3 -m pip install --no-build-isolation --no-deps --no-index \
  --disable-pip-version-check --root-user-action=ignore --target "$work/site" "$source" > "$work/pip.log" 2>&1 ||
  { echo "pip_install_test: FAIL: pip install"; cat "$work/pip.log"; exit 1; }
ls "$work/site"/swarmtune*.so > /dev/null 2>&1 || { echo "pip_install_test: FAIL: no module in $work/site"; exit 1; }
[ -e "$work/site/swarmtune.pyi" ] || { echo "pip_install_test: FAIL: no swarmtune.pyi beside it"; exit 1; }
ls -d "$work/site"/swarmtune-*.dist-info > /dev/null || { echo "pip_install_test: FAIL: no dist-info"; exit 1; }
out=$(cd / && PYTHONPATH="$work/site" /usr/bin/python3 -c 'import swarmtune; print(swarmtune.__file__); print(swarmtune.__version__)')
file=$(echo "$out" | head -1) version=$(echo "$out" | tail -1)
case "$file" in "$work/site/"*) ;; *) echo "pip_install_test: FAIL: imported $file, not pip's copy"; exit 1;; esac
[ "$version" = "$("$binary" --version | awk '{print $NF}')" ] ||
  { echo "pip_install_test: FAIL: the pip-installed module says version $version"; exit 1; }
# Nothing of the build left in the source folder but what git ignores.
if git -C "$source" rev-parse > /dev/null 2>&1; then
  left=$(git -C "$source" status --porcelain --untracked-files=all | grep -E 'egg-info|\.whl$' || true)
  [ -z "$left" ] || { echo "pip_install_test: FAIL: left in the source folder: $left"; exit 1; }
fi
echo "pip_install_test: pip installed swarmtune $version with its stubs into $work/site"

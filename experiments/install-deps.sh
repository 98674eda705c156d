#!/usr/bin/env bash
# Installs swarmtune's build and plotting dependencies from Debian's packages (Debian 12), the
# tuners it plugs into (Optuna for Python, irace for R), clang with its sanitizer and
# libFuzzer runtimes and clang-format for the checks in .ci/run.
# Does nothing when they are all present. Runs apt-get as root, or through sudo.
set -euo pipefail

packages=(
  g++ cmake ninja-build
  libeigen3-dev libtbb-dev libnlopt-cxx-dev libpagmo-dev libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libfmt-dev zlib1g-dev
  libopenmpi-dev openmpi-bin
  python3 python3-matplotlib python3-numpy
  python3-plotly                              # swarmtune report (experiments/report.py): plotly.js embedded, offline
  python3-dev pybind11-dev python3-pybind11   # the Python module (experiments/python/)
  python3-pip python3-setuptools python3-wheel  # pip install . (pyproject.toml, setup.py)
  python3-optuna                              # optuna-tpe/optuna-cmaes, experiments/optuna/
  r-cran-irace                                # experiments/irace/ (R and irace; about 20 s to install)
  chromium   # the HTML replay test renders the page in headless Chromium
  clang libclang-rt-14-dev    # .ci/run: the ASan/UBSan/TSan builds and the libFuzzer harnesses
  clang-format                # .ci/run: the layout check (.clang-format)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

run_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else
    echo "install-deps: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; fi
}

echo "install-deps: installing ${missing[*]}"
run_root apt-get update
run_root env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"

#!/usr/bin/env bash
# Installs the Debian packages natmo needs (skipping what is there), builds in
# Release into build/ (with the HTML report: the configure runs `npm ci` for
# report/web's pinned libraries, into build/report_web), and runs the main
# job on an embedded default.
# NATMO_BOOTSTRAP_NO_RUN=1 skips that last run; NATMO_BOOTSTRAP_INSTALL_ONLY=1
# stops after installing the packages.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libfmt-dev
  libfcl-dev libccd-dev
  libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
  liburdfdom-dev liburdfdom-headers-dev libtinyxml2-dev libassimp-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  catch2 libbenchmark-dev liborocos-kdl-dev
  pybind11-dev python3-dev python3-numpy python3-pytest
  libopenmpi-dev openmpi-bin
  nodejs npm chromium
)

# A command already on PATH stands for its package (e.g. node and npm from
# NodeSource instead of Debian's nodejs and npm).
declare -A provided_by=([nodejs]=node [npm]=npm [chromium]=chromium)
missing=()
for p in "${packages[@]}"; do
  command -v "${provided_by[$p]:-/nonexistent}" >/dev/null 2>&1 && continue
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "bootstrap: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# NATMO_BOOTSTRAP_INSTALL_ONLY=1: packages only (what .ci/run needs).
if [ "${NATMO_BOOTSTRAP_INSTALL_ONLY:-0}" = "1" ]; then
  exit 0
fi

jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$jobs"

if [ "${NATMO_BOOTSTRAP_NO_RUN:-0}" != "1" ]; then
  # The main job: the Panda reaching for a point under its task potential,
  # on the simulated arm; outputs in build/runs/panda_reach.
  build/natmo run tasks/panda_reach.natmo --out build/runs/panda_reach
fi

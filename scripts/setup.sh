#!/usr/bin/env bash
# Installs the Debian 12 packages ulna needs (idempotent; quick when everything is present).
# Usage: scripts/setup.sh            install what is missing (as root, or through sudo)
#        scripts/setup.sh --check    only list what is missing (exit 1 if anything is)
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config
  libeigen3-dev nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  liborocos-kdl-dev
  libmujoco-dev libqhull-dev
  libegl-dev libgl-dev libegl1-mesa libgl1-mesa-dri libglx-mesa0 libpng-dev
  libfcl-dev libccd-dev
  libboost-dev libjpeg-dev libqrencode-dev zbar-tools
  libfastrtps-dev fastddsgen libssl-dev iproute2
  cyclonedds-dev cyclonedds-tools
  chromium
  libhdf5-dev hdf5-tools python3-h5py python3-numpy
  libavformat-dev libavcodec-dev libswscale-dev libavutil-dev
  clang-14 libclang-rt-14-dev clang-format-14
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

web_deps() {  # three.js for the viewer, from npm (no CDN at run time)
  if ! command -v npm >/dev/null; then
    echo "setup: no npm; installing Debian's (for three.js)"
    ${sudo:-} apt-get install -y -q --no-install-recommends npm >/dev/null 2>&1 || echo "setup: could not install npm" >&2
  fi
  if [[ ! -f web/node_modules/three/build/three.module.js || ! -f web/node_modules/uplot/dist/uPlot.esm.js ||
        ! -f web/node_modules/iwer/build/iwer.min.js || ! -f web/node_modules/qrcode-generator/dist/qrcode.mjs ]] &&
     command -v npm >/dev/null; then
    echo "setup: npm install (web/)"
    (cd web && npm install --no-audit --no-fund --loglevel=error) || echo "setup: npm install failed; the viewer page will not draw" >&2
  fi
}

sudo=""
if [[ $(id -u) -ne 0 ]] && command -v sudo >/dev/null; then sudo="sudo"; fi

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "setup: all ${#packages[@]} packages present"
  web_deps
  exit 0
fi
if [[ "${1:-}" == "--check" ]]; then
  echo "setup: missing: ${missing[*]}"
  exit 1
fi

echo "setup: installing ${#missing[@]} missing packages: ${missing[*]}"
sudo=""
if [[ $(id -u) -ne 0 ]]; then
  if command -v sudo >/dev/null; then sudo="sudo"; else
    echo "setup: not root and no sudo; install these yourself: apt-get install ${missing[*]}" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
web_deps
echo "setup: done"

#!/usr/bin/env bash
# Installs every Debian package that dnd's build, tests, lint and benchmarks need.
# Idempotent: when every package is present it prints nothing and returns in well under a second.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git
  libeigen3-dev nlohmann-json3-dev
  libopencv-dev libopenimageio-dev openimageio-tools libtiff-dev libdeflate-dev zlib1g-dev
  libpcl-dev libvtk9-dev libembree-dev libhdf5-dev libmatio-dev libsqlite3-dev
  libtorch-dev libgloo-dev colmap
  libgtest-dev libgmock-dev libbenchmark-dev
  clang-format clang-tidy clang libclang-rt-14-dev
  python3 python3-numpy python3-torch python3-opencv
  pybind11-dev
  xvfb xauth chromium-headless-shell
  slurm-wlm munge
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${#missing[@]} missing package(s): ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/tmp/dnd-install-deps.log 2>&1 || {
  echo "install-deps: apt-get install failed; last lines of /tmp/dnd-install-deps.log:" >&2
  tail -n 20 /tmp/dnd-install-deps.log >&2
  exit 1
}
echo "install-deps: done"

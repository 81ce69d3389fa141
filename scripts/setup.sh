#!/usr/bin/env bash
# Installs mspipe's build dependencies on Debian bookworm (as root or with sudo).
# Does nothing when everything is already installed.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git
  libeigen3-dev libopencv-dev libopencv-contrib-dev libpcl-dev libceres-dev
  libyaml-cpp-dev libboost-dev libboost-filesystem-dev libgtest-dev googletest
  # scripts/fuzz.sh: clang and its libFuzzer/sanitizer runtimes (only recommended by clang-14)
  clang libclang-rt-14-dev
  # workflows/ (parameter sweeps): Snakemake, and matplotlib for the sweeps' plots
  snakemake python3-yaml python3-matplotlib
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: run as root or install sudo (missing: ${missing[*]})" >&2; exit 1; }
  sudo=sudo
fi
echo "setup: installing ${missing[*]}"
$sudo apt-get update -q
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"

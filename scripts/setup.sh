#!/usr/bin/env bash
# Installs what a fresh Debian 12 machine lacks to build and test beamcast.
# As root it runs apt-get; otherwise it prints the exact apt-get line and fails.
# Each package is explained in third_party_notes.md.
set -euo pipefail
PKGS=(make cmake ninja-build g++ pkg-config
      mesa-vulkan-drivers libvulkan-dev vulkan-validationlayers vulkan-tools
      glslang-dev glslang-tools spirv-tools libglm-dev libglfw3-dev libopenimageio-dev
      libtomlplusplus-dev libgtest-dev libimgui-dev xvfb xauth python3-matplotlib
      clang-14 libfuzzer-14-dev libclang-rt-14-dev)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -ne 0 ]; then
  echo "beamcast needs these Debian packages; run as root:" >&2
  echo "  apt-get update && apt-get install -y ${missing[*]}" >&2
  exit 1
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"

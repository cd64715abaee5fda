#!/usr/bin/env bash
# Installs the Debian packages caslayout needs (only those missing), then
# configures a Release build (-O3 -march=native) into build/ and builds it.
# Usage: scripts/setup.sh [extra cmake -D options]
# SETUP_TARGET=caslayout builds the command only (the quickstart: the tests are
# about a third of the build); unset, everything is built (scripts/test.sh).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
pkgs=(cmake g++ make libeigen3-dev nlohmann-json3-dev libstb-dev catch2 zlib1g-dev libcpp-httplib-dev)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=""
  [[ $(id -u) -ne 0 ]] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${missing[@]}"
fi
jobs="$(nproc)"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release -DCASLAYOUT_NATIVE=ON "$@" >/dev/null
target=()
[[ -n "${SETUP_TARGET:-}" ]] && target=(--target "$SETUP_TARGET")
cmake --build "$root/build" -j "$jobs" "${target[@]}"
echo "setup: built $root/build/caslayout"

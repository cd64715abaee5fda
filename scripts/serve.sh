#!/usr/bin/env bash
# The README's one command for the page: sets up what is missing (the build's packages
# and the caslayout binary, then three.js for the page), and serves the shipped models
# on the bundled floor plans at http://127.0.0.1:8080/ (extra arguments go to
# `caslayout serve`, e.g. --port 9000).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
[[ -x "$root/build/caslayout" ]] || SETUP_TARGET=caslayout "$root/scripts/setup.sh"
# Rebuild when sources changed (a no-op when up to date).
cmake --build "$root/build" --target caslayout -j "$(nproc)" >/dev/null
"$root/scripts/setup_web.sh" --no-chromium
exec "$root/build/caslayout" serve --models "$root/models" --rooms "$root/samples/ssr3dfront" --split test "$@"
